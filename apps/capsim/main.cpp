// capsim -- the command-line driver, and the example to copy when you write your own.
//
//   capsim run SCENE.yaml [--out DIR] [--overwrite] [--set key.path=value ...] [--steps N]
//              [--threads N] [--quiet]
//   capsim run --restart DIR [SCENE.yaml] [--steps N] [--threads N]   continue a checkpoint
//   capsim run SCENE.yaml --from CHECKPOINT|DIR [--out DIR] ...   a new run from another run's
//                                           state (e.g. a contact preparation, study.prepare)
//   capsim inspect CHECKPOINT               header and sections of a checkpoint file
//   capsim check SCENE.yaml|SWEEP.yaml [--set ...]  validate, print groups, memory and the
//                                           effective step counts; runs nothing
//   capsim modules [NAME] [--markdown]      list modules, or one module's parameter table
//   capsim bench NAME [ARGS...]              run a module's benchmark (`capsim bench` lists)
//   capsim sweep SWEEP.yaml [--workers N] [--only ID | --aggregate | --slurm] [--plot]
//                                            parameter sweep as parallel runs (docs/sweep.md)
//   capsim calibrate shell SCENE.yaml [--body NAME] [--json] [--set ...]
//                                            measured moduli of a shell (static loads, no fluid)
//   capsim version, capsim --version; every verb takes --help
//
// Exit codes: 0 success, 2 bad input (usage, scene, unusable checkpoint), 3 numerical
// failure, 4 I/O error, 5 stopped by SIGINT/SIGTERM with a checkpoint written, 1 anything else.
// Every failure prints one paragraph to stderr, never a stack trace.
//
// The program is short on purpose: a driver only (1) fills a Registry with the modules it
// knows, (2) loads a Scene, (3) builds the System the scene names, (4) hands it to the
// Scheduler with the observers it wants (output files, a progress line), and (5) reports.
#include "bench_scene.hpp"
#include "calibrate_command.hpp"
#include "scene_report.hpp"
#include "sweep_command.hpp"

#include <capsim/capsim.hpp>

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <iostream>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

constexpr int kExitOk = 0, kExitOther = 1, kExitInput = 2, kExitNumerical = 3, kExitIo = 4,
              kExitInterrupted = 5;

struct Args {
  std::string command, scene, out, name, restart, from;
  std::vector<std::string> sets, rest;
  long long steps = -1, threads = -1;
  bool quiet = false, overwrite = false, markdown = false;
  std::string self;           ///< this executable (plot helpers are looked for beside it)
  SweepOptions sweep;         ///< the options of `capsim sweep`
  CalibrateOptions calibrate; ///< the arguments of `capsim calibrate`
};

[[noreturn]] void usage_error(const std::string& msg) {
  throw capsim::ConfigError("command line", "", "see `capsim --help`", "", msg);
}

