// `capsim bench adhesion`: the cost of one Bell adhesion step against a D3Q19-sized memory
// reference, and (--sweep) the equilibrium bond count as a function of kappa_over_kT.
//
// Geometry (flat, built from PointBody fixtures, no shell/substrate module needed):
//   substrate: the paper's substrate top layer, 72 x 42 nodes, spacing 1 dx, at z = 0;
//   capsule:   a dense flat patch of N x N nodes (default 20 x 20), spacing 1 dx, centred over
//              the substrate at height z = l_eq. Each patch node has ~37 substrate nodes within
//              r_cut = 4 dx, so the default patch carries ~15,000 bonds once all are formed.
//   The bonds are formed at the start (form_all_bonds) and then reshuffled every step with
//   the paper's rates, so the count stays near 15,000 during the timing.
// References, same process, same thread count: the real fluid step (apply_boundaries +
//   collide_stream) of lbm_d3q19 on the paper's 70 x 40 x 46 box at tau = 1, when that module
//   is registered (the target is stated against it); and
//   a pure D3Q19 streaming copy on the paper's 70 x 40 x 46 box: per cell, 19
//   doubles read from one SoA array and written (shifted by c_q, periodic) to another,
//   OpenMP over z with the same thread count. A real LBM step (collision + streaming +
//   boundaries) costs more, so the ratio reported is an upper bound on adhesion's share.
#include "point_body.hpp"
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/rng.hpp>

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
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

/// Pure D3Q19 streaming (pull) on nx x ny x nz, SoA, periodic; returns seconds per step.
double d3q19_streaming_seconds(int nx, int ny, int nz, int threads, int steps) {
  static const int c[19][3] = {{0, 0, 0},  {1, 0, 0},   {-1, 0, 0},  {0, 1, 0},   {0, -1, 0},
                               {0, 0, 1},  {0, 0, -1},  {1, 1, 0},   {-1, -1, 0}, {1, -1, 0},
                               {-1, 1, 0}, {1, 0, 1},   {-1, 0, -1}, {1, 0, -1},  {-1, 0, 1},
                               {0, 1, 1},  {0, -1, -1}, {0, 1, -1},  {0, -1, 1}};
  const std::size_t n = std::size_t(nx) * std::size_t(ny) * std::size_t(nz);
  std::vector<double> f(19 * n), g(19 * n);
  for (std::size_t k = 0; k < f.size(); ++k)
    f[k] = 1.0 + 1e-3 * double(k % 97);
  auto stream = [&](const std::vector<double>& src, std::vector<double>& dst) {
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int z = 0; z < nz; ++z)
      for (int q = 0; q < 19; ++q) {
        const int zs = (z - c[q][2] + nz) % nz;
        const double* s = src.data() + std::size_t(q) * n;
        double* d = dst.data() + std::size_t(q) * n;
        for (int y = 0; y < ny; ++y) {
          const int ys = (y - c[q][1] + ny) % ny;
          const double* srow = s + (std::size_t(zs) * ny + std::size_t(ys)) * std::size_t(nx);
          double* drow = d + (std::size_t(z) * ny + std::size_t(y)) * std::size_t(nx);
          const int cx = c[q][0];
          // dst[x] = src[(x - cx) mod nx]
          if (cx == 0) {
            std::memcpy(drow, srow, sizeof(double) * std::size_t(nx));
          } else if (cx == 1) {
            drow[0] = srow[nx - 1];
            std::memcpy(drow + 1, srow, sizeof(double) * std::size_t(nx - 1));
          } else {
            std::memcpy(drow, srow + 1, sizeof(double) * std::size_t(nx - 1));
            drow[nx - 1] = srow[0];
          }
        }
      }
  };
  for (int s = 0; s < 3; ++s) {
    stream(f, g);
    f.swap(g);
  }
  std::vector<double> blocks;
  const int per_block = std::max(1, steps / 5);
  for (int b = 0; b < 5; ++b) {
    const auto t0 = Clock::now();
    for (int s = 0; s < per_block; ++s) {
      stream(f, g);
      f.swap(g);
    }
    blocks.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / per_block);
  }
  std::sort(blocks.begin(), blocks.end());
  // Keep the result observable so the copies cannot be optimised away.
  volatile double sink = f[n / 2];
  (void)sink;
  return blocks[2];
}

struct Args {
  int steps = 1000, threads = 0, patch = 20, sweep_steps = 6000;
  bool sweep = false;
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
    if (s == "--steps")
      ok = value(a.steps) && a.steps > 0;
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
      fmt::print(out,
                 "bench adhesion: bad argument '{}'\nusage: [--steps N] [--threads T] "
                 "[--patch N (1..40)] [--set KEY=VALUE ...] [--sweep [--sweep-steps N]]\n",
                 s);
      return 2;
    }
  }
  return 0;
}

void step_once(BellAdhesion& bell, PatchScene& scene, std::int64_t step, int threads) {
  const StepInfo info{step, 1.0, threads};
  scene.clear_forces();
  bell.compute_forces(info);
  bell.apply_topology(info);
}

