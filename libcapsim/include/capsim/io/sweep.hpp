// capsim/io/sweep.hpp -- parameter sweeps: a grid or list of scene overrides times replicas.
//
// A sweep file names a scene and the values to vary (docs/sweep.md):
//
//   scene: scene.yaml             # relative to the sweep file
//   out: out/sweep1               # relative to the current directory (or absolute)
//   workers: 2                    # runs at a time (the driver's --workers overrides)
//   replicas: 3                   # run.seed = seed + replica
//   seed: 1
//   set: ["run.steps=20000", "output.checkpoint_interval=5000"]
//   grid:                         # cartesian product; the first key varies slowest
//     bodies.substrate.k: [2.0e-6, 3.5e-6, 5.0e-6]
//     fluid.top_wall_velocity: [1.0e-4, 2.0e-4]
//   observables: [capsule.com_vx] # columns of the tables (default: every final observable)
//
// This part is the data: parsing and validation (every run's scene is loaded with its
// overrides before anything runs), the run folders' bookkeeping (what a run needs next:
// nothing, a restart or a fresh start), the aggregated tables and the Slurm job array. It
// starts no process and prints nothing; the `capsim sweep` driver runs the processes.
//
// Run i is point i / replicas, replica i % replicas; its folder is <out>/runs/<id> with id the
// zero-padded index. The sweep writes two files of its own into a run folder:
// `sweep-run.txt` (the run's overrides; a folder made with other overrides is refused) and
// `exit.txt` (the exit code of the last attempt).
#pragma once

#include <capsim/core/registry.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace capsim::io {

struct SweepRun {
  std::size_t index = 0;
  std::string id;        ///< zero-padded index ("0007"), the folder name
  std::size_t point = 0; ///< grid point (row of summary.csv)
  int replica = 0;
  std::uint64_t seed = 0;
  std::string dir;                    ///< <out>/runs/<id>
  std::vector<std::string> overrides; ///< --set arguments: common, the point's values, run.seed
  int threads = 1;                    ///< run.threads of the validated scene
  std::int64_t steps = 0;             ///< run.steps of the validated scene
};

struct Sweep {
  std::string file;  ///< the sweep file
  std::string scene; ///< the scene file, resolved against the sweep file's folder
  std::string out;   ///< output folder
  int workers = 1, replicas = 1;
  std::uint64_t seed = 1;
  std::vector<std::string> sets;                ///< common overrides
  std::vector<std::string> keys;                ///< swept keys, in the order written
  std::vector<std::vector<std::string>> points; ///< per point: one value (YAML text) per key
  std::vector<std::string> observables;         ///< requested table columns (empty: all)
  std::vector<SweepRun> runs;

  std::string runs_dir() const { return out + "/runs"; }
  std::string manifest_path() const { return out + "/runs.csv"; }
  std::string table_path() const { return out + "/sweep.csv"; }
  std::string summary_path() const { return out + "/summary.csv"; }
  std::string slurm_path() const { return out + "/sweep.slurm"; }
};

/// Parses, expands and validates a sweep file: unknown keys (with did-you-mean), types,
/// ranges, empty grids, and every grid point's scene loaded with its overrides. Throws
/// ConfigError naming the sweep key (and the run) on any problem.
Sweep load_sweep_file(const std::string& path, const Registry& registry);
/// The same from text; `file` is the name used for the sweep file (its folder resolves
/// `scene`).
Sweep load_sweep_string(const std::string& yaml, const std::string& file, const Registry& registry);

/// True when the YAML file at `path` is a sweep file (a mapping with a `scene` key); false for
/// anything else (a scene, or a file that does not parse: the scene loader then says why).
bool is_sweep_file(const std::string& path);
/// Requested observables that are not among `available` throw ConfigError
/// ("observables[i]", with did-you-mean).
void check_observables(const Sweep& sweep, const std::vector<std::string>& available);

/// Refuses (ConfigError) run folders that exist with other overrides than this sweep's: a
/// changed sweep file must not silently reuse runs of the old one.
void check_run_dirs(const Sweep& sweep);

