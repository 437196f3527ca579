#include <capsim/core/error.hpp>
#include <capsim/core/scheduler.hpp>

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <omp.h>

namespace capsim {

const char* to_string(Phase p) {
  switch (p) {
  case Phase::clear_forces: return "clear_forces";
  case Phase::fluid_boundaries: return "fluid_boundaries";
  case Phase::fluid_collide_stream: return "fluid_collide_stream";
  case Phase::hydrodynamic_forces: return "hydrodynamic_forces";
  case Phase::adhesion_forces: return "adhesion_forces";
  case Phase::solid_advance: return "solid_advance";
  case Phase::adhesion_topology: return "adhesion_topology";
  case Phase::geometry_update: return "geometry_update";
  case Phase::checks: return "checks";
  case Phase::output: return "output";
  case Phase::count_: break;
  }
  return "?";
}

ElasticBody* System::body(const std::string& name) const {
  for (const auto& b : bodies)
    if (b->name() == name) return b.get();
  return nullptr;
}

std::size_t System::memory_bytes() const {
  std::size_t n = 0;
  if (fluid) n += fluid->memory_bytes();
  for (const auto& b : bodies)
    n += b->memory_bytes();
  if (coupling) n += coupling->memory_bytes();
  for (const auto& a : adhesion)
    n += a->memory_bytes();
  return n;
}

namespace {
template <class Info>
std::size_t estimate(const Info& info, const ModuleSpec& spec, const SceneSizes& sizes) {
  if (info.scene_memory_estimate) return info.scene_memory_estimate(spec.params, sizes);
  return info.memory_estimate ? info.memory_estimate(spec.params) : 0;
}
template <class Info>
ModuleSizes sizes_of(const Info& info, const ModuleSpec& spec) {
  return info.sizes ? info.sizes(spec.params) : ModuleSizes{};
}
std::string gib(std::size_t bytes) {
  return fmt::format("{:.3f} GiB", double(bytes) / double(1u << 30));
}
} // namespace

SceneSizes scene_sizes(const Scene& scene, const Registry& registry) {
  SceneSizes z;
  if (scene.fluid) z.fluid = sizes_of(registry.fluid(scene.fluid->model), *scene.fluid);
  for (const auto& b : scene.bodies)
    z.bodies.push_back(sizes_of(registry.body(b.model, b.key_path + ".model"), b));
  z.threads = scene.run.threads > 0 ? scene.run.threads : omp_get_max_threads();
  return z;
}

MemoryEstimate estimate_memory_by_module(const Scene& scene, const Registry& registry) {
  SceneSizes z = scene_sizes(scene, registry);
  MemoryEstimate m;
  if (scene.fluid)
    m.modules.emplace_back("fluid", estimate(registry.fluid(scene.fluid->model), *scene.fluid, z));
  for (const auto& b : scene.bodies)
    m.modules.emplace_back(b.name, estimate(registry.body(b.model, b.key_path + ".model"), b, z));
  if (scene.coupling)
    m.modules.emplace_back("coupling",
                           estimate(registry.coupling(scene.coupling->model), *scene.coupling, z));
  for (const auto& a : scene.adhesion) {
    z.body_a = z.body_b = ModuleSizes{};
    for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
      if (scene.bodies[i].name == a.body_a) z.body_a = z.bodies[i];
      if (scene.bodies[i].name == a.body_b) z.body_b = z.bodies[i];
    }
    m.modules.emplace_back(a.name,
                           estimate(registry.adhesion(a.model, a.key_path + ".model"), a, z));
  }
  for (const auto& [name, bytes] : m.modules)
    m.total += bytes;
  return m;
}

std::size_t estimate_memory(const Scene& scene, const Registry& registry) {
  return estimate_memory_by_module(scene, registry).total;
}

void check_memory_limit(std::size_t need, std::size_t memory_limit) {
  if (need > memory_limit)
    throw ConfigError("(scene)", gib(need), "at most " + gib(memory_limit), "bytes",
                      "the scene would need more memory than the limit; reduce the sizes");
}