/// The command line: one subcommand per verb, each with its own --help (CLI11).
struct Cli {
  CLI::App app{"capsim " + std::string(capsim::version()) +
                   " -- elastic capsules in flow over compliant adhesive substrates",
               "capsim"};
  Args a;
  Cli() {
    app.set_version_flag("--version", std::string(capsim::version()));
    app.require_subcommand(1);
    app.footer("Every verb takes --help (also: capsim help VERB).\n"
               "Exit codes: 0 ok, 2 bad input, 3 numerical failure, 4 I/O error,\n"
               "5 stopped by SIGINT/SIGTERM (checkpoint written; continue with --restart), "
               "1 other.\nDocs: README.md, docs/configuration.md, docs/study.md, docs/sweep.md.");
    const auto set_option = [this](CLI::App* c) {
      c->add_option("--set", a.sets, "override a scene key, e.g. --set fluid.tau=0.8 (repeatable)")
          ->type_name("KEY.PATH=VALUE")
          ->allow_extra_args(false);
    };
    const auto run_options = [this, &set_option](CLI::App* c) {
      c->add_option("--out", a.out, "output folder (default: the scene's output.dir)")
          ->type_name("DIR");
      set_option(c);
      c->add_option("--steps", a.steps, "run length in steps (run.steps; a restart runs to it)")
          ->check(CLI::NonNegativeNumber);
      c->add_option("--threads", a.threads, "OpenMP threads (run.threads)")
          ->check(CLI::Range(1LL, 1024LL));
      c->add_flag("--quiet", a.quiet, "no unit, group and timing report; errors still shown");
    };
    auto* run = app.add_subcommand("run", "run a scene, or continue a run from its checkpoint");
    run->add_option("SCENE", a.scene, "scene file (with --restart: default DIR/scene.yaml)");
    run_options(run);
    run->add_option("--restart", a.restart, "continue the run in DIR from DIR/checkpoint.ckpt")
        ->type_name("DIR");
    run->add_option("--from", a.from,
                    "start a new run from the state in CHECKPOINT (a file, or a run folder with "
                    "checkpoint.ckpt), with this scene's keys; the step counter goes on from "
                    "the checkpoint's step, run.steps is where the run ends (docs/checkpoint.md)")
        ->type_name("CHECKPOINT");
    run->add_flag("--overwrite", a.overwrite,
                  "replace an earlier run's outputs in the output folder (other files stay); "
                  "without it a non-empty output folder is refused");
    run->footer("A run never writes into a folder that holds files, unless --overwrite (which "
                "removes what a run writes: scene.yaml, summary.json, checkpoint.ckpt, *.csv, "
                "snapshots/, ...) or --restart.");
    auto* check =
        app.add_subcommand("check", "validate a scene or a sweep file and print what would run "
                                    "(units, groups, memory, effective step counts)");
    check->add_option("FILE", a.scene, "scene file or sweep file")->required();
    run_options(check);
    auto* inspect = app.add_subcommand("inspect", "print a checkpoint's header and sections");
    inspect->add_option("CHECKPOINT", a.scene, "checkpoint file")->required();
    auto* modules = app.add_subcommand("modules", "list the modules, or one module's parameters");
    modules->add_option("NAME", a.name, "module name (`capsim modules` lists them)");
    modules->add_flag("--markdown", a.markdown,
                      "print the parameter table as Markdown (the form of docs/modules/*.md)");
    auto* bench = app.add_subcommand("bench", "run a module's benchmark (no NAME: list them)");
    bench->add_option("NAME", a.name, "benchmark name");
    bench->prefix_command(); // everything after NAME is the benchmark's own
    bench->footer("ARGS after NAME go to the benchmark: `capsim bench NAME --help` lists them. "
                  "Every benchmark takes --threads N; without it, it uses at most "
                  "OMP_NUM_THREADS threads when that is set.");
    auto* sweep = app.add_subcommand("sweep", "run a parameter sweep as parallel runs "
                                              "(docs/sweep.md)");
    sweep->add_option("SWEEP", a.scene, "sweep file")->required();
    sweep->add_option("--workers", a.sweep.workers, "runs at a time (default: the file's)")
        ->check(CLI::Range(1LL, 1024LL));
    sweep->add_option("--only", a.sweep.only, "run only run ID (a Slurm array task)")
        ->check(CLI::NonNegativeNumber)
        ->type_name("ID");
    sweep->add_flag("--aggregate", a.sweep.aggregate, "only rewrite the tables from the runs");
    sweep->add_flag("--slurm", a.sweep.slurm, "only write the Slurm job-array script");
    sweep->add_option("--time", a.sweep.time, "#SBATCH --time of the Slurm script")
        ->type_name("HH:MM:SS");
    sweep
        ->add_option("--throttle", a.sweep.throttle,
                     "with --slurm: at most N array tasks at a time (default: no limit)")
        ->check(CLI::Range(1LL, 100000LL))
        ->type_name("N");
    sweep->add_flag("--plot", a.sweep.plot, "draw the sweep's plots (capsim-plot-sweep)");
    add_calibrate_command(app, a.calibrate);
    app.add_subcommand("version", "print the version");
  }
  /// Parses argv into `a`; returns -1 to go on, else the exit code (help, version, error).
  int parse(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    // `capsim help [VERB]` is `capsim [VERB] --help`.
    if (!args.empty() && args[0] == "help") {
      args.erase(args.begin());
      args.push_back("--help");
    }
    // `capsim bench NAME ARGS...`: everything after NAME is the benchmark's own, --help too.
    if (args.size() >= 2 && args[0] == "bench" && !args[1].empty() && args[1][0] != '-') {
      a.command = "bench";
      a.name = args[1];
      a.rest.assign(args.begin() + 2, args.end());
      return -1;
    }
    std::reverse(args.begin(), args.end()); // CLI11 takes them last first
    try {
      app.parse(args);
    } catch (const CLI::ParseError& e) {
      if (e.get_exit_code() == 0) return app.exit(e); // --help, --version
      std::string verb;
      for (const auto* c : app.get_subcommands())
        verb = c->get_name();
      std::cerr << "capsim: error in input: command line: " << e.what() << " (see `capsim "
                << (verb.empty() ? "" : verb + " ") << "--help`)\n";
      return kExitInput;
    }
    for (const auto* c : app.get_subcommands())
      a.command = c->get_name();
    if (a.command == "bench") a.rest = app.get_subcommand("bench")->remaining();
    return -1;
  }
};

