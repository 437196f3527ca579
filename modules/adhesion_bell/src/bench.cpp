// `capsim bench adhesion`: the cost of one Bell adhesion step against the real fluid step and
// the in-place copy bound of the paper's lattice, and (--sweep) the equilibrium bond count as a
// function of kappa_over_kT.
//
// Geometry (flat, built from PointBody fixtures, no shell/substrate module needed):
//   substrate: the paper's substrate top layer, 72 x 42 nodes, spacing 1 dx, at z = 0;
//   capsule:   a dense flat patch of N x N nodes (default 20 x 20), spacing 1 dx, centred over
//              the substrate at height z = l_eq. Each patch node has ~37 substrate nodes within
//              r_cut = 4 dx, so the default patch carries ~15,000 bonds once all are formed.
//   The bonds are formed at the start (form_all_bonds) and then reshuffled every step with
//   the paper's rates, so the count stays near 15,000 during the timing.
// References, same process, same thread count, run after each repetition of the adhesion
// steps (as many steps as the repetition had): the real fluid step (apply_boundaries +
// collide_stream) of lbm_d3q19 on the paper's 70 x 40 x 46 box at tau = 1, when that module is
// registered (the target is stated against it); and the in-place copy bound of the same
// lattice (capsim/core/bandwidth.hpp: one array, 19 doubles read + 19 written per cell,
// 304 B/cell). The report: capsim/core/bench_report.hpp.
#include "point_body.hpp"
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/bandwidth.hpp>
#include <capsim/core/bench_report.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/rng.hpp>

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <omp.h>

