// Outputs of a whole scene: Bell rupture events reach <instance>.ruptures.csv, one row per
// rupture, so the paper's Fig. 8 map can be made from them.
#include <capsim/capsim.hpp>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

using namespace capsim;

TEST_CASE("every Bell rupture is written to ruptures.csv", "[outputs]") {
  Registry reg;
  register_builtin_modules(reg);
  const std::string dir =
      (std::filesystem::temp_directory_path() / "capsim_test_ruptures").string();
  std::filesystem::remove_all(dir);
  const Scene scene = load_scene_string(R"(
run: {steps: 600, seed: 5}
output: {timeseries_interval: 100}
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 12, 9.0], radius: 6.0, subdivisions: 2, k: 1.0e-3}
  - {name: substrate, model: lsm_substrate, nx: 24, ny: 24, nz: 4, k: 2.0e-4}
adhesion:
  - {name: glue, model: bell, between: [capsule, substrate], kappa: 2.0e-5, l_eq: 1.0,
     k_on: 2.0e-2, k_off: 5.0e-3}
)",
                                        reg, {"output.dir=" + dir});
  auto sys = build_system(scene, reg, Log{});
  Scheduler s(*sys, scene.run);
  io::OutputWriter out(scene, scene.output.dir);
  s.run(scene.run.steps, &out);
  std::ifstream csv(dir + "/glue.ruptures.csv");
  REQUIRE(csv.good());
  std::string line;
  std::getline(csv, line);
  CHECK(line.rfind("step [dt],dx [dx],dy [dx],r [dx]", 0) == 0);
  long rows = 0;
  std::int64_t last_step = -1;
  while (std::getline(csv, line)) {
    const std::int64_t step = std::stoll(line.substr(0, line.find(',')));
    CHECK(step >= last_step); // in time order
    last_step = step;
    ++rows;
  }
  std::ifstream js(dir + "/summary.json");
  const auto summary = nlohmann::json::parse(js);
  const double broken = summary["final"]["glue.bonds_broken_total"].get<double>();
  INFO("ruptures written: " << rows);
  CHECK(rows > 10);
  CHECK(double(rows) == broken);
  std::filesystem::remove_all(dir);
}

namespace {
// A capsule over a substrate with Bell bonds in a 24 x 24 x 20 box and a study section;
// `set` adds overrides (run.steps, study keys).
Scene tiny_study_scene(const Registry& reg, const std::vector<std::string>& set) {
  return load_scene_file(std::string(CAPSIM_SOURCE_DIR) + "/tests/integration/tiny_study.yaml", reg,
                         set);
}

// The same scene run whole with the outputs into `dir`.
void run_study_scene(const std::string& dir, const std::vector<std::string>& set) {
  Registry reg;
  register_builtin_modules(reg);
  std::filesystem::remove_all(dir);
  std::vector<std::string> overrides = {"output.dir=" + dir};
  overrides.insert(overrides.end(), set.begin(), set.end());
  const Scene scene = tiny_study_scene(reg, overrides);
  auto sys = build_system(scene, reg, Log{});
  Scheduler s(*sys, scene.run);
  io::OutputWriter out(scene, scene.output.dir);
  out.enable_study(reg);
  s.run(scene.run.steps, &out);
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    last = line;
  return last;
}
std::string second_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  return line;
}
} // namespace