void print_groups(const capsim::GroupReport& r, const capsim::Units& u) {
  if (u.compression() != 1.0)
    std::cout << fmt::format("dimensionless groups and key numbers (raw lattice values hold time "
                             "compression s = {}; physical values [Pa], [1/s], [K] at s = 1):\n",
                             u.compression());
  else
    std::cout << "dimensionless groups and key numbers:\n";
  for (const auto& g : r.groups()) {
    std::cout << fmt::format("  {:<18} {:>12.4g}   {}\n", g.name, g.value, g.meaning);
    if (g.level == capsim::Group::Level::Warning) std::cout << "    WARNING: " << g.advice << "\n";
  }
}

/// The study's controls in both forms, Ca, Re and the physical units (capsim/core/study.hpp).
void print_study(const capsim::Scene& scene, const capsim::Registry& reg) {
  if (!scene.study) return;
  std::cout << "study (controls at s = 1, raw lattice values, physical units at s = 1):\n";
  for (const auto& q : capsim::study_report(scene, reg))
    std::cout << fmt::format("  {:<26} {:>12.5g} {:<14} {}\n", q.name, q.value, q.unit, q.meaning);
  for (const auto& n : scene.study->notes)
    std::cout << "  " << n << "\n";
}

void print_units(const capsim::Units& u) {
  std::cout << fmt::format(
      "units: dx = {:.4g} m, dt = {:.4g} s, nu = {:.4g} m^2/s, rho = {:.4g} kg/m^3 (tau = {})\n",
      u.dx(), u.dt(), u.nu(), u.rho(), u.tau());
  if (u.compression() != 1.0)
    std::cout << fmt::format(
        "       time compression s = {}: one raw step stands for s dt = {:.4g} "
        "s; physical figures below are at s = 1\n",
        u.compression(), u.time_s(1.0));
}

/// Progress line on a terminal: step, percent, steps/s, ETA. Quiet when stdout is not a tty.
class Progress : public capsim::RunObserver {
public:
  Progress(long long total, bool enabled) : total_(total), enabled_(enabled && ::isatty(1)) {}
  void on_start(const capsim::Scheduler& s) override {
    first_ = s.completed_steps();
    t0_ = last_ = clock::now();
  }
  void on_step(const capsim::Scheduler& s) override {
    if (!enabled_) return;
    const auto now = clock::now();
    if (std::chrono::duration<double>(now - last_).count() < 0.5) return;
    last_ = now;
    print(s.completed_steps(), now);
  }
  void on_finish(const capsim::Scheduler& s) override {
    if (enabled_) {
      print(s.completed_steps(), clock::now());
      std::cout << "\n";
    }
  }

private:
  using clock = std::chrono::steady_clock;
  void print(long long step, clock::time_point now) {
    const double el = std::chrono::duration<double>(now - t0_).count();
    const double rate = el > 0 ? double(step - first_) / el : 0;
    const double eta = rate > 0 ? double(first_ + total_ - step) / rate : 0;
    std::cout << fmt::format("\rstep {:>10} / {}  {:5.1f}%  {:9.1f} steps/s  ETA {:7.1f} s ", step,
                             first_ + total_,
                             total_ ? 100.0 * double(step - first_) / double(total_) : 100.0, rate,
                             eta)
              << std::flush;
  }
  long long total_, first_ = 0;
  bool enabled_;
  clock::time_point t0_, last_;
};

