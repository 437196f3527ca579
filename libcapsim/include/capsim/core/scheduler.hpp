// capsim/core/scheduler.hpp -- the time loop. The only place where the phases of a step are
// ordered; docs/timestep.md is this file's step() written as pseudocode, line for line.
#pragma once

#include <capsim/core/log.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/core/scene.hpp>
#include <capsim/core/units.hpp>
#include <capsim/io/state.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace capsim {

/// The built modules of a scene. Sections the scene leaves out stay empty: a fluid-only scene
/// has no bodies, no coupling and no adhesion, and nothing is allocated for them.
struct System {
  explicit System(Units u) : units(u) {}
  Units units;
  std::unique_ptr<Fluid> fluid;
  std::vector<std::unique_ptr<ElasticBody>> bodies;
  std::unique_ptr<Coupling> coupling;
  std::vector<std::unique_ptr<Adhesion>> adhesion;
  std::vector<std::string> adhesion_names;
  BoundaryLinks links; ///< scheduler-owned view shared by the coupling and the fluid

  ElasticBody* body(const std::string& name) const;
  std::size_t memory_bytes() const;
};

/// Builds every module a scene names (and nothing else), binds coupling and adhesion to their
/// bodies. Checks the memory estimate of each module against `memory_limit` before allocating.
std::unique_ptr<System> build_system(const Scene& scene, const Registry& registry, const Log& log,
                                     std::size_t memory_limit = std::size_t(16) << 30);
/// Sum of the modules' memory estimates, without allocating anything. Each module's estimate
/// sees the sizes of the others (scene_sizes): the coupling's per-cell arrays and links, the
/// adhesions' node and bond arrays are counted. What the program itself needs besides (code,
/// libraries, I/O buffers) is not: a driver adds its own.
std::size_t estimate_memory(const Scene& scene, const Registry& registry);
/// The sizes the modules' estimates depend on (ModuleInfo::sizes), from the parameters alone.
SceneSizes scene_sizes(const Scene& scene, const Registry& registry);
/// estimate_memory, per module instance ("fluid", body names, "coupling", adhesion names).
struct MemoryEstimate {
  std::vector<std::pair<std::string, std::size_t>> modules;
  std::size_t total = 0;
};
MemoryEstimate estimate_memory_by_module(const Scene& scene, const Registry& registry);
/// The refusal build_system makes: ConfigError when `need` (an estimate_memory sum) exceeds
/// `memory_limit`.
void check_memory_limit(std::size_t need, std::size_t memory_limit = std::size_t(16) << 30);

/// Collects dimensionless groups from every module of a system.
GroupReport collect_groups(const System& system);

enum class Phase : int {
  clear_forces,
  fluid_boundaries,
  fluid_collide_stream,
  hydrodynamic_forces,
  adhesion_forces,
  solid_advance,
  adhesion_topology,
  geometry_update,
  checks,
  output,
  count_
};
const char* to_string(Phase p);
inline constexpr int phase_count = static_cast<int>(Phase::count_);

class Scheduler;

/// Called by Scheduler::run in the output phase of every step (it decides itself whether the
/// step is an output step); writes outputs and may ask the run to stop early.
class RunObserver {
public:
  virtual ~RunObserver() = default;
  virtual void on_start(const Scheduler&) {}
  virtual void on_step(const Scheduler&) {}
  virtual void on_finish(const Scheduler&) {}
  virtual bool stop_requested() const { return false; }
};

/// A body node faster than this is reported as a numerical failure by the checks phase: a
/// node crossing ten lattice spacings per step has left every regime the models describe
/// [dx/dt].
inline constexpr double kMaxNodeSpeed = 10.0;

class Scheduler {
public:
  Scheduler(System& system, const RunConfig& run, Log log = {});

  /// Stability guards of every module (throws ConfigError) and the initial geometry update.
  void initialise();
  /// One time step: the phases of docs/timestep.md, in order, each timed.
  void step();
  /// Runs `steps` steps (initialise() first if not done), calling the observer after each.
  void run(std::int64_t steps, RunObserver* observer = nullptr);

  std::int64_t completed_steps() const { return step_; }
  const System& system() const { return sys_; }
  const RunConfig& run_config() const { return run_; }
  /// Fluid lattice updates per second over the run so far (0 without a fluid) [cells/s].
  double lattice_updates_per_second() const;
  const std::array<double, phase_count>& phase_seconds() const { return seconds_; }
  double total_seconds() const;
  /// Per-phase timing table (phase, seconds, percent, ms per step).
  std::string timing_table() const;
  /// The checks phase on demand: scans every module, throws NumericalInstability naming the
  /// step, module and location of the first invalid value (NaN/Inf anywhere, a fluid above
  /// the lattice limit, a body node faster than kMaxNodeSpeed). run() also runs it after the
  /// last step and the output writer before each checkpoint, so that neither a checkpoint nor
  /// a "completed" summary holds a state that has already gone bad.
  void check_state() const { check_finite(); }
  /// True if the last run() ended before its steps because an observer asked it to stop.
  bool stopped_early() const { return stopped_early_; }

  /// Checkpoint: the step counter and the whole state of every module of the system, one
  /// section each, in the order "scheduler", "fluid", "body:<name>"..., "links", "coupling",
  /// "adhesion:<name>"..., then "timing" (phase seconds; not part of the physical state).
  void save_state(StateWriter& out) const;
  /// Restores what save_state wrote into a system built from the same scene, before run().
  /// Runs the stability guards but not the initial geometry update: links, flags and the
  /// coupling's buffers come from the checkpoint, so the continued run is bit-identical.
  void load_state(StateReader& in);
  /// Starts a new run from the state save_state wrote (capsim run --from): the same as
  /// load_state (the step counter goes on from the checkpoint's step), except that the scene's
  /// run.seed may differ from the one the state was written with (later random draws use the
  /// scene's). The phase timings go on with the step counter, as on a restart.
  void start_from_state(StateReader& in);

private:
  void load(StateReader& in, bool new_run);
  void check_finite() const;
  System& sys_;
  mutable std::int64_t checked_step_ = -1; ///< the step check_finite() last passed
  RunConfig run_;
  Log log_;
  std::int64_t step_ = 0;
  bool initialised_ = false;
  bool stopped_early_ = false;
  std::array<double, phase_count> seconds_{};
  RunObserver* observer_ = nullptr;
  Observables scratch_;
  std::vector<ElasticBody*> body_ptrs_;
};

} // namespace capsim