TEST_CASE("a contact preparation stops when converged, and a run started from its checkpoint "
          "begins with the same state, bit for bit, and shears",
          "[outputs][study][prepare]") {
  Registry reg;
  register_builtin_modules(reg);
  const auto tmp = std::filesystem::temp_directory_path();
  const std::string prep_dir = (tmp / "capsim_test_prepare").string();
  const std::string flow_dir = (tmp / "capsim_test_from").string();
  std::filesystem::remove_all(prep_dir);
  std::filesystem::remove_all(flow_dir);
  // Preparation: the fluid at rest; a tolerance every window meets, so it stops at the first
  // row that closes a whole window (step 50, rows every 10), long before run.steps.
  const Scene prep = tiny_study_scene(
      reg, {"output.dir=" + prep_dir, "run.steps=400", "output.timeseries_interval=10",
            "study.prepare=true", "study.prepare_window=50", "study.prepare_tolerance=1e6"});
  CHECK(prep.fluid->params.real("top_wall_velocity") == 0.0);
  auto prep_sys = build_system(prep, reg, Log{});
  Scheduler ps(*prep_sys, prep.run);
  io::OutputWriter po(prep, prep.output.dir);
  po.enable_study(reg);
  ps.run(prep.run.steps, &po);
  REQUIRE(po.contact().converged);
  CHECK(ps.completed_steps() == 50);
  REQUIRE(std::filesystem::exists(prep_dir + "/checkpoint.ckpt"));
  {
    std::ifstream js(prep_dir + "/summary.json");
    const auto j = nlohmann::json::parse(js);
    CHECK(j["status"] == "completed");
    CHECK(j["study"]["prepare"]["converged"] == true);
    CHECK(j["study"]["prepare"]["criteria"].size() == po.contact().checks.size());
  }
  // The study run: shear on, another seed; it goes on from step 50 to run.steps.
  const Scene flow = tiny_study_scene(reg, {"output.dir=" + flow_dir, "run.steps=120",
                                            "output.timeseries_interval=10", "run.seed=11",
                                            "study.shear_rate=50", "fluid.top_wall_start_step=0"});
  auto flow_sys = build_system(flow, reg, Log{});
  Scheduler fs(*flow_sys, flow.run);
  io::OutputWriter fo(flow, flow.output.dir);
  fo.enable_study(reg);
  fo.start_from(fs, prep_dir + "/checkpoint.ckpt", reg);
  CHECK(fs.completed_steps() == 50);
  for (std::size_t b = 0; b < 2; ++b) {
    const NodeSet& a = prep_sys->bodies[b]->nodes();
    const NodeSet& c = flow_sys->bodies[b]->nodes();
    CHECK(a.x == c.x);
    CHECK(a.y == c.y);
    CHECK(a.z == c.z);
    CHECK(a.vx == c.vx);
    CHECK(a.vy == c.vy);
    CHECK(a.vz == c.vz);
  }
  Observables oa, ob;
  io::OutputWriter::observe_all(*prep_sys, 50, oa);
  io::OutputWriter::observe_all(*flow_sys, 50, ob);
  CHECK(oa.values() == ob.values()); // fluid, bodies, coupling and bonds alike
  fs.run(flow.run.steps - fs.completed_steps(), &fo);
  CHECK(fs.completed_steps() == 120);
  // Its first row is the preparation's last (but for the counts per interval: the bonds
  // formed and broken since the preparation's last row, none); its outputs are its own.
  const std::string first = second_line(flow_dir + "/timeseries.csv");
  const std::string prep_last = last_line(prep_dir + "/timeseries.csv");
  CHECK(first.rfind("50,", 0) == 0);
  REQUIRE(prep_last.rfind("50,", 0) == 0);
  std::vector<std::string> names;
  for (const auto& n : oa.names())
    if (n != "glue.bonds_formed" && n != "glue.bonds_broken") names.push_back(n);
  const auto a_cols = io::read_csv_columns(prep_dir + "/timeseries.csv", names);
  const auto b_cols = io::read_csv_columns(flow_dir + "/timeseries.csv", names);
  REQUIRE(a_cols[0].size() == 6);
  REQUIRE(b_cols[0].size() == 8);
  for (std::size_t c = 0; c < names.size(); ++c) {
    INFO(names[c]);
    CHECK(a_cols[c].back() == b_cols[c].front());
  }
  std::ifstream js(flow_dir + "/summary.json");
  const auto j = nlohmann::json::parse(js);
  CHECK(j["status"] == "completed");
  CHECK(j["first_step"] == 50);
  CHECK(j["started_from"]["step"] == 50);
  CHECK(j["final"]["capsule.com_x"].get<double>() >
        oa.values()[std::size_t(std::find(oa.names().begin(), oa.names().end(),
                                          "capsule.com_x") -
                                oa.names().begin())] +
            1e-3); // the shear moved it
  std::filesystem::remove_all(prep_dir);
  std::filesystem::remove_all(flow_dir);
}