/// Runs several observers as one.
class Observers : public capsim::RunObserver {
public:
  explicit Observers(std::vector<capsim::RunObserver*> list) : list_(std::move(list)) {}
  void on_start(const capsim::Scheduler& s) override {
    for (auto* o : list_)
      o->on_start(s);
  }
  void on_step(const capsim::Scheduler& s) override {
    for (auto* o : list_)
      o->on_step(s);
  }
  void on_finish(const capsim::Scheduler& s) override {
    for (auto* o : list_)
      o->on_finish(s);
  }
  bool stop_requested() const override {
    for (auto* o : list_)
      if (o->stop_requested()) return true;
    return false;
  }

private:
  std::vector<capsim::RunObserver*> list_;
};

capsim::Log stderr_log(bool quiet) {
  return capsim::Log([quiet](capsim::LogLevel level, std::string_view msg) {
    if (level == capsim::LogLevel::Debug || (quiet && level == capsim::LogLevel::Info)) return;
    std::cerr << (level == capsim::LogLevel::Warning ? "warning: " : "") << msg << "\n";
  });
}

int cmd_modules(const capsim::Registry& reg, const Args& a) {
  if (a.name.empty()) {
    if (a.markdown) usage_error("--markdown needs a module NAME");
    std::cout << fmt::format("{:<10} {:<16} {}\n", "kind", "name", "summary");
    for (const auto& e : reg.list())
      std::cout << fmt::format("{:<10} {:<16} {}\n", capsim::to_string(e.kind), e.name, e.summary);
    return kExitOk;
  }
  const auto* e = reg.find(a.name);
  if (!e) {
    std::string valid;
    capsim::Schema names; // for the "did you mean"
    for (const auto& x : reg.list()) {
      valid += (valid.empty() ? "" : ", ") + x.name;
      names.text(x.name, "", "");
    }
    const std::string guess = names.suggest(a.name);
    throw capsim::ConfigError("modules NAME", "'" + a.name + "'", "one of: " + valid, "",
                              guess.empty() ? "unknown module"
                                            : "unknown module; did you mean '" + guess + "'?");
  }
  if (a.markdown) {
    std::cout << capsim::schema_markdown(*e->schema);
    return kExitOk;
  }
  std::cout << fmt::format("{} module '{}': {}\n", capsim::to_string(e->kind), e->name, e->summary);
  if (!e->doc.empty()) std::cout << "\n" << e->doc << "\n";
  std::cout << fmt::format("\n{:<22} {:<8} {:<14} {:<28} {:<12} {}\n", "key", "type", "default",
                           "allowed", "unit", "description");
  for (const auto& p : e->schema->specs())
    std::cout << fmt::format("{:<22} {:<8} {:<14} {:<28} {:<12} {}\n", p.key,
                             capsim::to_string(p.type),
                             p.required ? "(required)" : capsim::format_value(p.default_value),
                             p.allowed(), p.unit, p.doc);
  return kExitOk;
}

capsim::Scene load(const capsim::Registry& reg, const Args& a) {
  std::string file = a.scene;
  std::vector<std::string> sets = a.sets;
  if (!a.restart.empty() && !a.from.empty())
    usage_error("--restart and --from exclude each other: --restart continues a run in its own "
                "folder, --from starts a new one from another run's checkpoint");
  if (!a.restart.empty()) {
    // A restart continues in the checkpoint's folder, with the effective scene echoed there
    // unless a scene file is given. Without a checkpoint there is nothing to continue: say
    // that before anything else is read.
    std::error_code ec;
    const std::string ckpt = a.restart + "/checkpoint.ckpt";
    if (!std::filesystem::is_directory(a.restart, ec))
      throw capsim::ConfigError("--restart", "'" + a.restart + "'", "a run's output folder", "",
                                "no such folder");
    if (!std::filesystem::exists(ckpt, ec))
      throw capsim::ConfigError("--restart", "'" + a.restart + "'",
                                "a folder with a checkpoint.ckpt", "",
                                "no checkpoint to continue from: the run wrote none (set "
                                "output.checkpoint_interval, or stop it with SIGINT/SIGTERM); "
                                "start it afresh with capsim run SCENE --out " +
                                    a.restart + " --overwrite");
    if (file.empty()) file = a.restart + "/scene.yaml";
    if (!a.out.empty() && a.out != a.restart)
      usage_error("--out and --restart name different folders; a restart continues in its own");
    sets.push_back("output.dir=" + a.restart);
  }
  if (file.empty()) usage_error("no scene file given");
  if (a.threads >= 0) sets.push_back("run.threads=" + std::to_string(a.threads));
  if (!a.out.empty()) sets.push_back("output.dir=" + a.out);
  capsim::Scene scene = capsim::load_scene_file(file, reg, sets);
  // --steps means steps at time compression 1 on a fresh run and on a restart alike.
  if (a.steps >= 0) stderr_log(a.quiet).info(capsim::set_steps_from_user(scene, a.steps));
  return scene;
}

