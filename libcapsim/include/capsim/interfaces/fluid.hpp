// capsim/interfaces/fluid.hpp -- the abstract fluid solver.
//
// A Fluid owns a regular lattice of nx*ny*nz cells (lattice units, dx = dt = 1). Cell (x,y,z)
// has linear index  idx = x + nx*(y + ny*z)  in every view below, whatever the module's
// internal layout (padding, ghost layers) is. z is the wall-normal direction; x and y are
// periodic. Cell centres sit at integer coordinates (x, y, z).
//
// The scheduler calls, once per step and in this order:
//   apply_boundaries(step, links)  -- fill the populations that will stream in from walls and
//                                     from solid bodies (moving bounce-back), and record the
//                                     momentum each body link exchanges;
//   collide_stream(step)           -- one LBM update; macroscopic fields refreshed.
// Coupling points for moving bodies: cell flags (fluid/solid), the BoundaryLinks list, and
// batched re-initialisation of cells that a moving surface uncovers. Virtual calls happen once
// per phase, never per cell or per link.
#pragma once

#include <capsim/core/units.hpp>
#include <capsim/interfaces/common.hpp>
#include <capsim/io/state.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace capsim {

struct GridExtent {
  int nx = 0, ny = 0, nz = 0;
  std::size_t cells() const { return std::size_t(nx) * std::size_t(ny) * std::size_t(nz); }
  std::int64_t index(int x, int y, int z) const {
    return x + std::int64_t(nx) * (y + std::int64_t(ny) * z);
  }
};

/// Cell flags shared between the fluid and the coupling.
enum CellFlag : std::uint8_t { cell_fluid = 0, cell_solid = 1 };

/// Links from fluid cells to solid bodies, owned by the scheduler: the coupling fills cell, q
/// and the wall velocity (geometry phase); the fluid bounces them back and writes the momentum
/// each link gave to the solid (boundary phase); the coupling spreads that to body nodes.
/// Structure of arrays, sized by the number of links (never by the box volume).
struct BoundaryLinks {
  std::vector<std::int64_t> cell; ///< fluid cell the link starts from
  std::vector<std::int8_t> q;     ///< lattice direction from the fluid cell into the solid
  std::vector<double> ux, uy, uz; ///< wall velocity at the crossing point [dx/dt]
  std::vector<double> px, py, pz; ///< out: momentum given to the solid this step [m dx/dt]
  std::size_t size() const { return cell.size(); }
  void clear() {
    cell.clear();
    q.clear();
    ux.clear();
    uy.clear();
    uz.clear();
    px.clear();
    py.clear();
    pz.clear();
  }
  void resize(std::size_t n) {
    cell.resize(n);
    q.resize(n);
    ux.resize(n);
    uy.resize(n);
    uz.resize(n);
    px.resize(n);
    py.resize(n);
    pz.resize(n);
  }
};

/// Read-only macroscopic fields, indexed by the linear cell index.
struct FluidFields {
  std::span<const double> rho, ux, uy, uz;
  std::span<const std::uint8_t> flags;
};

class Fluid {
public:
  virtual ~Fluid() = default;
  virtual std::string_view model() const = 0;
  virtual GridExtent extent() const = 0;
  /// Whether the lattice is periodic in z as well (no flat walls): a coupling then wraps
  /// cells and links across z = 0 and z = nz - 1 as it does in x and y. x and y are always
  /// periodic.
  virtual bool periodic_z() const { return false; }

  /// Lattice velocity set: number of directions and the vectors (for the coupling's link search).
  virtual int directions() const = 0;
  virtual std::span<const int> direction(int q) const = 0; ///< {cx, cy, cz}
  virtual double weight(int q) const = 0;

  // --- time-step phases ------------------------------------------------------------------
  /// Moving bounce-back for the flat walls and for `links` (may be null); fills links->p*.
  virtual void apply_boundaries(const StepInfo& step, BoundaryLinks* links) = 0;
  /// One collide-and-stream update (fields() then describe the new state).
  virtual void collide_stream(const StepInfo& step) = 0;

  // --- coupling points -------------------------------------------------------------------
  /// Current macroscopic fields. The spans are valid until the next collide_stream(); fetch
  /// them again after each step (a module may compute them lazily, on the first call).
  virtual FluidFields fields() const = 0;
  /// Writable flags: the coupling marks cells inside solid material as cell_solid.
  virtual std::span<std::uint8_t> cell_flags() = 0;
  /// Re-initialises cells (e.g. uncovered by a moving surface) to equilibrium at (rho, u).
  virtual void reinitialise(std::span<const std::int64_t> cells, std::span<const double> rho,
                            std::span<const double> ux, std::span<const double> uy,
                            std::span<const double> uz) = 0;
  /// Region label of every cell (0 for a fresh fluid), written by the coupling: the connected
  /// fluid regions (outside fluid, the inside of each closed body) whose mass it keeps apart.
  /// Used only by add_density; must not change while increments are pending (throws).
  virtual std::span<std::uint16_t> cell_regions() = 0;
  /// Adds drho[r] to the density of every fluid cell with region label r, at rest: w_q drho[r]
  /// to each of its populations, so the momentum sum(c f) is unchanged and region r's mass grows
  /// by drho[r] times its fluid cells. Deferred: applied inside the next collide_stream (no
  /// pass of its own); totals() counts the pending mass. Calls before an update add up. Every
  /// label in cell_regions() needs an entry.
  virtual void add_density(std::span<const double> drho) = 0;

  // --- diagnostics -----------------------------------------------------------------------
  /// Scans for an invalid state -- NaN/Inf, and whatever else the module knows to be garbage
  /// (lbm_d3q19: density <= 0, |u| above velocity_limit); returns the first bad cell or -1.
  virtual std::int64_t find_non_finite() const = 0;
  /// Total mass and momentum of the fluid cells (for the ledger and conservation tests).
  virtual void totals(double& mass, double& px, double& py, double& pz) const = 0;
  virtual void report(GroupReport& report, const Units& units) const = 0;
  virtual void observe(Observables& out) const = 0;
  virtual std::size_t memory_bytes() const = 0;
  // --- checkpoint ------------------------------------------------------------------------
  /// Writes the module's whole state -- everything a later step or output depends on -- into
  /// `out`. Called between steps; restore with load_state on a module built from the same
  /// scene. Caches that are recomputed bit for bit from the saved state may be left out.
  virtual void save_state(StateWriter& out) const;
  /// Restores what save_state wrote; throws CheckpointError (StateReader::fail) if it does not
  /// fit this module (other sizes, other records). After a failed load the module must not
  /// be stepped (the driver stops). The default of both throws CheckpointError naming the
  /// model: a module that cannot checkpoint says so instead of losing state silently.
  virtual void load_state(StateReader& in);
};

} // namespace capsim