TEST_CASE("a run started from a checkpoint refuses a scene that does not fit, naming what "
          "differs",
          "[outputs][study][prepare]") {
  Registry reg;
  register_builtin_modules(reg);
  const auto tmp = std::filesystem::temp_directory_path();
  const std::string prep_dir = (tmp / "capsim_test_prepare_fit").string();
  run_study_scene(prep_dir, {"run.steps=20", "output.checkpoint_final=true"});
  const std::string ckpt = prep_dir + "/checkpoint.ckpt";
  REQUIRE(std::filesystem::exists(ckpt));
  auto refusal = [&](const std::vector<std::string>& set) -> std::string {
    const std::string dir = (tmp / "capsim_test_from_fit").string();
    std::filesystem::remove_all(dir);
    std::vector<std::string> o = {"output.dir=" + dir, "run.steps=100"};
    o.insert(o.end(), set.begin(), set.end());
    const Scene sc = tiny_study_scene(reg, o);
    auto sys = build_system(sc, reg, Log{});
    Scheduler s(*sys, sc.run);
    io::OutputWriter w(sc, sc.output.dir);
    std::string what = "(no error)";
    try {
      w.start_from(s, ckpt, reg);
    } catch (const Error& e) {
      what = e.what();
    }
    std::filesystem::remove_all(dir);
    return what;
  };
  // Keys that do not change the structure may differ.
  CHECK(refusal({"study.shear_rate=20", "run.seed=9", "adhesion.glue.k_off=1e-2"}) == "(no error)");
  CHECK_THAT(refusal({"fluid.nx=26", "bodies.substrate.nx=28"}),
             Catch::Contains("fluid box: checkpoint 24 x 24 x 20, scene 26 x 24 x 20") &&
                 Catch::Contains("bodies[1] nodes: checkpoint 2704, scene 2912"));
  CHECK_THAT(refusal({"bodies.capsule.subdivisions=1"}),
             Catch::Contains("bodies[0] nodes: checkpoint 486, scene 126"));
  CHECK_THAT(refusal({"adhesion.glue.model=morse", "adhesion.glue.kappa=null",
                      "adhesion.glue.k_on=null", "adhesion.glue.k_off=null"}),
             Catch::Contains("adhesion: checkpoint [glue (bell between capsule, substrate)], "
                             "scene [glue (morse between capsule, substrate)]"));
  CHECK_THAT(refusal({"study.time_compression=2"}),
             Catch::Contains("time compression (study.compression_applied): checkpoint 1, "
                             "scene 2"));
  CHECK_THAT(refusal({"run.steps=20"}), Catch::Contains("run.steps") && Catch::Contains("> 20"));
  std::filesystem::remove_all(prep_dir);
}