/// `capsim check SWEEP.yaml`: every point's scene loaded and built, its step counts shown.
int cmd_check_sweep(const capsim::Registry& reg, const Args& a) {
  if (!a.sets.empty() || a.steps >= 0 || a.threads >= 0 || !a.out.empty())
    usage_error("--set, --steps, --threads and --out apply to a scene; a sweep file sets its "
                "runs' values itself (its `set` list)");
  const capsim::io::Sweep sw = capsim::io::load_sweep_file(a.scene, reg);
  std::cout << fmt::format("sweep {}: scene {}, {} points x {} replicas = {} runs, outputs in "
                           "{}/\n",
                           a.scene, sw.scene, sw.points.size(), sw.replicas, sw.runs.size(),
                           sw.out);
  check_sweep_points(reg, sw, &std::cout);
  std::cout << "sweep " << a.scene << ": valid\n";
  return kExitOk;
}

/// What the program needs besides its modules' arrays, measured as peak resident sets (release
/// build, g++ 12.2, 2-core AMD Zen 5 VM; `capsim run` of a fluid-only scene for 3 steps):
/// - kProgramStartBytes: the peak of the program alone (`capsim version`, and any run whose
///   modules need less than about 7 MiB): 13.6 MiB, mostly start-up buffers freed before
///   the modules are built, whose pages the modules then reuse;
/// - kProgramBytes: resident besides the modules once they are built (code, libraries,
///   runtimes): 6.1 to 6.3 MiB for fluids of 34^3 to 70^3 cells;
/// - kSnapshotBytesPerCell: a fluid snapshot's buffers (float copies of the fields, the
///   appended data and the file text: 51 to 85 bytes per cell), 68 measured on the
///   70 x 40 x 46 shear channel.
constexpr auto kProgramStartBytes = std::size_t(13.6 * (1 << 20));
constexpr auto kProgramBytes = std::size_t(6.3 * (1 << 20));
constexpr std::size_t kSnapshotBytesPerCell = 68;

