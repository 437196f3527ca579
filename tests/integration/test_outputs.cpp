// Outputs of a whole scene: Bell rupture events reach <instance>.ruptures.csv, one row per
// rupture, so the paper's Fig. 8 map can be made from them.
#include <capsim/capsim.hpp>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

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
