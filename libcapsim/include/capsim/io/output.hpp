// capsim/io/output.hpp -- the standard outputs of a run, as a RunObserver.
//
// In the output folder:
//   scene.yaml        the effective scene (every parameter, defaults included)
//   timeseries.csv    one row per output interval; header "name [unit]" per column
//   summary.json      steps, wall time, per-phase times, MLUPS, final observables, groups
//   snapshots/*.vti   fluid fields;  snapshots/<body>_*.vtp  body nodes and surfaces
//   snapshots.pvd     the ParaView index of all snapshots
//   <name>.<stream>.csv  discrete events of an adhesion model (Bell: ruptures.csv rows)
//   <name>.<stream>.csv  with a study: the model's state at study.profile_step (Bell:
//                     bond_state.csv, one row per bond with its position and w_r)
//   capsim.lock       held by the run that writes the folder (one run per folder)
//   checkpoint.ckpt   the last checkpoint (every output.checkpoint_interval steps, on a stop
//                     signal, and at the end with output.checkpoint_final); replaced atomically
//   failure/          on a numerical failure: snapshots of the failing state, its state archive
//                     (failure/state.ckpt, for inspection) and error.txt
// Every file is either replaced atomically or appended to (io/files.hpp); every write is
// checked and a failed one throws IoError naming the file. An appended file that was removed,
// replaced or written by another process since the run opened it stops the run (IoError) at
// its next write, checkpoint or the end of the run. A checkpoint records the length and CRC-32
// of each appended file; restore() refuses files that differ from that record and cuts them
// back to it, so a restarted run continues the files exactly as an uninterrupted run writes
// them.
#pragma once

