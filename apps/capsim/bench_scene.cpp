// `capsim bench scene`: see bench_scene.hpp.
//
// Each repetition runs `steps` steps of the scene (no outputs) and then the same number of
// sweeps of the in-place copy of the scene's lattice (capsim/core/bandwidth.hpp), back to
// back, with the same threads; a ratio is taken per repetition (step time over copy time),
// and every figure printed is the median over the repetitions.
#include "bench_scene.hpp"

#include <capsim/capsim.hpp>
#include <capsim/core/bandwidth.hpp>
#include <capsim/core/bench_report.hpp>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <string>
#include <vector>

namespace {

using capsim::bench::median;

struct Options {
  std::string scene;
  std::vector<std::string> sets;
  int steps = 100, warmup = 20, reps = 5, threads = 0;
  bool json = false;
};

struct Result {
  std::array<std::vector<double>, capsim::phase_count> phase; ///< seconds per step, per rep
  std::vector<double> step, copy, ratio;                      ///< per rep
};

} // namespace

int run_scene_benchmark(const capsim::Registry& registry, const std::vector<std::string>& args,
                        std::ostream& out) {
  Options o;
  CLI::App app("the time per step of a scene, in all and per phase, against the in-place copy "
               "bound of its lattice measured in the same process",
               "capsim bench scene");
  app.add_option("SCENE", o.scene, "scene file")->required();
  app.add_option("--set", o.sets, "override a scene key (repeatable)");
  app.add_option("--steps", o.steps, "steps per repetition")->check(CLI::PositiveNumber);
  app.add_option("--warmup", o.warmup, "steps before the first repetition")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--reps", o.reps, "repetitions (medians are printed)")->check(CLI::PositiveNumber);
  app.add_option("--threads", o.threads,
                 "OpenMP threads (default: OMP_NUM_THREADS, else the "
                 "scene's run.threads)")
      ->check(CLI::Range(1, 1024));
  app.add_flag("--json", o.json, "one JSON object instead of the table");
  try {
    std::vector<std::string> rev(args.rbegin(), args.rend());
    app.parse(rev);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    throw capsim::ConfigError("bench scene", "", "", "", e.what());
  }

  capsim::Scene scene = capsim::load_scene_file(o.scene, registry, o.sets);
  // Thread count: --threads, else OMP_NUM_THREADS, else the scene's run.threads.
  const int threads = capsim::bench::pick_threads(o.threads, scene.run.threads);
  scene.run.threads = threads;
  omp_set_num_threads(threads);
  auto sys = capsim::build_system(scene, registry, capsim::Log{});
  capsim::Scheduler sched(*sys, scene.run, capsim::Log{});
  sched.initialise();
  sched.run(o.warmup);

  std::unique_ptr<capsim::InPlaceCopy> copy;
  capsim::GridExtent ext;
  if (sys->fluid) {
    ext = sys->fluid->extent();
    copy = std::make_unique<capsim::InPlaceCopy>(ext.cells(), sys->fluid->directions(), threads);
    copy->time(std::max(1, o.warmup / 4));
  }
  Result r;
  for (int rep = 0; rep < o.reps; ++rep) {
    const auto before = sched.phase_seconds();
    const double t_before = sched.total_seconds();
    sched.run(o.steps);
    const auto& after = sched.phase_seconds();
    for (int p = 0; p < capsim::phase_count; ++p)
      r.phase[std::size_t(p)].push_back((after[std::size_t(p)] - before[std::size_t(p)]) / o.steps);
    const double t_step = (sched.total_seconds() - t_before) / o.steps;
    r.step.push_back(t_step);
    if (copy) {
      const double t_copy = copy->time(o.steps) / o.steps;
      r.copy.push_back(t_copy);
      r.ratio.push_back(t_step / t_copy);
    }
  }

  const double step_ms = 1e3 * median(r.step);
  const double copy_ms = copy ? 1e3 * median(r.copy) : 0.0;
  const double ratio = copy ? median(r.ratio) : 0.0;
  const double bytes = copy ? copy->bytes_per_sweep() : 0.0;
  if (o.json) {
    std::string phases;
    for (int p = 0; p < capsim::phase_count; ++p)
      phases += fmt::format("{}\"{}\": {:.6f}", p ? ", " : "", capsim::to_string(capsim::Phase(p)),
                            1e3 * median(r.phase[std::size_t(p)]));
    out << fmt::format(
        "{{\"benchmark\": \"scene\", \"scene\": \"{}\", \"threads\": {}, \"steps\": {}, "
        "\"reps\": {}, \"lattice\": [{}, {}, {}], \"ms_per_step\": {:.6f}, "
        "\"phase_ms_per_step\": {{{}}}, \"copy_bound_ms_per_step\": {:.6f}, "
        "\"copy_bound_gb_per_s\": {:.3f}, \"ratio_to_copy_bound\": {:.4f}, "
        "\"reference\": \"in-place copy: 2 x 8 x q bytes per cell per sweep, one array\"}}\n",
        o.scene, threads, o.steps, o.reps, ext.nx, ext.ny, ext.nz, step_ms, phases, copy_ms,
        copy ? bytes / (copy_ms * 1e-3) * 1e-9 : 0.0, ratio);
    return 0;
  }
  out << fmt::format("# capsim bench scene {}: {} thread(s), {} steps x {} reps after {} warm-up "
                     "steps; medians over the reps\n",
                     o.scene, threads, o.steps, o.reps, o.warmup);
  if (copy)
    out << fmt::format("# reference: in-place copy of the {}x{}x{} lattice ({} doubles read and "
                       "written per cell, one array, {:.0f} B/cell), same process and threads: "
                       "{:.4f} ms/sweep, {:.1f} GB/s\n",
                       ext.nx, ext.ny, ext.nz, copy->directions(), bytes / double(ext.cells()),
                       copy_ms, bytes / (copy_ms * 1e-3) * 1e-9);
  else
    out << "# the scene has no fluid: no lattice, no copy bound\n";
  out << "# x_bound: ms/step over the copy bound's ms/sweep\n";
  out << fmt::format("{:<22} {:>12} {:>8} {:>9}\n", "case", "ms/step", "share", "x_bound");
  const auto line = [&](const std::string& name, double ms) {
    out << fmt::format("{:<22} {:>12.4f} {:>7.1f}% {:>9}\n", name, ms,
                       step_ms > 0 ? 100.0 * ms / step_ms : 0.0,
                       copy ? fmt::format("{:.3f}", ms / copy_ms) : std::string("-"));
  };
  for (int p = 0; p < capsim::phase_count; ++p)
    line(capsim::to_string(capsim::Phase(p)), 1e3 * median(r.phase[std::size_t(p)]));
  out << fmt::format("{:<22} {:>12.4f} {:>7.1f}% {:>9}\n", "step", step_ms, 100.0,
                     copy ? fmt::format("{:.3f}", ratio) : std::string("-"));
  return 0;
}
