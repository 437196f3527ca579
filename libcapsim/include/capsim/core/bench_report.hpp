// capsim/core/bench_report.hpp -- what the module benchmarks (`capsim bench solids`,
// `adhesion`, `coupling`) report, in one form.
//
// Each benchmark times its kernel and, in the same process with the same threads and
// interleaved repetition by repetition, two references: the real fluid step of a lattice
// (apply_boundaries + collide_stream) and the in-place copy bound of the same lattice
// (capsim::InPlaceCopy, capsim/core/bandwidth.hpp). A case holds, per repetition, the
// seconds per step of the kernel, of the fluid step and of one copy sweep; every figure
// printed is a median over the repetitions, and each ratio is the median of the
// per-repetition ratios (kernel and reference of the same repetition run back to back, so a
// load change between repetitions cancels). print_table writes a header stating both
// references and their traffic model, then one line per case; print_json writes one JSON
// object with the same fields plus the machine's thread facts.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace capsim {
class Fluid;
}

namespace capsim::bench {

/// Median of `v` (0 when empty).
double median(std::vector<double> v);

/// The first level of OMP_NUM_THREADS ("4" or "4,2" give 4) when it is set to a positive
/// integer, else nullopt.
std::optional<int> omp_num_threads_env();

/// Thread count of a benchmark: `requested` (--threads) when > 0, else OMP_NUM_THREADS when
/// set, else `fallback` (the benchmark's default).
int pick_threads(int requested, int fallback);

/// Runs `steps` fluid steps (apply_boundaries + collide_stream, no links) with `threads`
/// threads, numbering them from `step` on (advanced); returns the seconds they took.
double time_fluid_steps(Fluid& fluid, std::int64_t& step, int threads, int steps);

/// One line of the report.
struct BenchCase {
  std::string name;
  int threads = 1;
  /// Seconds per step, one entry per repetition. `fluid` is empty when the benchmark has no
  /// fluid reference (the module that provides it is not registered).
  std::vector<double> kernel, fluid, bound;
  double kernel_ms() const { return 1e3 * median(kernel); }
  double fluid_ms() const { return 1e3 * median(fluid); }
  double bound_ms() const { return 1e3 * median(bound); }
  /// Median of the per-repetition kernel / fluid ratios (0 without a fluid reference).
  double over_fluid() const;
  /// Median of the per-repetition kernel / bound ratios.
  double over_bound() const;
};

/// A fact about the benchmark's setup: printed as a header line and written to the JSON
/// object's "setup" member (as a number when `numeric`, else as a string).
struct BenchNote {
  std::string key, value;
  bool numeric = false;
};

/// A target stated against the fluid step: case `name`'s kernel/fluid ratio at most `max`.
struct BenchTarget {
  std::string name;
  double max = 0;
};

struct BenchReport {
  std::string benchmark;      ///< e.g. "solids"
  std::string kernel;         ///< what a kernel step is, one line
  std::string fluid;          ///< the fluid reference, one line ("" when there is none)
  int nx = 0, ny = 0, nz = 0; ///< the lattice of both references
  int q = 19;                 ///< directions per cell of the copy bound
  int steps = 0, reps = 0;    ///< steps per repetition, repetitions
  std::vector<BenchNote> notes;
  std::vector<BenchCase> cases;
  std::vector<BenchTarget> targets; ///< checked at every thread count

  /// The copy bound's traffic model, e.g. "in-place copy, 19 doubles read + 19 written per
  /// cell, one array, 304 B/cell".
  std::string bound_model() const;
  /// Bytes one sweep of the copy bound moves (16 q per cell).
  double bound_bytes() const;
  /// Whether every case a target names meets it (true when there is no fluid reference:
  /// then nothing is checked).
  bool targets_met() const;
};

/// The report as a table: header lines starting with '#', one line per case, a target line.
void print_table(const BenchReport& report, std::ostream& out);
/// The report as one JSON object (one line).
void print_json(const BenchReport& report, std::ostream& out);

} // namespace capsim::bench
