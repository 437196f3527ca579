// benchmark.cpp -- `capsim bench coupling`: the coupling's share of the step for the paper's
// scene geometry: the 70x40x46 D3Q19 box (tau 1, top wall moving), a 3-layer lsm_shell capsule
// of outer radius 12.5 whose lowest point is 1.5 dx above a flat substrate surface (72 x 42
// nodes spanning the periodic box at z = 8.5, the top of a 9-layer substrate). The capsule
// drifts at 1e-3 dx/dt so that cells are covered and uncovered as in a run. Each repetition runs
// `steps` steps of the scene and then as many sweeps of the in-place copy bound of its lattice
// (capsim/core/bandwidth.hpp: one array, 19 doubles read + 19 written per cell, 304 B/cell),
// same threads. Reported (capsim/core/bench_report.hpp): per case (hydrodynamic_forces,
// geometry_update, their sum `coupling`, and solid_advance for reference) the median per-step
// time, the median of the scene's fluid phases (boundaries + collide_stream, the reference the
// target is stated against) and of the copy bound, and the medians of the per-repetition
// ratios.
//
// The fluid and the shell are built through the factories of the registry the benchmark runs
// from (lbm_d3q19, lsm_shell), so this module does not link them.
#include <capsim/core/bandwidth.hpp>
#include <capsim/core/bench_report.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/core/scheduler.hpp>
#include <capsim/coupling/bounce_back.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <numbers>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace capsim::coupling {

namespace {

/// The substrate's top surface as a fixed quad grid (the coupling sees only the surface).
class FlatSurface final : public ElasticBody {
public:
  FlatSurface(int mx, int my, double x0, double y0, double z) : ElasticBody("substrate") {
    nodes_.resize(std::size_t(mx) * std::size_t(my));
    for (int j = 0; j < my; ++j)
      for (int i = 0; i < mx; ++i) {
        const std::size_t n = std::size_t(i) + std::size_t(mx) * std::size_t(j);
        nodes_.x[n] = x0 + i;
        nodes_.y[n] = y0 + j;
        nodes_.z[n] = z;
        nodes_.fixed[n] = 1;
      }
    Surface top{"top", 4, {}};
    for (int j = 0; j + 1 < my; ++j)
      for (int i = 0; i + 1 < mx; ++i) {
        const std::int32_t a = i + mx * j;
        top.faces.insert(top.faces.end(), {a, a + 1, a + 1 + mx, a + mx});
      }
    surfaces_.push_back(std::move(top));
  }
  std::string_view model() const override { return "flat_surface"; }
  std::span<const Surface> surfaces() const override { return surfaces_; }
  std::span<const std::int32_t> adhesive_nodes() const override { return {}; }
  double node_mass() const override { return 1.0; }
  void check_stability(double) const override {}
  void advance(const StepInfo&) override {}
  double elastic_energy() const override { return 0.0; }
  void report(GroupReport&, const Units&) const override {}
  void observe(Observables&) const override {}
  std::size_t memory_bytes() const override { return nodes_.memory_bytes(); }

private:
  std::vector<Surface> surfaces_;
};

/// A body with another body's nodes and surfaces that never moves (--frozen): the coupling's
/// cost does not depend on the shell's dynamics.
class Frozen final : public ElasticBody {
public:
  explicit Frozen(const ElasticBody& b) : ElasticBody(b.name()) {
    nodes_ = b.nodes();
    for (const Surface& s : b.surfaces())
      surfaces_.push_back(s);
  }
  std::string_view model() const override { return "frozen"; }
  std::span<const Surface> surfaces() const override { return surfaces_; }
  std::span<const std::int32_t> adhesive_nodes() const override { return {}; }
  // never moves: a fixed rigid body for the coupling's stability guard
  double node_mass() const override { return 1.0; }
  BodyMotion motion() const override { return BodyMotion::fixed; }
  void check_stability(double) const override {}
  void advance(const StepInfo&) override {}
  double elastic_energy() const override { return 0.0; }
  void report(GroupReport&, const Units&) const override {}
  void observe(Observables&) const override {}
  std::size_t memory_bytes() const override { return nodes_.memory_bytes(); }

private:
  std::vector<Surface> surfaces_;
};

/// Builds module `name` of `kind` through the registry, or returns null after telling `out`
/// that this build has no such module.
template <class Interface, class Lookup>
std::unique_ptr<Interface>
build(const Registry& registry, const char* name, ModuleKind kind, Lookup lookup,
      std::initializer_list<std::pair<std::string, ParamValue>> values, const std::string& instance,
      const std::string& key_path, std::ostream& out) {
  const Registry::Entry* e = registry.find(name);
  if (!e || e->kind != kind) {
    out << "capsim bench coupling: the paper's geometry needs the " << to_string(kind)
        << " module '" << name << "', which the registry it runs from does not have\n";
    return nullptr;
  }
  const auto& info = lookup(name);
  BuildContext ctx;
  ctx.name = instance;
  ctx.key_path = key_path;
  return info.create(ParamSet::from(info.schema, values, key_path), ctx);
}

constexpr const char* kUsage =
    "usage: capsim bench coupling [--steps N] [--reps N] [--threads N] [--warmup N] "
    "[--static] [--frozen] [--json] [--hash N]\n"
    "  --steps N    steps per repetition (default 200), each repetition followed by as many\n"
    "               sweeps of the lattice's in-place copy bound\n"
    "  --reps N     repetitions (default 5; medians are printed)\n"
    "  --threads N  OpenMP threads (default: OMP_NUM_THREADS when set, else 1)\n"
    "  --warmup N   steps before the first repetition (default 20)\n"
    "  --static     the capsule does not drift (default: 1e-3 dx/dt along x)\n"
    "  --frozen     the capsule's nodes never move (the coupling's cost without the shell's "
    "dynamics)\n"
    "  --json       one JSON object instead of the table\n"
    "  --hash N     instead of timing: a checksum of the whole state after each of N steps\n";

/// --hash: a checksum of the whole state after every step (node positions, velocities,
/// forces, the fluid's fields and cell flags, the coupling's counters, ledger and momentum in
/// transit), to check that a change of the coupling's code leaves the results bit-for-bit the
/// same. Prints one line per step.
void print_hashes(System& sys, Scheduler& sched, int hash_steps, std::ostream& out) {
  const auto* cpl = static_cast<const BounceBack*>(sys.coupling.get());
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i)
      h = (h ^ b[i]) * 1099511628211ull;
  };
  auto mixv = [&](const auto& v) { mix(v.data(), v.size() * sizeof(v[0])); };
  for (int st = 0; st < hash_steps; ++st) {
    sched.run(1);
    for (auto& b : sys.bodies) {
      const NodeSet& nd = b->nodes();
      for (const auto* v : {&nd.x, &nd.y, &nd.z, &nd.vx, &nd.vy, &nd.vz, &nd.fx, &nd.fy, &nd.fz})
        mixv(*v);
    }
    const FluidFields F = sys.fluid->fields();
    mixv(F.rho);
    mixv(F.ux);
    mixv(F.uy);
    mixv(F.uz);
    mixv(F.flags);
    const auto& cs = cpl->stats();
    const double vals[] = {double(cs.links),
                           double(cs.solid_cells),
                           double(cs.covered),
                           double(cs.uncovered),
                           cs.ledger(),
                           double(cpl->body_links(0)),
                           double(cpl->body_links(1))};
    mix(vals, sizeof vals);
    const auto tr = cpl->momentum_in_transit();
    mix(tr.data(), sizeof(double) * 3);
    for (std::size_t b = 0; b < sys.bodies.size(); ++b)
      mix(cpl->body_force(b).data(), sizeof(double) * 3);
    out << fmt::format("step {} hash {:016x}\n", st + 1, h);
  }
}

} // namespace