namespace capsim::adhesion {

namespace {

using Clock = std::chrono::steady_clock;

struct PatchScene {
  PointBody capsule{"capsule"};
  PointBody substrate{"substrate"};
  PatchScene(int patch, double height) {
    for (int y = 0; y < 42; ++y)
      for (int x = 0; x < 72; ++x)
        substrate.add(x, y, 0.0);
    const double x0 = 35.5 - 0.5 * (patch - 1), y0 = 20.5 - 0.5 * (patch - 1);
    for (int y = 0; y < patch; ++y)
      for (int x = 0; x < patch; ++x)
        capsule.add(x0 + x, y0 + y, height);
  }
  void clear_forces() {
    capsule.nodes().clear_forces();
    substrate.nodes().clear_forces();
  }
};

struct Args {
  int steps = 1000, reps = 5, threads = 0, patch = 20, sweep_steps = 6000;
  bool sweep = false, json = false;
  std::vector<std::pair<std::string, std::string>> sets; // --set KEY=VALUE (bell keys)
};

/// The model timed: bell's defaults with the --set values (a bell schema key and a value in
/// YAML scalar form: integer, real, true/false or a word). Throws ConfigError for a bad one.
BellParams bench_params(const Args& a) {
  const Schema& schema = BellParams::schema();
  ParamSet ps = ParamSet::from(schema, {}, "bench");
  for (const auto& [key, text] : a.sets) {
    const ParamSpec* spec = schema.find(key);
    if (!spec)
      throw ConfigError("bench." + key, text, "a key of model bell", "", "unknown parameter");
    ParamValue v = text;
    char* end = nullptr;
    if (spec->type == ParamType::Bool && (text == "true" || text == "false"))
      v = text == "true";
    else if (spec->type == ParamType::Int && (std::strtoll(text.c_str(), &end, 10), *end == 0))
      v = std::int64_t(std::strtoll(text.c_str(), nullptr, 10));
    else if (spec->type == ParamType::Real && (std::strtod(text.c_str(), &end), *end == 0))
      v = std::strtod(text.c_str(), nullptr);
    ps.set(*spec, v, "bench");
  }
  return BellParams::from(ps);
}

constexpr const char* kUsage =
    "usage: capsim bench adhesion [--steps N] [--reps N] [--threads N] [--patch N] "
    "[--set KEY=VALUE ...] [--json]\n"
    "       capsim bench adhesion --sweep [--sweep-steps N] [--patch N] [--threads N]\n"
    "  --steps N        timed adhesion steps in all (default 1000), in --reps repetitions of\n"
    "                   N/reps steps, each followed by as many fluid steps and copy-bound sweeps\n"
    "  --reps N         repetitions (default 5; medians are printed)\n"
    "  --threads N      OpenMP threads (default: OMP_NUM_THREADS when set, else OpenMP's "
    "default)\n"
    "  --patch N        capsule patch of N x N nodes, 1 to 40 (default 20)\n"
    "  --set KEY=VALUE  a bell parameter (repeatable; e.g. --set decision_interval=10)\n"
    "  --json           one JSON object instead of the table\n"
    "  --sweep          equilibrium bond count vs kappa_over_kT instead of the timing\n"
    "  --sweep-steps N  steps per kappa_over_kT value of --sweep (default 6000)\n";

// Reads the arguments: 0 to go on, -1 after --help, else 2 (an error, printed).
int parse(const std::vector<std::string>& args, Args& a, std::ostream& out) {
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& s = args[k];
    auto value = [&](int& v) {
      if (k + 1 >= args.size()) return false;
      try {
        v = std::stoi(args[++k]);
      } catch (const std::exception&) {
        return false;
      }
      return v >= 0;
    };
    bool ok = true;
    if (s == "--help" || s == "-h") {
      out << kUsage;
      return -1;
    } else if (s == "--steps")
      ok = value(a.steps) && a.steps > 0;
    else if (s == "--reps")
      ok = value(a.reps) && a.reps > 0;
    else if (s == "--json")
      a.json = true;
    else if (s == "--threads")
      ok = value(a.threads);
    else if (s == "--patch")
      ok = value(a.patch) && a.patch > 0 && a.patch <= 40;
    else if (s == "--sweep-steps")
      ok = value(a.sweep_steps) && a.sweep_steps > 0;
    else if (s == "--sweep")
      a.sweep = true;
    else if (s == "--set" && k + 1 < args.size() && args[k + 1].find('=') != std::string::npos) {
      const std::string& kv = args[++k];
      a.sets.emplace_back(kv.substr(0, kv.find('=')), kv.substr(kv.find('=') + 1));
    } else
      ok = false;
    if (!ok) {
      fmt::print(out, "bench adhesion: bad argument '{}'\n{}", s, kUsage);
      return 2;
    }
  }
  if (a.sweep && a.json) {
    fmt::print(out, "bench adhesion: --json reports the timing, not --sweep\n{}", kUsage);
    return 2;
  }
  return 0;
}

void step_once(BellAdhesion& bell, PatchScene& scene, std::int64_t step, int threads) {
  const StepInfo info{step, 1.0, threads};
  scene.clear_forces();
  bell.compute_forces(info);
  bell.apply_topology(info);
}

int timing(const Args& a, std::ostream& out, const BenchFluidFactory& make_fluid) {
  const int threads = bench::pick_threads(a.threads, omp_get_max_threads());
  const BellParams params = bench_params(a);
  PatchScene scene(a.patch, params.l_eq);
  BellAdhesion bell(params, 1);
  bell.bind(scene.capsule, scene.substrate);
  bell.form_all_bonds();
  std::int64_t step = 0;
  for (int s = 0; s < 20; ++s)
    step_once(bell, scene, step++, threads); // warm-up: buffers grow
  const std::size_t mem_warm = bell.memory_bytes();

  // The references: the fluid step of the paper's box (when lbm_d3q19 is registered) and the
  // in-place copy bound of the same lattice, with the adhesion's threads.
  const std::unique_ptr<Fluid> fluid = make_fluid ? make_fluid() : nullptr;
  const GridExtent ext = fluid ? fluid->extent() : GridExtent{70, 40, 46};
  const int q = fluid ? fluid->directions() : 19;
  InPlaceCopy bound(ext.cells(), q, threads);
  std::int64_t fluid_step = 0;
  if (fluid) bench::time_fluid_steps(*fluid, fluid_step, threads, 3);
  bound.time(3);

  bench::BenchCase c{"bell", threads, {}, {}, {}};
  double bonds_sum = 0, pairs_sum = 0;
  const int per_block = std::max(1, a.steps / a.reps);
  for (int b = 0; b < a.reps; ++b) {
    const auto t0 = Clock::now();
    for (int s = 0; s < per_block; ++s) {
      step_once(bell, scene, step++, threads);
      bonds_sum += double(bell.bond_count());
      pairs_sum += double(bell.pairs_in_range());
    }
    c.kernel.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / per_block);
    if (fluid)
      c.fluid.push_back(bench::time_fluid_steps(*fluid, fluid_step, threads, per_block) /
                        per_block);
    c.bound.push_back(bound.time(per_block) / per_block);
  }
  const double nsteps = double(a.reps) * per_block;
  const double mean_bonds = bonds_sum / nsteps;