/// `capsim check SCENE`: validates the scene and estimates its memory without allocating the
/// lattice. Only the bodies are built (their stability guards need the built network) and the
/// adhesions bound to them (that checks their node lists); the fluid and the coupling are not
/// built: the fluid's groups come from its parameters, and the coupling's first geometry
/// update (links, solid cells, overlaps, its stability guard) is made by `capsim run` before
/// step 0.
int cmd_check(const capsim::Registry& reg, const Args& a) {
  if (capsim::io::is_sweep_file(a.scene)) return cmd_check_sweep(reg, a);
  const capsim::Scene scene = load(reg, a);
  const capsim::MemoryEstimate memory = capsim::estimate_memory_by_module(scene, reg);
  std::cout << "scene " << a.scene << ": valid\n";
  std::cout << fmt::format("modules: fluid {}, bodies {}, coupling {}, adhesion {}\n",
                           scene.fluid ? scene.fluid->model : "(none)", scene.bodies.size(),
                           scene.coupling ? scene.coupling->model : "(none)",
                           scene.adhesion.size());
  const capsim::Units units = scene.make_units();
  print_units(units);
  print_study(scene, reg);
  std::cout << step_line(scene) << "\n";
  for (const auto& w : scene_warnings(scene))
    std::cout << "warning: " << w << "\n";
  auto mib = [](std::size_t bytes) { return double(bytes) / (1 << 20); };
  std::string parts;
  for (const auto& [name, bytes] : memory.modules)
    parts += fmt::format("{} {:.1f}, ", name, mib(bytes));
  const std::size_t snapshots =
      scene.output.snapshot_interval > 0
          ? kSnapshotBytesPerCell * capsim::scene_sizes(scene, reg).fluid.cells()
          : 0;
  if (snapshots > 0) parts += fmt::format("snapshots {:.1f}, ", mib(snapshots));
  const std::size_t need = std::max(kProgramStartBytes, memory.total + snapshots + kProgramBytes);
  std::cout << fmt::format("memory needed: {:.1f} MiB ({}program {:.1f}; at least {:.1f})\n",
                           mib(need), parts, mib(kProgramBytes), mib(kProgramStartBytes));
  capsim::check_memory_limit(memory.total); // build_system's refusal, before anything is built
  // The bodies (small: nodes and springs) and the adhesions bound to them; no fluid, no
  // coupling lattice.
  auto ctx = [&](const capsim::ModuleSpec& m) {
    capsim::BuildContext c;
    c.name = m.name;
    c.key_path = m.key_path;
    c.units = &units;
    c.seed = scene.run.seed;
    c.threads = scene.run.threads;
    return c;
  };
  capsim::GroupReport groups;
  if (scene.fluid) {
    const auto& info = reg.fluid(scene.fluid->model);
    if (info.groups) info.groups(scene.fluid->params, units, groups);
  }
  std::vector<std::unique_ptr<capsim::ElasticBody>> bodies;
  for (const auto& b : scene.bodies) {
    bodies.push_back(reg.body(b.model, b.key_path + ".model").create(b.params, ctx(b)));
    bodies.back()->report(groups, units);
  }
  if (scene.coupling)
    (void)reg.coupling(scene.coupling->model).create(scene.coupling->params, ctx(*scene.coupling));
  auto find = [&](const std::string& name) -> capsim::ElasticBody* {
    for (auto& b : bodies)
      if (b->name() == name) return b.get();
    return nullptr;
  };
  for (const auto& s : scene.adhesion) {
    auto model = reg.adhesion(s.model, s.key_path + ".model").create(s.params, ctx(s));
    capsim::ElasticBody* ba = find(s.body_a);
    capsim::ElasticBody* bb = find(s.body_b);
    if (!ba || !bb)
      throw capsim::ConfigError(s.key_path + ".between", s.body_a + ", " + s.body_b,
                                "names of bodies in the scene", "", "unknown body");
    model->bind(*ba, *bb);
    model->report(groups, units);
  }
  print_groups(groups, units);
  for (const auto& b : bodies)
    b->check_stability(1.0);
  std::cout << "stability guards: passed (bodies; the coupling's geometry and its guard are "
               "checked by capsim run before step 0)\n";
  return kExitOk;
}

/// A run writes into an empty (or new) folder: an earlier run's files would mix with its own
/// (stale snapshots beside a new .pvd) and a sweep's run folder would be taken over. --overwrite
/// removes what a run writes first; --restart continues the run that is there.
void prepare_output_folder(const std::string& dir, const std::string& scene_file, bool overwrite,
                           const capsim::Log& log) {
  const capsim::io::OutputFolder f = capsim::io::inspect_output_folder(dir);
  if (f.empty()) return;
  if (overwrite) {
    for (const auto& name : f.outputs) {
      std::error_code ec;
      if (std::filesystem::equivalent(std::filesystem::path(dir) / name, scene_file, ec))
        throw capsim::ConfigError("--out", "'" + dir + "'", "a folder without the scene file", "",
                                  "--overwrite would remove the scene file being run (" + name +
                                      "); give another --out");
    }
    capsim::io::clear_run_outputs(dir);
    if (!f.outputs.empty())
      log.info(
          fmt::format("--overwrite: removed {} earlier outputs from {}/", f.outputs.size(), dir));
    return;
  }
  std::string some;
  for (std::size_t i = 0; i < f.outputs.size() + f.others.size() && i < 4; ++i)
    some += (some.empty() ? "" : ", ") +
            (i < f.outputs.size() ? f.outputs[i] : f.others[i - f.outputs.size()]);
  if (f.outputs.size() + f.others.size() > 4) some += ", ...";
  throw capsim::ConfigError(
      "--out", "'" + dir + "'", "an empty or new folder", "",
      fmt::format("the output folder is not empty ({}); pass --overwrite to replace an earlier "
                  "run's outputs there, --restart {} to continue it, or another --out",
                  some, dir));
}

/// The checkpoint `--from` names: a file, or a run folder holding checkpoint.ckpt.
std::string from_checkpoint(const std::string& from, const std::string& out_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::string path = from;
  if (fs::is_directory(from, ec)) path = from + "/checkpoint.ckpt";
  if (!fs::is_regular_file(path, ec))
    throw capsim::ConfigError("--from", "'" + from + "'",
                              "a checkpoint file or a run folder with a checkpoint.ckpt", "",
                              fs::exists(path, ec) ? "not a regular file" : "no such checkpoint");
  if (fs::equivalent(fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path(),
                     out_dir, ec))
    throw capsim::ConfigError("--from", "'" + from + "'", "a checkpoint outside the output folder",
                              "",
                              "the new run would write into the folder of the checkpoint it "
                              "starts from; give another --out (or continue that run with "
                              "--restart " +
                                  out_dir + ")");
  return path;
}

