#include "toy_modules.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/scheduler.hpp>

#include <catch2/catch.hpp>
#include <cmath>

using namespace capsim;

namespace {
Registry toys() {
  Registry x;
  test::register_toys(x);
  return x;
}
} // namespace

TEST_CASE("the scheduler calls only the modules a scene has, in the documented order",
          "[scheduler]") {
  const Registry reg = toys();
  const Scene scene = load_scene_string(R"(
bodies: [{name: a, model: oscillators}, {name: b, model: oscillators}]
adhesion: [{model: pull, between: [a, b]}]
)",
                                        reg);
  auto sys = build_system(scene, reg, Log{});
  CHECK(!sys->fluid);
  CHECK(!sys->coupling);
  Scheduler s(*sys, scene.run);
  test::phase_log().clear();
  s.initialise();
  s.step();
  const std::vector<std::string> expect = {"adhesion_forces", "advance:a", "advance:b",
                                           "adhesion_topology"};
  CHECK(test::phase_log() == expect);
  CHECK(s.completed_steps() == 1);
  // The pull acted during the step: equal and opposite.
  CHECK(sys->bodies[0]->nodes().vx[0] == Approx(-0.01 + 1e-3));
  CHECK(sys->bodies[1]->nodes().vx[0] == Approx(-0.01 - 1e-3));
  CHECK_THAT(s.timing_table(), Catch::Contains("solid_advance") && Catch::Contains("total"));
}

TEST_CASE("an unstable body is refused before the run, naming the parameter", "[scheduler]") {
  const Registry reg = toys();
  const Scene scene = load_scene_string("bodies: [{name: stiff, model: oscillators, k: 9}]", reg);
  auto sys = build_system(scene, reg, Log{});
  Scheduler s(*sys, scene.run);
  CHECK_THROWS_WITH(s.initialise(), Catch::Contains("stiff.k"));
}

TEST_CASE("NaN in a body is caught within check_interval steps, naming step and node",
          "[scheduler]") {
  const Registry reg = toys();
  const Scene scene = load_scene_string(
      "run: {check_interval: 10}\nbodies: [{name: a, model: oscillators, n: 5}]", reg);
  auto sys = build_system(scene, reg, Log{});
  Scheduler s(*sys, scene.run);
  s.run(3);
  sys->bodies[0]->nodes().vx[2] = std::nan("");
  try {
    s.run(20);
    FAIL("no error");
  } catch (const NumericalInstability& e) {
    CHECK(e.step() == 10);
    CHECK(e.location() == "node 2");
    CHECK(e.phase() == "checks");
    CHECK_THAT(e.module(), Catch::Contains("a"));
  }
}

TEST_CASE("memory is checked against the limit before anything is allocated", "[scheduler]") {
  const Registry reg = toys();
  const Scene scene = load_scene_string("bodies: [{name: a, model: oscillators, n: 1000000}]", reg);
  CHECK(estimate_memory(scene, reg) == 73000000u);
  CHECK_THROWS_WITH(build_system(scene, reg, Log{}, 1000),
                    Catch::Contains("more memory than the limit"));
}
