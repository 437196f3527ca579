// The "solids" benchmark: see <capsim/bench/solids.hpp>.
#include <capsim/bench/solids.hpp>

#include <capsim/core/bandwidth.hpp>
#include <capsim/core/bench_report.hpp>
#include <capsim/core/registry.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <initializer_list>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>

namespace capsim::bench {

namespace {
using clock_type = std::chrono::steady_clock;

/// Seconds per step of `steps` calls of f.
template <class F>
double per_step(int steps, F&& f) {
  const auto t0 = clock_type::now();
  for (int s = 0; s < steps; ++s)
    f();
  return std::chrono::duration<double>(clock_type::now() - t0).count() / steps;
}

/// The first module of `names` (kind `kind`) that the registry lacks, or "".
std::string missing(const Registry& registry,
                    std::initializer_list<std::pair<const char*, ModuleKind>> names) {
  for (const auto& [name, kind] : names) {
    const Registry::Entry* e = registry.find(name);
    if (!e || e->kind != kind) return name;
  }
  return "";
}

std::unique_ptr<ElasticBody> make_body(const Registry& registry, const char* model,
                                       const std::string& name, const std::string& key_path,
                                       const char* integrator) {
  const ModuleInfo<ElasticBody>& info = registry.body(model);
  BuildContext ctx;
  ctx.name = name;
  ctx.key_path = key_path;
  return info.create(
      ParamSet::from(info.schema, {{"integrator", std::string(integrator)}}, key_path), ctx);
}

constexpr const char* kUsage =
    "usage: capsim bench solids [--steps N] [--reps N] [--threads N[,M...]] [--json]\n"
    "  --steps N     solid steps per repetition (default 1), and as many fluid steps and\n"
    "                copy-bound sweeps after each repetition\n"
    "  --reps N      repetitions (default 200; medians are printed)\n"
    "  --threads N   OpenMP threads, or a list 1,2 (default: OMP_NUM_THREADS when set, else 1 "
    "and 2)\n"
    "  --json        one JSON object instead of the table\n";

struct Options {
  int steps = 1, reps = 200;
  std::vector<int> threads;
  bool json = false;
};

bool parse_count(const std::string& s, int& v, int max) {
  char* end = nullptr;
  const long r = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || r < 1 || r > max) return false;
  v = int(r);
  return true;
}

// Reads the arguments; returns -1 to go on, else the exit code (help printed, or an error).
int parse_options(const std::vector<std::string>& args, Options& o, std::ostream& out) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    bool ok = true;
    if (a == "--help" || a == "-h") {
      out << kUsage;
      return 0;
    } else if (a == "--json") {
      o.json = true;
    } else if ((a == "--steps" || a == "--reps") && i + 1 < args.size()) {
      ok = parse_count(args[++i], a == "--steps" ? o.steps : o.reps, 1000000);
    } else if (a == "--threads" && i + 1 < args.size()) {
      o.threads.clear();
      std::stringstream ss(args[++i]);
      std::string item;
      while (ok && std::getline(ss, item, ','))
        ok = parse_count(item, o.threads.emplace_back(), 1024);
      ok = ok && !o.threads.empty();
    } else {
      ok = false;
    }
    if (!ok) {
      out << "bench solids: bad argument '" << a << "'"
          << (args[i] != a ? " '" + args[i] + "'" : std::string()) << "\n"
          << kUsage;
      return 2;
    }
  }
  // Without --threads: OMP_NUM_THREADS when set, else 1 and 2 threads.
  if (o.threads.empty()) {
    if (const std::optional<int> env = omp_num_threads_env())
      o.threads = {*env};
    else
      o.threads = {1, 2};
  }
  return -1;
}
} // namespace