int cmd_run(const capsim::Registry& reg, const Args& a) {
  const capsim::Scene scene = load(reg, a);
  const capsim::Log log = stderr_log(a.quiet);
  if (!a.restart.empty() && a.overwrite)
    usage_error("--overwrite and --restart exclude each other: a restart continues its outputs");
  const std::string from = a.from.empty() ? "" : from_checkpoint(a.from, scene.output.dir);
  capsim::io::OutputWriter output(scene, scene.output.dir);
  output.lock_folder(); // one run per output folder, before anything in it is touched
  if (a.restart.empty()) prepare_output_folder(scene.output.dir, a.scene, a.overwrite, log);
  for (const auto& w : scene_warnings(scene))
    log.warn(w);
  auto sys = capsim::build_system(scene, reg, log);
  if (!a.quiet) {
    print_units(sys->units);
    print_study(scene, reg);
    print_groups(capsim::collect_groups(*sys), sys->units);
  }
  capsim::Scheduler scheduler(*sys, scene.run, log);
  output.enable_study(reg);
  // run.steps is the length of the whole run; a restart does what is left of it.
  long long todo = scene.run.steps;
  if (!a.restart.empty()) {
    output.restore(scheduler, output.checkpoint_path());
    todo = std::max<long long>(0, scene.run.steps - scheduler.completed_steps());
    log.info(fmt::format("restarted from {} at step {}; {} steps to go", output.checkpoint_path(),
                         scheduler.completed_steps(), todo));
  } else if (!from.empty()) {
    output.start_from(scheduler, from, reg);
    todo = scene.run.steps - scheduler.completed_steps();
    log.info(fmt::format("started from {} at step {} with this scene's keys; {} steps to go, "
                         "to step {}",
                         from, scheduler.completed_steps(), todo, scene.run.steps));
  }
  Progress progress(todo, scene.output.progress && !a.quiet);
  Observers observers({&output, &progress});
  capsim::io::install_stop_signal_handlers();
  try {
    scheduler.run(todo, &observers);
  } catch (const capsim::Error& e) {
    // Keep what is known about the failure: the failing state beside the last checkpoint.
    output.record_failure(scheduler, e, log);
    throw;
  }
  if (scheduler.stopped_early() && !output.contact().converged) {
    std::cerr << fmt::format("capsim: stopped by signal {} after step {}; checkpoint {} written. "
                             "Continue with: capsim run --restart {}\n",
                             capsim::io::stop_signal(), scheduler.completed_steps(),
                             output.checkpoint_path(), scene.output.dir);
    return kExitInterrupted;
  }
  if (!a.quiet) std::cout << "\n" << scheduler.timing_table();
  std::cout << fmt::format("completed {} steps in {:.2f} s ({:.1f} MLUPS); outputs in {}/\n",
                           scheduler.completed_steps(), scheduler.total_seconds(),
                           scheduler.lattice_updates_per_second() * 1e-6, scene.output.dir);
  if (!output.regime_label().empty() && !output.preparing())
    std::cout << "regime: " << output.regime_label() << "\n";
  if (output.preparing()) {
    const auto& c = output.contact();
    if (c.converged)
      std::cout << fmt::format("contact converged at step {}: {}\n", scheduler.completed_steps(),
                               c.reason);
    else
      log.warn(fmt::format("contact not converged by step {} (run.steps): {}",
                           scheduler.completed_steps(), c.reason));
    std::cout << fmt::format("checkpoint {}; start study runs from it with: capsim run SCENE "
                             "--from {} --out DIR\n",
                             output.checkpoint_path(), scene.output.dir);
  }
  if (scene.study && scene.output.plots) {
    // The figures of the study (docs/study.md): a helper, so that plotting stays optional.
    if (run_plot_helper(a.self, "capsim-plot-run", {scene.output.dir}) == 0)
      std::cout << "figures in " << scene.output.dir << "/figures/\n";
  }
  return kExitOk;
}