std::unique_ptr<System> build_system(const Scene& scene, const Registry& registry, const Log& log,
                                     std::size_t memory_limit) {
  check_memory_limit(estimate_memory(scene, registry), memory_limit);
  auto sys = std::make_unique<System>(scene.make_units());
  auto ctx = [&](const ModuleSpec& m) {
    BuildContext c;
    c.name = m.name;
    c.key_path = m.key_path;
    c.units = &sys->units;
    c.seed = scene.run.seed;
    c.threads = scene.run.threads;
    c.log = &log;
    return c;
  };
  if (scene.fluid) {
    log.info(fmt::format("fluid: model '{}'", scene.fluid->model));
    sys->fluid = registry.fluid(scene.fluid->model).create(scene.fluid->params, ctx(*scene.fluid));
  }
  for (const auto& b : scene.bodies) {
    log.info(fmt::format("body '{}': model '{}'", b.name, b.model));
    sys->bodies.push_back(registry.body(b.model, b.key_path + ".model").create(b.params, ctx(b)));
  }
  if (scene.coupling) {
    log.info(fmt::format("coupling: model '{}'", scene.coupling->model));
    sys->coupling = registry.coupling(scene.coupling->model)
                        .create(scene.coupling->params, ctx(*scene.coupling));
    std::vector<ElasticBody*> ptrs;
    for (auto& b : sys->bodies)
      ptrs.push_back(b.get());
    sys->coupling->bind(*sys->fluid, ptrs);
  }
  for (const auto& a : scene.adhesion) {
    log.info(fmt::format("adhesion '{}': model '{}' between '{}' and '{}'", a.name, a.model,
                         a.body_a, a.body_b));
    auto model = registry.adhesion(a.model, a.key_path + ".model").create(a.params, ctx(a));
    ElasticBody* ba = sys->body(a.body_a);
    ElasticBody* bb = sys->body(a.body_b);
    if (!ba || !bb)
      throw ConfigError(a.key_path + ".between", a.body_a + ", " + a.body_b,
                        "names of bodies in the scene", "", "unknown body");
    if (sys->fluid) { // the adhesion sees the fluid's periodic images (x, y; z if periodic)
      const GridExtent e = sys->fluid->extent();
      PeriodicBox box;
      box.length[0] = e.nx;
      box.length[1] = e.ny;
      box.length[2] = sys->fluid->periodic_z() ? e.nz : 0;
      model->set_period(box);
    }
    model->bind(*ba, *bb);
    sys->adhesion.push_back(std::move(model));
    sys->adhesion_names.push_back(a.name);
  }
  return sys;
}

GroupReport collect_groups(const System& system) {
  GroupReport r;
  if (system.fluid) system.fluid->report(r, system.units);
  for (const auto& b : system.bodies)
    b->report(r, system.units);
  if (system.coupling) system.coupling->report(r, system.units);
  for (const auto& a : system.adhesion)
    a->report(r, system.units);
  return r;
}

Scheduler::Scheduler(System& system, const RunConfig& run, Log log)
    : sys_(system), run_(run), log_(std::move(log)) {
  for (auto& b : sys_.bodies)
    body_ptrs_.push_back(b.get());
}

void Scheduler::initialise() {
  if (initialised_) return;
  for (const auto* b : body_ptrs_)
    b->check_stability(1.0);
  // The coupling's first geometry update finds the links, marks the solid cells and runs its
  // own stability guard.
  if (sys_.coupling) sys_.coupling->update_geometry({step_, 1.0, run_.threads}, sys_.links);
  initialised_ = true;
}

// The step, phase by phase. docs/timestep.md is this function written as pseudocode; keep the
// two identical.
void Scheduler::step() {
  using clock = std::chrono::steady_clock;
  const StepInfo info{step_, 1.0, run_.threads};
  auto t = clock::now();
  auto lap = [&](Phase p) {
    const auto now = clock::now();
    seconds_[static_cast<int>(p)] += std::chrono::duration<double>(now - t).count();
    t = now;
  };
  Fluid* fluid = sys_.fluid.get();
  BoundaryLinks* links = sys_.coupling ? &sys_.links : nullptr;

  // 1. clear_forces: external-force accumulators of every body := 0
  for (auto* b : body_ptrs_)
    b->nodes().clear_forces();
  lap(Phase::clear_forces);
  // 2. fluid_boundaries: moving bounce-back on walls and body links; momentum per link recorded
  if (fluid) fluid->apply_boundaries(info, links);
  lap(Phase::fluid_boundaries);
  // 3. fluid_collide_stream: one LBM update
  if (fluid) fluid->collide_stream(info);
  lap(Phase::fluid_collide_stream);
  // 4. hydrodynamic_forces: link momenta of phase 2 -> forces on body nodes
  if (sys_.coupling) sys_.coupling->hydrodynamic_forces(info, sys_.links);
  lap(Phase::hydrodynamic_forces);
  // 5. adhesion_forces: bond and repulsion forces on both bodies; topology changes decided
  for (auto& a : sys_.adhesion)
    a->compute_forces(info);
  lap(Phase::adhesion_forces);
  // 6. solid_advance: every body adds its prescribed load and integrates one fluid step with
  //    the forces held fixed
  for (auto* b : body_ptrs_)
    b->advance(info);
  lap(Phase::solid_advance);
  // 7. adhesion_topology: the decisions of phase 5 are applied
  for (auto& a : sys_.adhesion)
    a->apply_topology(info);
  lap(Phase::adhesion_topology);
  // 8. geometry_update: links, solid cells and uncovered cells from the new body positions;
  //    the coupling's own stops (wall Mach number, enclosed fluid volume, and the breathing
  //    check: an oscillation of that volume that keeps growing)
  if (sys_.coupling) sys_.coupling->update_geometry(info, sys_.links);
  lap(Phase::geometry_update);
  ++step_;
  // 9. checks: every check_interval steps, scan every module for NaN/Inf, a fluid above the
  //    lattice limit, a body node faster than kMaxNodeSpeed
  if (step_ % run_.check_interval == 0) check_finite();
  lap(Phase::checks);
  // 10. output: the observer writes what is due at this step
  if (observer_) observer_->on_step(*this);
  lap(Phase::output);
}

