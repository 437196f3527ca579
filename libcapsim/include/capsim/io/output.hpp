// capsim/io/output.hpp -- the standard outputs of a run, as a RunObserver.
//
// In the output folder:
//   scene.yaml        the effective scene (every parameter, defaults included)
//   timeseries.csv    one row per output interval; header "name [unit]" per column
//   summary.json      steps, wall time, per-phase times, MLUPS, final observables, groups
//   snapshots/*.vti   fluid fields;  snapshots/<body>_*.vtp  body nodes and surfaces
//   snapshots.pvd     the ParaView index of all snapshots
//   <name>.<stream>.csv  discrete events of an adhesion model (Bell: ruptures.csv rows)
#pragma once

#include <capsim/core/scheduler.hpp>
#include <capsim/io/vtk.hpp>

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace capsim::io {

class OutputWriter : public RunObserver {
public:
  OutputWriter(const Scene& scene, std::string dir);

  void on_start(const Scheduler& s) override;
  void on_step(const Scheduler& s) override;
  void on_finish(const Scheduler& s) override;

  /// Gathers every module's observables into `out` (prefixed by instance name).
  static void observe_all(const System& sys, std::int64_t step, Observables& out);
  /// Writes summary.json; `status` is "completed", "stopped" or the error text.
  void write_summary(const Scheduler& s, const std::string& status) const;
  const std::string& dir() const { return dir_; }

private:
  void write_row(const Scheduler& s);
  void write_snapshot(const Scheduler& s);

  const Scene& scene_;
  std::string dir_;
  std::ofstream csv_;
  std::vector<std::string> columns_;
  void write_events(const Scheduler& s);
  Observables obs_;
  std::vector<EventTable> events_;         ///< one per adhesion instance
  std::vector<std::ofstream> event_files_; ///< opened on the first event
  PvdIndex pvd_;
  double wall_start_ = 0;
  std::int64_t first_step_ = 0;
};

} // namespace capsim::io