/// Header, scene and sections of a checkpoint, with the CRC-32 of each section's bytes (two
/// runs that reached the same state give the same section CRCs; "timing" holds wall times).
int cmd_inspect(const Args& a) {
  if (a.scene.empty()) usage_error("inspect needs a checkpoint file");
  const std::string bytes = capsim::io::read_file(a.scene);
  const auto file = capsim::io::decode_checkpoint(bytes, a.scene);
  std::cout << fmt::format("checkpoint {}\nformat version {}, written by capsim {}\nstep {}\n"
                           "scene hash {:08x}\npayload {} bytes\n",
                           a.scene, file.version, file.capsim_version, file.step, file.scene_hash,
                           file.payload.size());
  capsim::StateReader r(file.payload, a.scene);
  std::string section;
  std::uint64_t begin = 0, records = 0;
  std::string chunk;
  auto flush = [&]() {
    if (section.empty()) return;
    std::cout << fmt::format("section {:<24} records {:>4}  bytes {:>12}  crc32 {:08x}\n", section,
                             records, chunk.size(), capsim::io::crc32(chunk));
  };
  while (!r.at_end()) {
    const auto rec = r.next_any();
    if (rec.type == capsim::StateType::section) {
      flush();
      section = rec.name;
      records = 0;
      chunk.clear();
      continue;
    }
    ++records;
    chunk += rec.name;
    chunk.append(rec.data);
  }
  flush();
  (void)begin;
  return kExitOk;
}

int cmd_bench(const capsim::Registry& reg, const Args& a) {
  if (a.name.empty()) {
    for (const auto& b : reg.benchmarks())
      std::cout << fmt::format("{:<12} {}\n", b.name, b.summary);
    return kExitOk;
  }
  const auto* b = reg.benchmark(a.name);
  if (!b) {
    std::string valid;
    for (const auto& x : reg.benchmarks())
      valid += (valid.empty() ? "" : ", ") + x.name;
    throw capsim::ConfigError("bench NAME", "'" + a.name + "'", "one of: " + valid, "",
                              "unknown benchmark");
  }
  return b->run(reg, a.rest, std::cout);
}

} // namespace

int main(int argc, char** argv) {
  try {
    Cli cli;
    if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
    Args& a = cli.a;
    {
      std::error_code ec;
      const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
      a.self = ec ? std::string(argv[0]) : self.string();
    }
    // 1. The registry: every module built into this libcapsim. Your own modules go here too.
    capsim::Registry registry;
    capsim::register_builtin_modules(registry);
    registry.add_benchmark({"scene",
                            "a scene's ms per step, in all and per phase, against the in-place "
                            "copy bound of its lattice",
                            run_scene_benchmark});
    if (a.command == "run") return cmd_run(registry, a);
    if (a.command == "check") return cmd_check(registry, a);
    if (a.command == "modules") return cmd_modules(registry, a);
    if (a.command == "bench") return cmd_bench(registry, a);
    if (a.command == "inspect") return cmd_inspect(a);
    if (a.command == "sweep") {
      // The runs are children of this very executable.
      SweepOptions o = a.sweep;
      o.file = a.scene;
      o.self = a.self;
      return run_sweep_command(registry, o);
    }
    if (a.command == "calibrate") return run_calibrate_command(registry, a.calibrate);
    if (a.command == "version") {
      std::cout << "capsim " << capsim::version() << "\n";
      return kExitOk;
    }
    usage_error("unknown command '" + a.command + "'");
  } catch (const capsim::ConfigError& e) {
    std::cerr << "capsim: error in input: " << e.what() << "\n";
    return kExitInput;
  } catch (const capsim::CheckpointError& e) {
    std::cerr << "capsim: unusable checkpoint: " << e.what() << "\n";
    return kExitInput;
  } catch (const capsim::NumericalInstability& e) {
    std::cerr << "capsim: the run failed numerically: " << e.what()
              << "\nOutputs written up to the last good interval are kept.\n";
    return kExitNumerical;
  } catch (const capsim::IoError& e) {
    std::cerr << "capsim: I/O error: " << e.what() << "\n";
    return kExitIo;
  } catch (const std::bad_alloc&) {
    std::cerr << "capsim: out of memory (reduce the scene's sizes)\n";
    return kExitOther;
  } catch (const std::exception& e) {
    std::cerr << "capsim: error: " << e.what() << "\n";
    return kExitOther;
  }
}