TEST_CASE("a study writes profiles.csv and the Bell bonds' state at study.profile_step",
          "[outputs][study]") {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "capsim_test_bond_state").string();
  run_study_scene(dir, {"study.profile_step=40"});
  CHECK(std::filesystem::exists(dir + "/profiles.csv"));
  // The bond count at step 40, from timeseries.csv.
  const auto ts = io::read_csv_columns(dir + "/timeseries.csv", {"step", "glue.bonds"});
  double bonds_at_40 = -1;
  for (std::size_t r = 0; r < ts[0].size(); ++r)
    if (ts[0][r] == 40) bonds_at_40 = ts[1][r];
  REQUIRE(bonds_at_40 > 0);
  std::ifstream bs(dir + "/glue.bond_state.csv");
  REQUIRE(bs.good());
  std::string line;
  std::getline(bs, line);
  CHECK(line.rfind("dx [dx],dy [dx],r [dx],length [dx],tension", 0) == 0);
  const auto b = io::read_csv_columns(
      dir + "/glue.bond_state.csv",
      {"length", "kr_dt", "w_r", "dx", "dy", "r", "tension", "capsule_node", "substrate_node"});
  const long rows = long(b[0].size());
  for (long r = 0; r < rows; ++r) {
    const auto k = std::size_t(r);
    bool complete = true; // all 9 values of the row present (a short row reads as NaN)
    for (const auto& col : b)
      complete = complete && std::isfinite(col[k]);
    REQUIRE(complete);
    CHECK(b[0][k] > 0);                              // length
    CHECK(b[1][k] > 0);                              // k_r dt
    CHECK(b[2][k] == Approx(-std::expm1(-b[1][k]))); // w_r = 1 - exp(-k_r dt), eq. 6
  }
  CHECK(double(rows) == bonds_at_40);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a study's summary has the creep next to the label and the slip ratio",
          "[outputs][study][creep]") {
  const std::string dir = (std::filesystem::temp_directory_path() / "capsim_test_creep").string();
  run_study_scene(dir,
                  {"run.steps=120", "output.timeseries_interval=5", "fluid.top_wall_start_step=0",
                   "study.shear_rate=500", "study.regime_window=30"});
  const auto ts =
      io::read_csv_columns(dir + "/timeseries.csv", {"step", "capsule.com_x", "capsule.omega_y",
                                                     "capsule.r_mean", "capsule.vcom_x"});
  REQUIRE(ts[0].size() == 25);
  std::ifstream js(dir + "/summary.json");
  const auto st = nlohmann::json::parse(js)["study"];
  // The slip ratio from the rows of the last three quarters (steps 30 ... 120).
  double wr = 0, v = 0;
  for (std::size_t i = 0; i < ts[0].size(); ++i)
    if (ts[0][i] >= 30) {
      wr += ts[2][i] * ts[3][i];
      v += ts[4][i];
    }
  CHECK(st["slip_ratio"].get<double>() == Approx(wr / v).epsilon(1e-12));
  // The creep: the fitted line over the stretch the label is about, in dx/dt and gamma_dot R.
  const auto& c = st["creep"];
  const RegimeRule rule{0, 30, st["regime_rule"]["moving_velocity"].get<double>(), 0.01, 3};
  const RegimeResult r = classify_regime(ts[0], ts[1], rule);
  CHECK(st["regime"] == r.regime);
  const LinearTrend f =
      fit_trend(ts[0], ts[1], c["from_step"].get<double>(), c["to_step"].get<double>());
  CHECK(c["to_step"].get<double>() == 120);
  CHECK(c["velocity"].get<double>() == Approx(f.slope).epsilon(1e-12));
  CHECK(c["velocity_se"].get<double>() == Approx(f.se).epsilon(1e-12));
  CHECK(c["resolution"].get<double>() == Approx(3 * f.se).epsilon(1e-12));
  CHECK(c["displacement_2e6"].get<double>() == Approx(f.slope * 2e6).epsilon(1e-12));
  const std::string label = st["regime_label"];
  CHECK(label.rfind(r.regime + " (", 0) == 0);
  CHECK(label.find("gamma_dot R") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a study's mean velocity ends at the run's last step, not at the last row",
          "[outputs][study]") {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "capsim_test_mean_velocity").string();
  // 70 steps, rows every 20: the last row is at step 60, a quarter of the run at 17.5.
  run_study_scene(dir, {"run.steps=70", "fluid.top_wall_start_step=0", "study.shear_rate=500"});
  const auto ts = io::read_csv_columns(dir + "/timeseries.csv", {"step", "capsule.com_x"});
  REQUIRE(ts[0] == std::vector<double>{0, 20, 40, 60});
  std::ifstream js(dir + "/summary.json");
  const auto summary = nlohmann::json::parse(js);
  const double x_end = summary["final"]["capsule.com_x"].get<double>();
  CHECK(std::abs(x_end - ts[1][3]) > 1e-9); // the last 10 steps moved the capsule
  const double x_quarter = ts[1][0] + (17.5 / 20) * (ts[1][1] - ts[1][0]);
  CHECK(summary["study"]["mean_velocity"].get<double>() ==
        Approx((x_end - x_quarter) / (70 - 17.5)).epsilon(1e-12));
  std::filesystem::remove_all(dir);
}
