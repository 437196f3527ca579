// Sweep files (capsim/io/sweep.hpp): parsing, validation before any run, expansion order and
// seeds, run-folder bookkeeping, the aggregated tables and the Slurm script. The processes
// are tested end to end by tests/regression/sweep_cases.py.
#include "toy_modules.hpp"

#include <capsim/core/error.hpp>
#include <capsim/io/files.hpp>
#include <capsim/io/sweep.hpp>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <unistd.h>

using namespace capsim;
using namespace capsim::io;
namespace fs = std::filesystem;

namespace {
const Registry& toys() {
  return test::toy_registry();
}

/// A folder with the toy scene; sweep files given as text are "placed" in it.
std::string workdir() {
  static const std::string dir = [] {
    const auto p = fs::temp_directory_path() / ("capsim_test_sweep_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    write_file_atomic((p / "scene.yaml").string(), R"(
run: {steps: 20, seed: 7, threads: 2}
bodies:
  - {name: a, model: oscillators, n: 3, k: 0.04}
  - {name: b, model: oscillators}
adhesion:
  - {model: pull, between: [a, b], force: 0.002}
)");
    return p.string();
  }();
  return dir;
}

Sweep load(const std::string& yaml) {
  return load_sweep_string(yaml, workdir() + "/sweep.yaml", toys());
}

std::string error_of(const std::string& yaml) {
  try {
    (void)load(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

const std::string kHead = "scene: scene.yaml\nout: OUT\n";

/// The sweep of `yaml` with its outputs in the (emptied) folder `out`.
Sweep sweep_in(const std::string& out, const std::string& yaml) {
  fs::remove_all(out);
  Sweep s = load(yaml);
  s.out = out;
  for (auto& r : s.runs)
    r.dir = s.runs_dir() + "/" + r.id;
  return s;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
} // namespace

TEST_CASE("a grid expands as a cartesian product, first key slowest, replicas innermost",
          "[sweep]") {
  const Sweep s = load(kHead + R"(
workers: 3
replicas: 2
seed: 5
set: ["run.steps=10"]
grid:
  bodies.a.k: [0.01, 2.0e-2]
  bodies.b.n: [2, 3, 4]
)");
  CHECK(s.scene == workdir() + "/scene.yaml");
  CHECK(s.out == "OUT");
  CHECK(s.workers == 3);
  REQUIRE(s.keys == std::vector<std::string>{"bodies.a.k", "bodies.b.n"});
  REQUIRE(s.points.size() == 6);
  CHECK(s.points[0] == std::vector<std::string>{"0.01", "2"});
  CHECK(s.points[2] == std::vector<std::string>{"0.01", "4"});
  CHECK(s.points[3] == std::vector<std::string>{"2.0e-2", "2"}); // values as written
  REQUIRE(s.runs.size() == 12);
  for (std::size_t i = 0; i < s.runs.size(); ++i) {
    CHECK(s.runs[i].index == i);
    CHECK(s.runs[i].point == i / 2);
    CHECK(s.runs[i].replica == int(i % 2));
    CHECK(s.runs[i].seed == 5 + i % 2);
    CHECK(s.runs[i].threads == 2);
    CHECK(s.runs[i].steps == 10);
  }
  CHECK(s.runs[7].id == "0007");
  CHECK(s.runs[7].dir == "OUT/runs/0007");
  CHECK(s.runs[7].overrides == std::vector<std::string>{"run.steps=10", "bodies.a.k=2.0e-2",
                                                        "bodies.b.n=2", "run.seed=6"});
  const std::string m = manifest_csv(s);
  CHECK_THAT(m, Catch::StartsWith("id,replica,seed,bodies.a.k,bodies.b.n,folder\n"
                                  "0000,0,5,0.01,2,OUT/runs/0000\n"));
  CHECK_THAT(m, Catch::EndsWith("0011,1,6,2.0e-2,4,OUT/runs/0011\n"));
}

TEST_CASE("a list sweeps given points, and no grid means replicas of the scene", "[sweep]") {
  const Sweep s = load(kHead + R"(
list:
  - {bodies.a.k: 0.01, bodies.b.n: 2}
  - {bodies.b.n: 5, bodies.a.k: 0.03}
)");
  REQUIRE(s.points.size() == 2);
  CHECK(s.points[1] == std::vector<std::string>{"0.03", "5"});
  CHECK(s.runs.size() == 2);
  CHECK(s.runs[0].seed == 1); // default seed, one replica

  const Sweep r = load(kHead + "replicas: 3\n");
  CHECK(r.keys.empty());
  REQUIRE(r.runs.size() == 3);
  CHECK(r.runs[2].overrides == std::vector<std::string>{"run.seed=3"});
}

TEST_CASE("sweep files are validated before anything runs", "[sweep]") {
  CHECK_THAT(error_of(kHead + "replica: 3\n"),
             Catch::Contains("'replica'") && Catch::Contains("did you mean 'replicas'"));
  CHECK_THAT(error_of("out: x\n"), Catch::Contains("'scene'") && Catch::Contains("required"));
  CHECK_THAT(error_of(kHead + "grid: {}\n"), Catch::Contains("empty grid"));
  CHECK_THAT(error_of(kHead + "grid: {bodies.a.k: []}\n"),
             Catch::Contains("grid.bodies.a.k") && Catch::Contains("empty list"));
  CHECK_THAT(error_of(kHead + "workers: 0\n"),
             Catch::Contains("'workers'") && Catch::Contains("out of range"));
  CHECK_THAT(error_of(kHead + "replicas: two\n"), Catch::Contains("expected an integer"));
  CHECK_THAT(error_of(kHead + "grid: {run.seed: [1, 2]}\n"), Catch::Contains("use 'seed'"));
  CHECK_THAT(error_of(kHead + "set: [run.steps]\n"),
             Catch::Contains("set[0]") && Catch::Contains("malformed"));
  CHECK_THAT(error_of(kHead + "grid: {bodies.a.k: [1]}\nlist: [{bodies.a.k: 1}]\n"),
             Catch::Contains("grid or a list"));
  CHECK_THAT(error_of(kHead + "list: [{bodies.a.k: 1}, {bodies.a.n: 2}]\n"),
             Catch::Contains("list[1]") && Catch::Contains("same keys"));
  CHECK_THAT(error_of(kHead + "grid: {bodies.a.k: [1, 1]}\n"), Catch::Contains("duplicate"));
  CHECK_THAT(error_of("scene: missing.yaml\nout: x\n"),
             Catch::Contains("missing.yaml") && Catch::Contains("cannot open"));
  // A bad override is caught by loading the scene, naming the sweep key and the run.
  const std::string e1 = error_of(kHead + "grid:\n  bodies.a.k: [0.01]\n  bodies.a.kk: [1, 2]\n");
  CHECK_THAT(e1, Catch::Contains("'grid.bodies.a.kk'") && Catch::Contains("run 0000") &&
                     Catch::Contains("did you mean 'k'"));
  const std::string e2 = error_of(kHead + "replicas: 2\ngrid:\n  bodies.a.k: [0.01, -5]\n");
  CHECK_THAT(e2, Catch::Contains("'grid.bodies.a.k'") && Catch::Contains("run 0002") &&
                     Catch::Contains("out of range"));
  CHECK_THAT(error_of(kHead + "set: [\"run.stpes=3\"]\n"),
             Catch::Contains("'set'") && Catch::Contains("did you mean 'steps'"));
  CHECK_THAT(error_of(kHead + "list: [{bodies.z.k: 1}]\n"),
             Catch::Contains("'list.bodies.z.k'") && Catch::Contains("no list item 'z'"));
}

TEST_CASE("observables are checked against the names a run reports", "[sweep]") {
  const Sweep s = load(kHead + "observables: [a.energy, a.enrgy]\n");
  try {
    check_observables(s, {"step", "a.energy", "b.energy"});
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(std::string(e.what()),
               Catch::Contains("observables[1]") && Catch::Contains("did you mean 'a.energy'"));
  }
}

TEST_CASE("run folders: what a run needs next, and aggregation", "[sweep]") {
  const std::string out = workdir() + "/agg";
  Sweep s = sweep_in(out, kHead + "replicas: 3\ngrid: {bodies.a.k: [0.01, 0.02]}\n");
  auto summary = [&](std::size_t i, const std::string& status, double v) {
    begin_attempt(s.runs[i]);
    write_file_atomic(s.runs[i].dir + "/summary.json",
                      "{\"status\": \"" + status +
                          "\", \"steps\": 20, \"wall_time_s\": 1.5, \"step_time_s\": 1.0, "
                          "\"final\": {\"x\": " +
                          std::to_string(v) + ", \"y\": null}}\n");
  };
  CHECK(next_action(read_run(s.runs[0])) == RunAction::start);
  // Point 0: three completed replicas; point 1: completed, failed numerically, interrupted.
  summary(0, "completed", 1.0);
  summary(1, "completed", 2.0);
  summary(2, "completed", 6.0);
  record_exit(s.runs[2], 0);
  summary(3, "completed", 4.0);
  summary(4, "failed: numerical instability at step 7", 0.0);
  record_exit(s.runs[4], 3);
  summary(5, "interrupted (signal 15) at step 10; checkpoint written", 0.0);
  write_file_atomic(s.runs[5].dir + "/checkpoint.ckpt", "x");
  record_exit(s.runs[5], 5);

  CHECK(read_run(s.runs[2]).state == RunState::completed);
  CHECK(next_action(read_run(s.runs[2])) == RunAction::skip);
  const RunRecord f = read_run(s.runs[4]);
  CHECK(f.state == RunState::failed);
  CHECK(f.status == "failed (exit 3): numerical instability at step 7");
  CHECK(next_action(f) == RunAction::skip); // repeats bit for bit: not retried
  CHECK(read_run(s.runs[5]).state == RunState::interrupted);
  CHECK(next_action(read_run(s.runs[5])) == RunAction::restart);
  begin_attempt(s.runs[5]); // a new attempt forgets the last exit code
  CHECK(read_run(s.runs[5]).exit_code == -1);
  record_exit(s.runs[5], 4); // an I/O error is retried, from the checkpoint
  CHECK(read_run(s.runs[5]).state == RunState::failed);
  CHECK(next_action(read_run(s.runs[5])) == RunAction::restart);
  record_exit(s.runs[5], 5);

  const AggregateCounts c = aggregate(s);
  CHECK(c.completed == 4);
  CHECK(c.failed == 1);
  CHECK(c.interrupted == 1);
  CHECK(c.first_failed_exit == 3);
  const std::string table = slurp(s.table_path());
  CHECK_THAT(table, Catch::StartsWith("id,replica,seed,bodies.a.k,status,wall_time_s,"
                                      "step_time_s,steps,x,y\n"
                                      "0000,0,1,0.01,completed,1.5,1,20,1,nan\n"));
  CHECK_THAT(table, Catch::Contains("\n0004,1,2,0.02,failed (exit 3): numerical instability at "
                                    "step 7,1.5,1,20,,\n"));
  // mean of 1, 2, 6 = 3; sample sd = sqrt(7); sem = sqrt(7/3) = 1.527525232
  const std::string sum = slurp(s.summary_path());
  CHECK(sum == "bodies.a.k,n,n_failed,n_pending,status,x_mean,x_sem,y_mean,y_sem\n"
               "0.01,3,0,0,completed,3,1.527525232,nan,nan\n"
               "0.02,1,1,1,failed,4,nan,nan,nan\n");

  // The same folders under a changed sweep are refused.
  Sweep other = load(kHead + "replicas: 3\ngrid: {bodies.a.k: [0.01, 0.03]}\n");
  other.out = out;
  for (auto& r : other.runs)
    r.dir = other.runs_dir() + "/" + r.id;
  CHECK_NOTHROW(check_run_dirs(s));
  CHECK_THROWS_WITH(check_run_dirs(other),
                    Catch::Contains("run 0003") && Catch::Contains("different sweep"));
  // Requested observables must exist in what the runs reported.
  s.observables = {"x", "z"};
  CHECK_THROWS_WITH(aggregate(s), Catch::Contains("observables[1]"));
  fs::remove_all(out);
}

TEST_CASE("regime columns carry the creep velocity, its error and the resolution",
          "[sweep][creep]") {
  const std::string out = workdir() + "/creep";
  Sweep s = sweep_in(out, kHead + "replicas: 2\ngrid: {bodies.a.k: [0.01]}\n");
  auto summary = [&](std::size_t i, double v, double se, bool resolved) {
    begin_attempt(s.runs[i]);
    write_file_atomic(
        s.runs[i].dir + "/summary.json",
        fmt::format("{{\"status\": \"completed\", \"steps\": 20, \"wall_time_s\": 1.5, "
                    "\"step_time_s\": 1.0, \"final\": {{\"x\": 1}}, \"study\": {{\"regime\": "
                    "\"stationary\", \"slip_ratio\": 0.5, \"creep\": {{\"velocity_gamma_R\": {}, "
                    "\"velocity_se_gamma_R\": {}, \"resolution_gamma_R\": {}, "
                    "\"displacement_2e6\": {}, \"resolved\": {}}}}}}}\n",
                    v, se, 3 * se, 10 * v, resolved ? "true" : "false"));
    record_exit(s.runs[i], 0);
  };
  summary(0, 0.02, 0.001, true);
  summary(1, 0.01, 0.004, false);
  const RunRecord r = read_run(s.runs[0]);
  CHECK(r.creep_gR == 0.02);
  CHECK(r.creep_resolved == 1);
  (void)aggregate(s);
  const std::string table = slurp(s.table_path());
  CHECK_THAT(table, Catch::StartsWith("id,replica,seed,bodies.a.k,status,wall_time_s,step_time_s,"
                                      "steps,regime,creep_velocity_gamma_R,creep_se_gamma_R,"
                                      "creep_resolution_gamma_R,creep_displacement_2e6,"
                                      "creep_resolved,x,study.slip_ratio\n"));
  CHECK_THAT(table, Catch::Contains(",stationary,0.02,0.001,0.003,0.2,yes,1,0.5\n"));
  CHECK_THAT(table, Catch::Contains(",stationary,0.01,0.004,0.012,0.1,no,1,0.5\n"));
  const std::string sum = slurp(s.summary_path());
  CHECK_THAT(sum, Catch::StartsWith("bodies.a.k,n,n_failed,n_pending,status,regime,"
                                    "creep_velocity_gamma_R_mean,creep_velocity_gamma_R_sem,"
                                    "creep_resolution_gamma_R_max,creep_resolved,x_mean,"));
  CHECK_THAT(sum, Catch::Contains("\n0.01,2,0,0,completed,stationary,0.015,0.005,0.012,1 of 2,"));
  fs::remove_all(out);
}

TEST_CASE("the Slurm script is a job array over the runs", "[sweep]") {
  const Sweep s = load(kHead + "workers: 4\nreplicas: 2\ngrid: {bodies.a.k: [0.01, 0.02, 0.03]}\n");
  SlurmOptions o;
  o.driver = "/opt/capsim/bin/capsim";
  o.sweep_file = "/home/u/sweep.yaml";
  o.time = "02:00:00";
  const std::string t = slurm_script(s, o);
  CHECK_THAT(t, Catch::StartsWith("#!/bin/bash\n"));
  // No throttle by default: `workers` is for one machine, not for a cluster's queue.
  CHECK_THAT(t, Catch::Contains("#SBATCH --array=0-5\n"));
  CHECK_THAT(t, Catch::Contains("cd '") && Catch::Contains("' || exit 1\n"));
  CHECK_THAT(t, Catch::Contains("##SBATCH --mem=") && Catch::Contains("##SBATCH --partition=") &&
                    Catch::Contains("##SBATCH --account="));
  o.throttle = 3;
  CHECK_THAT(slurm_script(s, o), Catch::Contains("#SBATCH --array=0-5%3\n"));
  CHECK_THAT(t, Catch::Contains("#SBATCH --cpus-per-task=2\n"));
  CHECK_THAT(t, Catch::Contains("#SBATCH --time=02:00:00\n"));
  CHECK_THAT(t, Catch::Contains("#SBATCH --signal=B:TERM@120\n"));
  CHECK_THAT(t, Catch::Contains("#SBATCH --requeue\n"));
  CHECK_THAT(t, Catch::Contains("'/opt/capsim/bin/capsim' sweep '/home/u/sweep.yaml' --only "
                                "\"$SLURM_ARRAY_TASK_ID\" &\n"));
  CHECK_THAT(t,
             Catch::Contains("scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\""));
}

TEST_CASE("a point's regime from its replicas follows the paper's rule", "[sweep]") {
  using capsim::io::point_regime;
  CHECK(point_regime({"rolling", "rolling", "rolling"}) == "rolling");
  CHECK(point_regime({"stationary", "stationary"}) == "stationary");
  CHECK(point_regime({"rolling", "stationary", "rolling"}) == "saltation");
  CHECK(point_regime({"saltation"}) == "saltation");
  CHECK(point_regime({"", "rolling"}) == "rolling");
  CHECK(point_regime({}) == "");
  // An undetermined replica never makes a point saltation.
  CHECK(point_regime({"undetermined", "undetermined"}) == "undetermined");
  CHECK(point_regime({"rolling", "undetermined", "rolling"}) == "undetermined (1 of 3)");
  CHECK(point_regime({"stationary", "undetermined"}) == "undetermined (1 of 2)");
}