int run_solids_benchmark(const Registry& registry, const std::vector<std::string>& args,
                         std::ostream& out) {
  Options o;
  if (const int rc = parse_options(args, o, out); rc >= 0) return rc;
  if (const std::string m = missing(registry, {{"lsm_substrate", ModuleKind::Body},
                                               {"lsm_shell", ModuleKind::Body},
                                               {"lbm_d3q19", ModuleKind::Fluid}});
      !m.empty()) {
    out << "solids benchmark: needs the module '" << m
        << "', which the registry it runs from does not have\n";
    return 2;
  }
  // The paper's bodies (the modules' defaults: substrate 72 x 42 x 9, k = 5e-6; shell R = 12.5,
  // 3 layers, 642 nodes per layer, k = 1e-4), one pair per integrator, built through the
  // registry's factories.
  const char* methods[2] = {"rk4", "verlet"};
  std::unique_ptr<ElasticBody> substrate[2], shell[2];
  for (int i = 0; i < 2; ++i) {
    substrate[i] = make_body(registry, "lsm_substrate", "substrate", "bodies[1]", methods[i]);
    shell[i] = make_body(registry, "lsm_shell", "capsule", "bodies[0]", methods[i]);
  }

  // Fluid reference: the real D3Q19 step of the paper's box (walls as in the paper's cell).
  const ModuleInfo<Fluid>& lbm = registry.fluid("lbm_d3q19");
  BuildContext fluid_ctx;
  fluid_ctx.name = "fluid";
  fluid_ctx.key_path = "fluid";
  const std::unique_ptr<Fluid> fluid = lbm.create(ParamSet::from(lbm.schema,
                                                                 {{"nx", std::int64_t(70)},
                                                                  {"ny", std::int64_t(40)},
                                                                  {"nz", std::int64_t(46)},
                                                                  {"tau", 1.0}},
                                                                 "fluid"),
                                                  fluid_ctx);
  std::int64_t fluid_step = 0;
  const GridExtent ext = fluid->extent();

  BenchReport report;
  report.benchmark = "solids";
  report.kernel = fmt::format("one solid step (advance, dt 1) of the paper's substrate ({} "
                              "nodes) and shell ({} nodes), the modules' defaults",
                              substrate[0]->nodes().size(), shell[0]->nodes().size());
  report.fluid = fmt::format("lbm_d3q19 {}x{}x{}, tau 1, apply_boundaries + collide_stream", ext.nx,
                             ext.ny, ext.nz);
  report.nx = ext.nx;
  report.ny = ext.ny;
  report.nz = ext.nz;
  report.q = fluid->directions();
  report.steps = o.steps;
  report.reps = o.reps;
  report.notes = {{"substrate_nodes", std::to_string(substrate[0]->nodes().size()), true},
                  {"shell_nodes", std::to_string(shell[0]->nodes().size()), true}};
  report.targets = {{"rk4/total", 1.0}};
  for (const int t : o.threads) {
    InPlaceCopy bound(ext.cells(), report.q, t);
    const StepInfo info{0, 1.0, t};
    // Warm-up: page faults, thread pool, caches.
    time_fluid_steps(*fluid, fluid_step, t, 5);
    bound.time(5);
    for (int i = 0; i < 2; ++i) {
      per_step(5, [&] { substrate[i]->advance(info); });
      per_step(5, [&] { shell[i]->advance(info); });
    }
    // Cases of this thread count: per method substrate, shell, total.
    const std::size_t first = report.cases.size();
    for (const char* m : methods)
      for (const char* part : {"substrate", "shell", "total"})
        report.cases.push_back({fmt::format("{}/{}", m, part), t, {}, {}, {}});
    for (int r = 0; r < o.reps; ++r) {
      const double tf = time_fluid_steps(*fluid, fluid_step, t, o.steps) / o.steps;
      const double tb = bound.time(o.steps) / o.steps;
      for (int i = 0; i < 2; ++i) {
        const double ts = per_step(o.steps, [&] { substrate[i]->advance(info); });
        const double tc = per_step(o.steps, [&] { shell[i]->advance(info); });
        const double kernel[3] = {ts, tc, ts + tc};
        for (int p = 0; p < 3; ++p) {
          BenchCase& c = report.cases[first + std::size_t(3 * i + p)];
          c.kernel.push_back(kernel[p]);
          c.fluid.push_back(tf);
          c.bound.push_back(tb);
        }
      }
    }
  }
  for (int i = 0; i < 2; ++i)
    if (substrate[i]->find_non_finite() >= 0 || shell[i]->find_non_finite() >= 0) {
      out << "error: non-finite state after the benchmark\n";
      return 1;
    }
  if (o.json)
    print_json(report, out);
  else
    print_table(report, out);
  return 0;
}

} // namespace capsim::bench

namespace capsim::modules {

void register_solids_bench(Registry& registry) {
  registry.add_benchmark(
      {"solids",
       "time per solid step (paper substrate + shell, RK4/Verlet) vs the D3Q19 fluid step "
       "of the paper's box and its in-place copy bound",
       [](const Registry& reg, const std::vector<std::string>& args, std::ostream& out) {
         return bench::run_solids_benchmark(reg, args, out);
       }});
}

} // namespace capsim::modules