/// runs.csv: id, replica, seed, each swept key, folder.
std::string manifest_csv(const Sweep& sweep);
/// Writes runs.csv atomically (creating the output folder).
void write_manifest(const Sweep& sweep);

enum class RunState { pending, completed, interrupted, failed };
const char* to_string(RunState s);

/// What a run folder says about a run.
struct RunRecord {
  RunState state = RunState::pending;
  std::string status;          ///< "completed", "interrupted ...", "failed (exit 3): ...", ...
  int exit_code = -1;          ///< of the last attempt recorded in exit.txt (-1: none)
  bool has_checkpoint = false; ///< <dir>/checkpoint.ckpt exists
  double wall_time_s = 0;      ///< of the last segment (summary.json), NaN if unknown
  double step_time_s = 0;      ///< time-step seconds of the whole run, NaN if unknown
  std::int64_t steps = -1;     ///< completed steps (-1: unknown)
  std::vector<std::pair<std::string, double>> final; ///< summary.json "final" (NaN for null)
  ///< and, for a study, "study.mean_velocity", "study.mean_velocity_gamma0_R" and
  ///< "study.slip_ratio"
  std::string regime; ///< summary.json study.regime ("" : no study)
  /// What the regime rests on (summary.json study.creep, in gamma_dot R; NaN if unknown): the
  /// fitted velocity, its standard error, the resolution, the displacement over 2e6 steps,
  /// whether the velocity is resolved (-1: unknown).
  double creep_gR = 0, creep_se_gR = 0, creep_resolution_gR = 0, creep_2e6 = 0;
  int creep_resolved = -1;
};
/// The regime of a point from its replicas' regimes, by the paper's rule (sec. 3.3): rolling
/// if every replica rolled, stationary if every replica ended stationary, else saltation;
/// "undetermined" if every replica's regime is undetermined, "undetermined (k of n)" if k of
/// the n replicas with a regime are (the others do not decide the point); "" if none has one.
std::string point_regime(const std::vector<std::string>& regimes);
RunRecord read_run(const SweepRun& run);

/// What to do with a run: nothing (completed, or failed numerically -- that repeats bit for
/// bit), continue its checkpoint, or start it (again) from scratch.
enum class RunAction { skip, restart, start };
RunAction next_action(const RunRecord& record);

/// Before an attempt: creates the folder, writes sweep-run.txt, removes exit.txt.
void begin_attempt(const SweepRun& run);
/// After an attempt: exit.txt with the exit code (128 + N for a run killed by signal N).
void record_exit(const SweepRun& run, int exit_code);

struct AggregateCounts {
  std::size_t completed = 0, interrupted = 0, failed = 0, pending = 0;
  int first_failed_exit = 0; ///< exit code of the first failed run in id order (1: unknown)
};
/// sweep.csv: one row per run (id, replica, seed, swept keys, status, wall_time_s,
/// step_time_s, steps, the observables).
std::string sweep_table(const Sweep& sweep, const std::vector<RunRecord>& records);
/// summary.csv: one row per point (swept keys, n, n_failed, n_pending, status, then
/// <obs>_mean and <obs>_sem over the completed replicas).
std::string summary_table(const Sweep& sweep, const std::vector<RunRecord>& records);
/// Reads every run folder and writes sweep.csv and summary.csv atomically.
AggregateCounts aggregate(const Sweep& sweep);

struct SlurmOptions {
  std::string driver;            ///< capsim executable the job runs (absolute path)
  std::string sweep_file;        ///< the sweep file as the job sees it (absolute path)
  std::string time = "24:00:00"; ///< #SBATCH --time (a placeholder to edit)
  int throttle = 0; ///< at most this many array tasks at a time (0: no limit; the sweep's
                    ///< `workers` is for one machine and does not apply)
};
/// A Slurm job-array script: task i runs `capsim sweep FILE --only i`.
std::string slurm_script(const Sweep& sweep, const SlurmOptions& options);

} // namespace capsim::io
