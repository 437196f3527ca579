// capsim/core/bandwidth.hpp -- the memory-bandwidth reference the benchmarks measure against.
//
// The in-place copy of a lattice: one array of `q` planes of `cells` doubles (structure of
// arrays, the fluid's population layout). One sweep reads the q values of every cell and writes
// them back into the same cell with the directions reversed and the sign flipped (plane k goes
// to plane q-1-k), in blocks of cells, each block touching all q planes. That is the least
// traffic any single-lattice LBM update can have: q doubles read and q written per cell
// (2 * 8 * q bytes; 304 B for D3Q19), no second lattice and no write-allocate, since every
// line written was read just before. A kernel's rate over this copy's rate is the fraction of
// the machine's memory bandwidth it reaches for the same data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace capsim {

class InPlaceCopy {
public:
  /// Allocates and first-touches q * cells doubles with `threads` OpenMP threads (the same
  /// static schedule as sweep(), so each thread's blocks sit in its own memory).
  InPlaceCopy(std::size_t cells, int q, int threads);
  /// One sweep over the whole array (threads as given to the constructor).
  void sweep();
  /// Seconds for `sweeps` sweeps.
  double time(int sweeps);
  /// Bytes one sweep moves by the traffic model (2 * 8 * q * cells).
  double bytes_per_sweep() const { return 16.0 * double(q_) * double(cells_); }
  std::size_t cells() const { return cells_; }
  int directions() const { return q_; }
  int threads() const { return threads_; }
  /// Value of direction k of a cell (for tests).
  double value(std::size_t cell, int k) const { return a_[std::size_t(k) * cells_ + cell]; }

private:
  std::size_t cells_;
  int q_;
  int threads_;
  std::vector<double> a_;
};

} // namespace capsim
