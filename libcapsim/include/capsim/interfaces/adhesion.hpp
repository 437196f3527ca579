// capsim/interfaces/adhesion.hpp -- the abstract adhesion model between two bodies.
//
// An adhesion instance joins body A (e.g. the capsule, its adhesive_nodes()) and body B (the
// substrate). Once per step the scheduler calls compute_forces(): the model adds its forces to
// both bodies' external-force accumulators (equal and opposite) and *decides* any topology
// change (Bell bonds forming or breaking) without applying it; apply_topology() at the end of
// the step commits the decisions, so no phase ever sees a half-updated bond list.
// Models stateless in topology (Morse) implement apply_topology() as a no-op.
//
// Periodic images: the scheduler passes the fluid's periodic box to set_period() before
// bind(). A model measures every pair in the minimum image along the periodic axes and keeps
// one copy of each site of body B (adhesion_common's pair_search.hpp implements both). Without
// a fluid nothing is periodic and distances are plain.
#pragma once

#include <capsim/interfaces/common.hpp>
#include <capsim/interfaces/elastic_body.hpp>
#include <capsim/io/state.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace capsim {

/// Discrete events a model records between output intervals (Bell: every bond rupture, with
/// its position relative to the contact centre). Rows are flat: columns.size() values each.
struct EventTable {
  std::string stream;               ///< file stem: written to "<instance>.<stream>.csv"
  std::vector<std::string> columns; ///< "name [unit]"
  std::vector<double> rows;         ///< row-major values
  void clear() { rows.clear(); }
};

/// Periods of the box along x, y, z [dx]; 0: not periodic along that axis. The fluid's
/// lattice gives them: (nx, ny) along x and y, and nz along z when Fluid::periodic_z().
struct PeriodicBox {
  double length[3] = {0, 0, 0};
  bool periodic(int axis) const { return length[axis] > 0; }
  bool any() const { return periodic(0) || periodic(1) || periodic(2); }
};

class Adhesion {
public:
  virtual ~Adhesion() = default;
  virtual std::string_view model() const = 0;

  /// The periodic box the bodies live in; call before bind() (bind reads it). Not calling it
  /// (or a box with every length 0) means plain distances.
  void set_period(const PeriodicBox& box) { period_ = box; }
  const PeriodicBox& period() const { return period_; }

  /// Called once when the scene is built, before any step (after set_period).
  virtual void bind(ElasticBody& a, ElasticBody& b) = 0;
  /// Adds forces to a.nodes().f* and b.nodes().f*; decides pending topology changes.
  virtual void compute_forces(const StepInfo& step) = 0;
  /// Commits the topology changes decided in compute_forces() of the same step.
  virtual void apply_topology(const StepInfo& step) = 0;

  /// Interaction energy of the current configuration [m dx^2/dt^2].
  virtual double energy() const = 0;
  virtual void report(GroupReport& report, const Units& units) const = 0;
  /// Called once per timeseries row and once for summary.json; a model that reports counts
  /// "per output interval" may close its interval here (bell does), so nothing else calls it.
  virtual void observe(Observables& out) const = 0;
  virtual std::size_t memory_bytes() const = 0;
  /// Moves the events recorded since the last call into `out` (sets stream and columns,
  /// replaces rows). Models without events leave `out.rows` empty; that is the default.
  virtual void drain_events(EventTable& out) { out.clear(); }
  /// The model's present state as a table, one row per element (Bell: one row per bond, with
  /// its position relative to the contact centre and its rupture probability per step: the
  /// data of the paper's Fig. 8). Sets stream and columns, replaces rows; called between
  /// steps. Models without such a state leave `out.rows` empty; that is the default.
  virtual void snapshot(EventTable& out) const { out.clear(); }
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

private:
  PeriodicBox period_;
};

} // namespace capsim