int run_benchmark(const Registry& registry, const std::vector<std::string>& args,
                  std::ostream& out) {
  int steps = 200, reps = 5, threads = 0, warmup = 20, hash_steps = 0;
  double drift = 1e-3;
  bool frozen = false, json = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    auto next = [&](int& v) {
      if (i + 1 >= args.size())
        throw ConfigError("bench coupling " + args[i], "", "an integer", "");
      v = std::stoi(args[++i]);
      if (v < 1) throw ConfigError("bench coupling " + args[i - 1], args[i], ">= 1", "");
    };
    if (args[i] == "--help" || args[i] == "-h") {
      out << kUsage;
      return 0;
    } else if (args[i] == "--json")
      json = true;
    else if (args[i] == "--steps")
      next(steps);
    else if (args[i] == "--reps")
      next(reps);
    else if (args[i] == "--threads")
      next(threads);
    else if (args[i] == "--warmup")
      next(warmup);
    else if (args[i] == "--static")
      drift = 0.0;
    else if (args[i] == "--frozen")
      frozen = true;
    else if (args[i] == "--hash")
      next(hash_steps);
    else {
      out << "bench coupling: unknown argument '" << args[i] << "'\n" << kUsage;
      return 2;
    }
  }
  threads = bench::pick_threads(threads, 1);
  System sys(Units::paper());
  sys.fluid = build<Fluid>(
      registry, "lbm_d3q19",
      ModuleKind::Fluid, [&](const std::string& n) -> const auto& { return registry.fluid(n); },
      {{"nx", std::int64_t(70)},
       {"ny", std::int64_t(40)},
       {"nz", std::int64_t(46)},
       {"tau", 1.0},
       {"top_wall_velocity", 1e-4}},
      "fluid", "fluid", out);
  // neutrally buoyant node mass 4 pi R^2 h/(3 * 642) = 3.06: node mass 1 is refused by the
  // coupling's stability guard (docs/modules/coupling_bounce_back.md)
  auto shell = build<ElasticBody>(
      registry, "lsm_shell",
      ModuleKind::Body, [&](const std::string& n) -> const auto& { return registry.body(n); },
      {{"center", Vec3{35.0, 20.0, 8.5 + 1.5 + 12.5}},
       {"radius", 12.5},
       {"mass", 4.0 * std::numbers::pi * 12.5 * 12.5 * 3.0 / (3.0 * 642.0)}},
      "capsule", "bodies[0]", out);
  if (!sys.fluid || !shell) return 2;
  for (auto& v : shell->nodes().vx)
    v = drift;
  if (frozen)
    sys.bodies.push_back(std::make_unique<Frozen>(*shell));
  else
    sys.bodies.push_back(std::move(shell));
  sys.bodies.push_back(std::make_unique<FlatSurface>(72, 42, -1.0, -1.0, 8.5));
  sys.coupling = std::make_unique<BounceBack>(BounceBackParams{});
  std::vector<ElasticBody*> ptrs;
  for (auto& b : sys.bodies)
    ptrs.push_back(b.get());
  sys.coupling->bind(*sys.fluid, ptrs);

  RunConfig rc;
  rc.threads = threads;
  rc.check_interval = 1000000;
  Scheduler sched(sys, rc);
  if (hash_steps > 0) {
    print_hashes(sys, sched, hash_steps, out);
    return 0;
  }
  sched.run(warmup);
  const GridExtent ext = sys.fluid->extent();
  InPlaceCopy bound(ext.cells(), sys.fluid->directions(), threads);
  bound.time(std::max(1, warmup / 4));
  const char* names[4] = {"hydrodynamic_forces", "geometry_update", "coupling", "solid_advance"};
  std::vector<bench::BenchCase> cases;
  for (const char* n : names)
    cases.push_back({n, threads, {}, {}, {}});
  for (int r = 0; r < reps; ++r) {
    const auto before = sched.phase_seconds();
    sched.run(steps);
    const auto after = sched.phase_seconds();
    const double tb = bound.time(steps) / steps;
    auto sec = [&](Phase p) {
      return (after[std::size_t(p)] - before[std::size_t(p)]) / double(steps);
    };
    const double f = sec(Phase::fluid_boundaries) + sec(Phase::fluid_collide_stream);
    const double h = sec(Phase::hydrodynamic_forces), g = sec(Phase::geometry_update);
    const double kernel[4] = {h, g, h + g, sec(Phase::solid_advance)};
    for (std::size_t c = 0; c < cases.size(); ++c) {
      cases[c].kernel.push_back(kernel[c]);
      cases[c].fluid.push_back(f);
      cases[c].bound.push_back(tb);
    }
  }
  const auto* cpl = static_cast<const BounceBack*>(sys.coupling.get());
  const auto& st = cpl->stats();
  bench::BenchReport report;
  report.benchmark = "coupling";
  report.kernel = fmt::format("the coupling phases of a step, capsule R=12.5 (3 x 642 nodes{}) "
                              "above a 72x42 substrate surface, {} warm-up steps",
                              frozen      ? ", frozen"
                              : drift > 0 ? ", drifting"
                                          : "",
                              warmup);
  report.fluid = fmt::format("the same scene's fluid phases (boundaries + collide_stream), "
                             "lbm_d3q19 {}x{}x{}, tau 1",
                             ext.nx, ext.ny, ext.nz);
  report.nx = ext.nx;
  report.ny = ext.ny;
  report.nz = ext.nz;
  report.q = sys.fluid->directions();
  report.steps = steps;
  report.reps = reps;
  report.notes = {{"links", std::to_string(st.links), true},
                  {"capsule_links", std::to_string(cpl->body_links(0)), true},
                  {"substrate_links", std::to_string(cpl->body_links(1)), true},
                  {"solid_cells", std::to_string(st.solid_cells), true},
                  {"covered", std::to_string(st.covered), true},
                  {"uncovered", std::to_string(st.uncovered), true},
                  {"drift", fmt::format("{}", frozen ? 0.0 : drift), true},
                  {"frozen", frozen ? "true" : "false", true}};
  report.cases = std::move(cases);
  report.targets = {{"coupling", 0.30}};
  if (json)
    bench::print_json(report, out);
  else
    bench::print_table(report, out);
  return 0;
}

} // namespace capsim::coupling