/// Full fluid step (apply_boundaries + collide_stream), median of 5 blocks; seconds per step.
double fluid_step_seconds(Fluid& fluid, int threads, int steps) {
  std::int64_t step = 0;
  auto once = [&]() {
    const StepInfo info{step++, 1.0, threads};
    fluid.apply_boundaries(info, nullptr);
    fluid.collide_stream(info);
  };
  for (int s = 0; s < 3; ++s)
    once();
  std::vector<double> blocks;
  const int per_block = std::max(1, steps / 5);
  for (int b = 0; b < 5; ++b) {
    const auto t0 = Clock::now();
    for (int s = 0; s < per_block; ++s)
      once();
    blocks.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / per_block);
  }
  std::sort(blocks.begin(), blocks.end());
  return blocks[2];
}

int timing(const Args& a, std::ostream& out, const BenchFluidFactory& make_fluid) {
  const int threads = resolve_threads(a.threads);
  const BellParams params = bench_params(a);
  PatchScene scene(a.patch, params.l_eq);
  BellAdhesion bell(params, 1);
  bell.bind(scene.capsule, scene.substrate);
  bell.form_all_bonds();
  std::int64_t step = 0;
  for (int s = 0; s < 20; ++s)
    step_once(bell, scene, step++, threads); // warm-up: buffers grow
  const std::size_t mem_warm = bell.memory_bytes();

  std::vector<double> blocks;
  double bonds_sum = 0, pairs_sum = 0;
  const int per_block = std::max(1, a.steps / 5);
  for (int b = 0; b < 5; ++b) {
    const auto t0 = Clock::now();
    for (int s = 0; s < per_block; ++s) {
      step_once(bell, scene, step++, threads);
      bonds_sum += double(bell.bond_count());
      pairs_sum += double(bell.pairs_in_range());
    }
    blocks.push_back(std::chrono::duration<double>(Clock::now() - t0).count() / per_block);
  }
  std::sort(blocks.begin(), blocks.end());
  const double t_adh = blocks[2];
  const double t_ref = d3q19_streaming_seconds(70, 40, 46, threads, std::max(50, a.steps / 10));
  const double nsteps = 5.0 * per_block;
  double t_fluid = 0;
  if (make_fluid) {
    const std::unique_ptr<Fluid> fluid = make_fluid();
    t_fluid = fluid_step_seconds(*fluid, threads, std::max(50, a.steps / 10));
  }

  fmt::print(out, "capsim bench adhesion (model bell)\n");
  fmt::print(out,
             "  geometry: substrate 72x42 nodes at z=0 (spacing 1 dx); capsule patch {}x{} "
             "nodes (spacing 1 dx) at z = l_eq = {} dx; r_cut = {} dx\n",
             a.patch, a.patch, params.l_eq, params.r_cut());
  fmt::print(out, "  threads: {}   timed steps: {} (median of 5 blocks)\n", threads, int(nsteps));
  for (const auto& [key, value] : a.sets)
    fmt::print(out, "  set: {} = {}{}\n", key, value,
               params.paper_schedule() ? "" : "  (a model option: the scalar step)");
  fmt::print(out, "  mean bonds: {:.0f}   mean candidate pairs (r < r_cut): {:.0f}\n",
             bonds_sum / nsteps, pairs_sum / nsteps);
  fmt::print(out, "  bonds formed / broken in total: {} / {}\n", bell.formed_total(),
             bell.broken_total());
  fmt::print(out, "  adhesion step:                {:9.1f} us  ({:.1f} ns per bond)\n", 1e6 * t_adh,
             1e9 * t_adh / std::max(1.0, bonds_sum / nsteps));
  fmt::print(out,
             "  D3Q19 streaming 70x40x46:     {:9.1f} us  (19 doubles read + written per "
             "cell, {:.1f} GB/s)\n",
             1e6 * t_ref, 19.0 * 16.0 * 70 * 40 * 46 / t_ref * 1e-9);
  if (t_fluid > 0) {
    fmt::print(out,
               "  D3Q19 fluid step 70x40x46:    {:9.1f} us  (lbm_d3q19, tau 1: apply_boundaries + "
               "collide_stream)\n",
               1e6 * t_fluid);
    fmt::print(out, "  adhesion / fluid step:        {:9.3f}   (target <= 0.15: {})\n",
               t_adh / t_fluid, t_adh / t_fluid <= 0.15 ? "met" : "NOT met");
  } else {
    fmt::print(out, "  D3Q19 fluid step:             not timed (lbm_d3q19 not registered)\n");
  }
  fmt::print(out,
             "  adhesion / streaming:         {:9.3f}   (streaming copy: a lower bound on a "
             "fluid step)\n",
             t_adh / t_ref);
  fmt::print(out, "  adhesion memory after warm-up: {:.2f} MB\n", double(mem_warm) / 1e6);
  return 0;
}

int sweep(const Args& a, std::ostream& out) {
  const int threads = resolve_threads(a.threads);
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
  if (const int rc = parse(args, a, out); rc != 0) return rc;
  try {
    return a.sweep ? sweep(a, out) : timing(a, out, fluid);
  } catch (const ConfigError& e) {
    fmt::print(out, "bench adhesion: {}\n", e.what());
    return 2;
  }
}

} // namespace capsim::adhesion