  bench::BenchReport report;
  report.benchmark = "adhesion";
  report.kernel = "one Bell adhesion step (compute_forces + apply_topology, model bell)";
  if (fluid)
    report.fluid = fmt::format("lbm_d3q19 {}x{}x{}, tau 1, apply_boundaries + collide_stream",
                               ext.nx, ext.ny, ext.nz);
  report.nx = ext.nx;
  report.ny = ext.ny;
  report.nz = ext.nz;
  report.q = q;
  report.steps = per_block;
  report.reps = a.reps;
  report.notes = {
      {"geometry", fmt::format("substrate 72x42 nodes at z=0 (spacing 1 dx); capsule patch {}x{} "
                               "nodes (spacing 1 dx) at z = l_eq = {} dx; r_cut = {} dx",
                               a.patch, a.patch, params.l_eq, params.r_cut())},
      {"patch", std::to_string(a.patch), true},
      {"mean_bonds", fmt::format("{:.0f}", mean_bonds), true},
      {"mean_candidate_pairs", fmt::format("{:.0f}", pairs_sum / nsteps), true},
      {"bonds_formed_total", std::to_string(bell.formed_total()), true},
      {"bonds_broken_total", std::to_string(bell.broken_total()), true},
      {"ns_per_bond",
       fmt::format("{:.2f}", 1e9 * bench::median(c.kernel) / std::max(1.0, mean_bonds)), true},
      {"memory_mb_after_warmup", fmt::format("{:.2f}", double(mem_warm) / 1e6), true}};
  for (const auto& [key, value] : a.sets)
    report.notes.push_back(
        {"set " + key,
         value + (params.paper_schedule() ? "" : " (a model option: the scalar step)")});
  report.cases = {std::move(c)};
  report.targets = {{"bell", 0.15}};
  if (a.json)
    bench::print_json(report, out);
  else
    bench::print_table(report, out);
  return 0;
}

int sweep(const Args& a, std::ostream& out) {
  const int threads = bench::pick_threads(a.threads, omp_get_max_threads());
  const double values[] = {0.25, 0.5, 1.0, 2.1, 4.0, 8.0, 16.0};
  fmt::print(out, "capsim bench adhesion --sweep: equilibrium Bell bond count vs kappa_over_kT\n");
  fmt::print(out,
             "  geometry as the benchmark (patch {}x{} at z = l_eq: every pair has r in [l_eq, "
             "r_cut)); paper rates k_on = 1e-3, k_off = 1.67e-5, r0*kappa/kT = 0.9/dx\n",
             a.patch, a.patch);
  fmt::print(out,
             "  expected = sum over candidate pairs of w_f/(w_f + w_r) (stationary state "
             "of the per-step chain);\n  simulated = mean bond count over {} steps started "
             "from a sample of that state\n",
             a.sweep_steps);
  fmt::print(out, "  {:>13} {:>7} {:>10} {:>10} {:>8}\n", "kappa_over_kT", "pairs", "expected",
             "simulated", "bound%");
  for (double q : values) {
    BellParams params = bench_params(a);
    params.kappa_over_kT = q;
    PatchScene scene(a.patch, params.l_eq);
    BellAdhesion bell(params, 1);
    bell.bind(scene.capsule, scene.substrate);
    bell.form_all_bonds(); // lists every candidate pair
    const std::vector<std::int32_t> pa(bell.bond_nodes_a().begin(), bell.bond_nodes_a().end());
    const std::vector<std::int32_t> pb(bell.bond_nodes_b().begin(), bell.bond_nodes_b().end());
    const CounterRng init(1, streams::initial_conditions);
    std::vector<std::int32_t> sa, sb;
    double expected = 0;
    const auto& cn = scene.capsule.nodes();
    const auto& sn = scene.substrate.nodes();
    for (std::size_t k = 0; k < pa.size(); ++k) {
      const auto i = std::size_t(pa[k]), j = std::size_t(pb[k]);
      const double r = std::hypot(cn.x[i] - sn.x[j], cn.y[i] - sn.y[j], cn.z[i] - sn.z[j]);
      const double wf = bell.physics().w_formation(r, 1.0), wr = bell.physics().w_rupture(r, 1.0);
      const double pi = wf / (wf + wr);
      expected += pi;
      if (init.uniform(0, k) < pi) {
        sa.push_back(pa[k]);
        sb.push_back(pb[k]);
      }
    }
    bell.set_bonds(sa, sb);
    double sum = 0;
    std::int64_t step = 0;
    for (int s = 0; s < a.sweep_steps; ++s) {
      step_once(bell, scene, step++, threads);
      sum += double(bell.bond_count());
    }
    const double sim = sum / a.sweep_steps;
    fmt::print(out, "  {:>13.3g} {:>7} {:>10.1f} {:>10.1f} {:>7.1f}%\n", q, pa.size(), expected,
               sim, 100.0 * expected / double(pa.size()));
  }
  return 0;
}

} // namespace

int run_adhesion_benchmark(const std::vector<std::string>& args, std::ostream& out) {
  return run_adhesion_benchmark(args, out, BenchFluidFactory{});
}

int run_adhesion_benchmark(const std::vector<std::string>& args, std::ostream& out,
                           const BenchFluidFactory& fluid) {
  Args a;
  if (const int rc = parse(args, a, out); rc != 0) return rc < 0 ? 0 : rc;
  try {
    return a.sweep ? sweep(a, out) : timing(a, out, fluid);
  } catch (const ConfigError& e) {
    fmt::print(out, "bench adhesion: {}\n", e.what());
    return 2;
  }
}

} // namespace capsim::adhesion