void Scheduler::check_finite() const {
  if (sys_.fluid) {
    const std::int64_t c = sys_.fluid->find_non_finite();
    if (c >= 0) {
      const auto e = sys_.fluid->extent();
      const std::int64_t x = c % e.nx, y = (c / e.nx) % e.ny, z = c / (std::int64_t(e.nx) * e.ny);
      const auto f = sys_.fluid->fields();
      throw NumericalInstability(step_, "checks", std::string(sys_.fluid->model()),
                                 fmt::format("cell ({}, {}, {})", x, y, z), f.rho[std::size_t(c)],
                                 "fluid state invalid (NaN/Inf, density <= 0 or velocity above the "
                                 "lattice limit); reduce the driving (wall velocity, body force) "
                                 "or raise tau");
    }
  }
  for (const auto* b : body_ptrs_) {
    const std::int64_t n = b->find_non_finite();
    const auto& nd = b->nodes();
    if (n >= 0)
      throw NumericalInstability(step_, "checks", b->name() + " (" + std::string(b->model()) + ")",
                                 fmt::format("node {}", n), nd.x[std::size_t(n)],
                                 "node position or velocity is NaN/Inf; the solid time step may "
                                 "be unstable (stiffer springs need substeps)");
    // Finite but absurd: a node faster than kMaxNodeSpeed has left every physical regime (an
    // explicit update that diverges passes through such values before it overflows).
    for (std::size_t i = 0; i < nd.size(); ++i) {
      const double v2 = nd.vx[i] * nd.vx[i] + nd.vy[i] * nd.vy[i] + nd.vz[i] * nd.vz[i];
      if (v2 > kMaxNodeSpeed * kMaxNodeSpeed)
        throw NumericalInstability(
            step_, "checks", b->name() + " (" + std::string(b->model()) + ")",
            fmt::format("node {}", i), std::sqrt(v2),
            fmt::format("node speed above {} dx/dt: the body's explicit update has diverged; "
                        "check the body's damping, stiffness and mass (the stability guard "
                        "bounds them for the initial state) and the forces on it",
                        kMaxNodeSpeed));
    }
  }
  checked_step_ = step_;
}

void Scheduler::run(std::int64_t steps, RunObserver* observer) {
  initialise();
  if (run_.threads > 0) omp_set_num_threads(run_.threads);
  observer_ = observer;
  stopped_early_ = false;
  if (observer_) observer_->on_start(*this);
  const std::int64_t end = step_ + steps;
  while (step_ < end) {
    if (observer_ && observer_->stop_requested()) {
      stopped_early_ = true;
      break;
    }
    step();
  }
  // The state the run ends with is checked too: a checkpoint, the summary and a "completed"
  // status are never of a state that has gone bad in the last steps % check_interval steps.
  if (checked_step_ != step_) check_finite();
  if (observer_) observer_->on_finish(*this);
  observer_ = nullptr;
}

