#include "toy_modules.hpp"

#include <capsim/core/scheduler.hpp>
#include <capsim/io/files.hpp>
#include <capsim/io/output.hpp>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace capsim;

namespace {
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
} // namespace

TEST_CASE("a run writes the effective scene, timeseries, summary and VTK index", "[io]") {
  Registry reg;
  test::register_toys(reg);
  const std::string dir = (std::filesystem::temp_directory_path() / "capsim_test_io").string();
  std::filesystem::remove_all(dir);
  const Scene scene =
      load_scene_string("run: {steps: 10}\noutput: {timeseries_interval: 5, snapshot_interval: 5}\n"
                        "bodies: [{name: a, model: oscillators}, {name: b, model: oscillators}]\n"
                        "adhesion: [{name: glue, model: pull, between: [a, b]}]",
                        reg, {"output.dir=" + dir});
  auto sys = build_system(scene, reg, Log{});
  Scheduler s(*sys, scene.run);
  io::OutputWriter out(scene, scene.output.dir);
  s.run(scene.run.steps, &out);
  const std::string csv = slurp(dir + "/timeseries.csv");
  CHECK_THAT(csv,
             Catch::StartsWith("step [dt],time [s],a.x0 [dx],b.x0 [dx],glue.force [m dx/dt^2]\n"));
  // Every event of the run reaches <instance>.<stream>.csv, in order.
  CHECK(slurp(dir + "/glue.ticks.csv") == "step [dt]\n0\n1\n2\n3\n4\n5\n6\n7\n8\n9\n");
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 4); // header + steps 0, 5, 10
  CHECK_THAT(slurp(dir + "/summary.json"),
             Catch::Contains("\"steps\": 10") && Catch::Contains("solid_advance"));
  CHECK_THAT(slurp(dir + "/scene.yaml"), Catch::Contains("oscillators"));
  const std::string pvd = slurp(dir + "/snapshots.pvd");
  CHECK_THAT(pvd, Catch::Contains("snapshots/a_0000000010.vtp"));
  CHECK_THAT(slurp(dir + "/snapshots/a_0000000005.vtp"),
             Catch::StartsWith("<?xml") && Catch::Contains("NumberOfPoints=\"4\""));
  std::filesystem::remove_all(dir);
}

TEST_CASE("atomic writes leave no temporary file and replace the old content", "[io]") {
  const std::string p = (std::filesystem::temp_directory_path() / "capsim_atomic.txt").string();
  io::write_file_atomic(p, "one");
  io::write_file_atomic(p, "two");
  CHECK(slurp(p) == "two");
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::temp_directory_path()))
    CHECK(e.path().string().find("capsim_atomic.txt.tmp") == std::string::npos);
  std::filesystem::remove(p);
  CHECK_THROWS_AS(io::write_file_atomic("/nonexistent-dir/x", "a"), IoError);
}