#include <capsim/core/scheduler.hpp>
#include <capsim/core/study.hpp>
#include <capsim/io/files.hpp>
#include <capsim/io/vtk.hpp>

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace capsim::io {

/// What OutputWriter::enable_study derived from a scene's study section.
struct StudyOutputs {
  bool on = false;
  std::string capsule, substrate;
  std::int64_t profile_step = 0;
  double profile_x = 0;
  double floor_z = 0;     ///< channel floor: substrate top or bottom wall [dx]
  double gamma_R = 0;     ///< gamma_dot R [dx/dt] (raw)
  double gamma0_R = 0;    ///< gamma_dot_0 R s [dx/dt]: the paper's velocity unit in raw terms
  double compression = 1; ///< s of the raw values
  RegimeRule rule;
  std::vector<StudyQuantity> quantities;
};

/// What an output folder holds: the entries a run writes (scene.yaml, summary.json,
/// checkpoint.ckpt, snapshots.pvd, *.csv, snapshots/, failure/, figures/) and any others,
/// each sorted by name. A missing folder holds nothing.
struct OutputFolder {
  std::vector<std::string> outputs, others;
  bool empty() const { return outputs.empty() && others.empty(); }
};
OutputFolder inspect_output_folder(const std::string& dir);
/// Removes the run outputs of `dir` (OutputFolder::outputs); other entries stay. Throws IoError.
void clear_run_outputs(const std::string& dir);

class OutputWriter : public RunObserver {
public:
  OutputWriter(const Scene& scene, std::string dir);

  void on_start(const Scheduler& s) override;
  void on_step(const Scheduler& s) override;
  void on_finish(const Scheduler& s) override;
  /// True once SIGINT/SIGTERM arrived (if the driver installed the handlers, io/signals.hpp).
  bool stop_requested() const override;
  /// Takes the output folder's lock (io/files.hpp; creates the folder) unless this writer holds
  /// it, and keeps it while the writer lives: one run per output folder. on_start() and
  /// restore() take it first; a driver that prepares the folder (removes an earlier run's
  /// outputs) calls it before. Throws IoError naming the folder and the owner's pid.
  void lock_folder();

  /// Continues a run from a checkpoint: restores every module (Scheduler::load_state) and cuts
  /// the appended outputs back to their length at the checkpoint. Call before Scheduler::run.
  /// Throws CheckpointError for a truncated, corrupted or mismatched checkpoint.
  void restore(Scheduler& s, const std::string& checkpoint_path);
  /// The same from the bytes of a checkpoint; verify_checksum = false only for the fuzzer.
  void restore_bytes(Scheduler& s, std::string_view bytes, const std::string& origin,
                     bool verify_checksum = true);
  /// Starts a new run from another run's checkpoint (capsim run --from; docs/checkpoint.md):
  /// checks that it fits the scene (io::require_compatible_scene), that run.steps lies
  /// beyond its step, and restores the modules' state with Scheduler::start_from_state: the
  /// step counter goes on from the checkpoint's step, the scene's keys (shear, rates, seed)
  /// apply from there, and this writer starts its own outputs (the other run's are not
  /// touched). Call before Scheduler::run. Throws CheckpointError, ConfigError.
  void start_from(Scheduler& s, const std::string& checkpoint_path, const Registry& registry);
  /// For a study with study.prepare: the contact's convergence at the last timeseries row
  /// (check_contact); once it has converged the run stops (stop_requested) and on_finish
  /// writes the checkpoint. A preparation always writes a final checkpoint.
  bool preparing() const { return prepare_; }
  const ContactConvergence& contact() const { return contact_; }
  /// For a study: summary.json's study.regime_label as last written ("" before).
  const std::string& regime_label() const { return regime_label_; }

  /// Writes <dir>/checkpoint.ckpt now (atomically).
  void write_checkpoint(const Scheduler& s);
  /// After a failure: snapshots and the state archive of the failing state in <dir>/failure/.
  void write_failure(const Scheduler& s, const std::string& what);
  /// What a driver does when Scheduler::run threw `e`: write_failure() (not for an IoError:
  /// nothing more is written onto a disk that failed) and summary.json with status
  /// "failed: <what>"; problems writing either are logged as warnings, never thrown. Nothing
  /// is written when this writer never held the folder's lock (another run's folder).
  void record_failure(const Scheduler& s, const std::exception& e, const Log& log);
  std::string checkpoint_path() const { return dir_ + "/checkpoint.ckpt"; }

  /// For a scene with a study section (capsim/core/study.hpp): writes profiles.csv and each
  /// adhesion model's snapshot() at study.profile_step and puts the study's quantities and the
  /// regime of the capsule's motion (classify_regime over timeseries.csv) into summary.json. Call
  /// before the run.
  void enable_study(const Registry& registry);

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
  AppendFile csv_;
  std::vector<std::string> columns_;
  void write_events(const Scheduler& s);
  void write_snapshot_files(const Scheduler& s, const std::string& folder, PvdIndex* index);
  std::string event_path(const Scheduler& s, std::size_t i, const std::string& stream) const;
  std::string checkpoint_bytes(const Scheduler& s);
  Observables obs_;
  std::vector<EventTable> events_;      ///< one per adhesion instance
  std::vector<AppendFile> event_files_; ///< opened on the first event
  /// Length and CRC-32 of each event file at the checkpoint a run continues (until it is
  /// reopened).
  std::vector<std::uint64_t> restored_event_bytes_;
  std::vector<std::uint32_t> restored_event_crc_;
  void verify_files() const;
  std::unique_ptr<DirectoryLock> lock_;                  ///< see lock_folder()
  std::pair<std::uint64_t, std::uint64_t> dir_id_{0, 0}; ///< device and inode of dir_ at on_start
  PvdIndex pvd_;
  double wall_start_ = 0;
  std::int64_t first_step_ = 0;
  std::vector<std::string> event_streams_; ///< stream name per adhesion instance, once known

  StudyOutputs study_;
  // A run started by start_from(): its outputs are new although the step counter is not 0.
  bool fresh_ = false;
  std::string from_path_;
  std::int64_t from_step_ = 0;
  // study.prepare: the criterion's observables at every timeseries row.
  bool prepare_ = false;
  const Registry* registry_ = nullptr;
  double prepare_window_ = 0, prepare_tolerance_ = 0, steps_per_1e5_ = 1e5;
  std::vector<ContactCriterion> criteria_;
  std::vector<std::size_t> criteria_column_;
  std::vector<double> prepare_steps_;
  std::vector<std::vector<double>> prepare_series_;
  ContactConvergence contact_;
  mutable std::string regime_label_;
  void start_contact(const Scheduler& s, bool continued);
  void record_contact();
  void write_profiles(const Scheduler& s) const;
  void write_adhesion_state(const Scheduler& s) const;
};

/// Columns of a CSV file the outputs write ("name [unit]" headers), looked up by name without
/// the unit, in the order of `names`. All empty if the file cannot be read or a name is missing.
std::vector<std::vector<double>> read_csv_columns(const std::string& path,
                                                  const std::vector<std::string>& names);

} // namespace capsim::io