void Scheduler::save_state(StateWriter& out) const {
  out.section("scheduler");
  out.put_value<std::int64_t>("step", step_);
  out.put_value<std::uint64_t>("seed", run_.seed);
  out.put_bool("initialised", initialised_);
  if (sys_.fluid) {
    out.section("fluid");
    sys_.fluid->save_state(out);
  }
  for (const auto* b : body_ptrs_) {
    out.section("body:" + b->name());
    b->save_state(out);
  }
  if (sys_.coupling) {
    const BoundaryLinks& L = sys_.links;
    out.section("links");
    out.put("cell", L.cell);
    out.put("q", L.q);
    out.put("ux", L.ux);
    out.put("uy", L.uy);
    out.put("uz", L.uz);
    out.put("px", L.px);
    out.put("py", L.py);
    out.put("pz", L.pz);
    out.section("coupling");
    sys_.coupling->save_state(out);
  }
  for (std::size_t i = 0; i < sys_.adhesion.size(); ++i) {
    out.section("adhesion:" + sys_.adhesion_names[i]);
    sys_.adhesion[i]->save_state(out);
  }
  out.section("timing");
  out.put("phase_seconds", std::span<const double>(seconds_));
}

void Scheduler::load_state(StateReader& in) {
  load(in, false);
}

void Scheduler::start_from_state(StateReader& in) {
  load(in, true);
}

void Scheduler::load(StateReader& in, bool new_run) {
  in.section("scheduler");
  const auto step = in.get_value<std::int64_t>("step");
  if (step < 0) in.fail(fmt::format("negative step {}", step));
  const auto seed = in.get_value<std::uint64_t>("seed");
  if (seed != run_.seed && !new_run)
    in.fail(fmt::format("written with run.seed = {}, the scene has {}", seed, run_.seed));
  const bool was_initialised = in.get_bool("initialised");
  if (sys_.fluid) {
    in.section("fluid");
    sys_.fluid->load_state(in);
  }
  for (auto* b : body_ptrs_) {
    in.section("body:" + b->name());
    b->load_state(in);
  }
  if (sys_.coupling) {
    BoundaryLinks& L = sys_.links;
    const std::size_t max_links =
        sys_.fluid ? sys_.fluid->extent().cells() * std::size_t(sys_.fluid->directions()) : 0;
    in.section("links");
    in.get_resize("cell", L.cell, max_links);
    const std::size_t n = L.cell.size();
    L.resize(n);
    in.get("q", L.q);
    in.get("ux", L.ux);
    in.get("uy", L.uy);
    in.get("uz", L.uz);
    in.get("px", L.px);
    in.get("py", L.py);
    in.get("pz", L.pz);
    const auto cells = std::int64_t(sys_.fluid->extent().cells());
    for (std::size_t i = 0; i < n; ++i)
      if (L.cell[i] < 0 || L.cell[i] >= cells || L.q[i] < 1 || L.q[i] >= sys_.fluid->directions())
        in.fail(fmt::format("link {} has cell {} / direction {} outside the grid", i, L.cell[i],
                            int(L.q[i])));
    in.section("coupling");
    sys_.coupling->load_state(in);
  }
  for (std::size_t i = 0; i < sys_.adhesion.size(); ++i) {
    in.section("adhesion:" + sys_.adhesion_names[i]);
    sys_.adhesion[i]->load_state(in);
  }
  in.section("timing");
  in.get("phase_seconds", std::span<double>(seconds_));
  for (const auto* b : body_ptrs_)
    b->check_stability(1.0);
  step_ = step;
  // A checkpoint taken before the first geometry update (none is: run() initialises first)
  // would still need it.
  initialised_ = was_initialised;
}

double Scheduler::total_seconds() const {
  double s = 0;
  for (double x : seconds_)
    s += x;
  return s;
}

double Scheduler::lattice_updates_per_second() const {
  if (!sys_.fluid) return 0;
  const double t =
      seconds_[int(Phase::fluid_boundaries)] + seconds_[int(Phase::fluid_collide_stream)];
  return t > 0 ? double(sys_.fluid->extent().cells()) * double(step_) / t : 0;
}

std::string Scheduler::timing_table() const {
  const double total = total_seconds();
  std::string s =
      fmt::format("{:<22} {:>12} {:>8} {:>12}\n", "phase", "seconds", "share", "ms/step");
  for (int p = 0; p < phase_count; ++p) {
    const double sec = seconds_[p];
    s += fmt::format("{:<22} {:>12.4f} {:>7.1f}% {:>12.5f}\n", to_string(Phase(p)), sec,
                     total > 0 ? 100 * sec / total : 0.0,
                     step_ > 0 ? 1e3 * sec / double(step_) : 0.0);
  }
  s += fmt::format("{:<22} {:>12.4f} {:>7.1f}% {:>12.5f}\n", "total", total, 100.0,
                   step_ > 0 ? 1e3 * total / double(step_) : 0.0);
  return s;
}

} // namespace capsim
