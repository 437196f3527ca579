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

TEST_CASE("a study writes profiles.csv and the Bell bonds' state at study.profile_step",
          "[outputs][study]") {
  Registry reg;
  register_builtin_modules(reg);
  const std::string dir =
      (std::filesystem::temp_directory_path() / "capsim_test_bond_state").string();
  std::filesystem::remove_all(dir);
  const Scene scene = load_scene_string(R"(
run: {steps: 60, seed: 3}
output: {timeseries_interval: 20}
fluid: {model: lbm_d3q19, nx: 24, ny: 24, nz: 20, tau: 1.0, top_wall_start_step: 10}
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 12, 11.0], radius: 6.0, subdivisions: 2,
     k: 0.05, mass: 3.0}
  - {name: substrate, model: lsm_substrate, nx: 26, ny: 26, nz: 4, origin: [-0.5, -0.5, -0.5],
     k: 0.01}
coupling: {model: bounce_back}
adhesion:
  - {name: glue, model: bell, between: [capsule, substrate], kappa: 1.0e-4, k_on: 2.0e-2,
     k_off: 5.0e-3}
study: {capsule: capsule, substrate: substrate, adhesion: glue, shear_rate: 1.0,
        profile_step: 40}
)",
                                        reg, {"output.dir=" + dir});
  auto sys = build_system(scene, reg, Log{});
  Scheduler s(*sys, scene.run);
  io::OutputWriter out(scene, scene.output.dir);
  out.enable_study(reg);
  s.run(scene.run.steps, &out);
  CHECK(std::filesystem::exists(dir + "/profiles.csv"));
  // The bond count at step 40, from timeseries.csv.
  std::ifstream ts(dir + "/timeseries.csv");
  std::string line;
  std::getline(ts, line);
  std::size_t col = 0, c = 0;
  for (std::size_t p = 0, q; p != std::string::npos; p = q == std::string::npos ? q : q + 1, ++c) {
    q = line.find(',', p);
    if (line.compare(p, 11, "glue.bonds ") == 0) col = c;
  }
  REQUIRE(col > 0);
  double bonds_at_40 = -1;
  while (std::getline(ts, line)) {
    if (line.rfind("40,", 0) != 0) continue;
    std::size_t p = 0;
    for (std::size_t k = 0; k < col; ++k)
      p = line.find(',', p) + 1;
    bonds_at_40 = std::stod(line.substr(p));
  }
  REQUIRE(bonds_at_40 > 0);
  std::ifstream bs(dir + "/glue.bond_state.csv");
  REQUIRE(bs.good());
  std::getline(bs, line);
  CHECK(line.rfind("dx [dx],dy [dx],r [dx],length [dx],tension", 0) == 0);
  long rows = 0;
  while (std::getline(bs, line)) {
    std::vector<double> v;
    for (std::size_t p = 0; p <= line.size();) {
      const std::size_t q = std::min(line.find(',', p), line.size());
      v.push_back(std::stod(line.substr(p, q - p)));
      p = q + 1;
    }
    REQUIRE(v.size() == 9);
    CHECK(v[3] > 0);                           // length
    CHECK(v[5] > 0);                           // k_r dt
    CHECK(v[6] == Approx(-std::expm1(-v[5]))); // w_r = 1 - exp(-k_r dt), eq. 6
    ++rows;
  }
  CHECK(double(rows) == bonds_at_40);
  std::filesystem::remove_all(dir);
}
