#include "toy_modules.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/scene.hpp>

#include <catch2/catch.hpp>
#include <string>

using namespace capsim;

namespace {
const Registry& toys() {
  static Registry r = [] {
    Registry x;
    test::register_toys(x);
    return x;
  }();
  return r;
}
const char* kScene = R"(
run: {steps: 20, seed: 7}
bodies:
  - {name: a, model: oscillators, n: 3, k: 0.04}
  - {name: b, model: oscillators}
adhesion:
  - {model: pull, between: [a, b], force: 0.002}
)";

std::string error_of(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  try {
    (void)load_scene_string(yaml, toys(), sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}
} // namespace

TEST_CASE("a scene names its modules, and effective parameters include defaults", "[scene]") {
  const Scene s = load_scene_string(kScene, toys());
  CHECK(s.run.steps == 20);
  CHECK(s.run.seed == 7);
  CHECK(!s.fluid);
  REQUIRE(s.bodies.size() == 2);
  CHECK(s.bodies[1].params.integer("n") == 4); // default
  REQUIRE(s.adhesion.size() == 1);
  CHECK(s.adhesion[0].body_a == "a");
  const std::string y = to_yaml(s);
  CHECK_THAT(y, Catch::Contains("check_interval") && Catch::Contains("k: 0.01"));
  // The echo is itself a valid scene that loads to the same parameters.
  const Scene again = load_scene_string(y, toys());
  CHECK(again.bodies[0].params.values() == s.bodies[0].params.values());
}

TEST_CASE("unknown keys are rejected with path and did-you-mean", "[scene]") {
  CHECK_THAT(error_of("runn: {steps: 1}"),
             Catch::Contains("'runn'") && Catch::Contains("did you mean 'run'"));
  CHECK_THAT(error_of("run: {stpes: 1}"),
             Catch::Contains("run.stpes") && Catch::Contains("did you mean 'steps'"));
  CHECK_THAT(error_of("bodies: [{name: a, model: oscillators, kk: 1}]"),
             Catch::Contains("bodies[0].kk") && Catch::Contains("did you mean 'k'"));
}

TEST_CASE("wrong types and out-of-range values name the key, value and range", "[scene]") {
  CHECK_THAT(error_of("run: {steps: many}"),
             Catch::Contains("run.steps") && Catch::Contains("'many'"));
  CHECK_THAT(error_of("run: {steps: -5}"),
             Catch::Contains("run.steps") && Catch::Contains("[0, 1e+12]"));
  CHECK_THAT(error_of("run: {steps: 2.5}"), Catch::Contains("expected an integer"));
  CHECK_THAT(error_of("bodies: [{name: a, model: oscillators, k: .nan}]"),
             Catch::Contains("not a finite number"));
  CHECK_THAT(error_of("bodies: [{name: a, model: oscillators, k: [1, 2]}]"),
             Catch::Contains("expected a real"));
  CHECK_THAT(error_of("units: {dx: 0}"), Catch::Contains("units.dx"));
  CHECK(error_of("run: {steps: 1.5e5}") == "(no error)"); // integral reals are integers
}

TEST_CASE("structural errors: unknown model, missing name, unknown body, duplicates", "[scene]") {
  CHECK_THAT(error_of("bodies: [{name: a, model: shell}]"),
             Catch::Contains("bodies[0].model") && Catch::Contains("one of: oscillators"));
  CHECK_THAT(error_of("bodies: [{model: oscillators}]"), Catch::Contains("bodies[0].name"));
  CHECK_THAT(error_of("bodies: [{name: a, model: oscillators}, {name: a, model: oscillators}]"),
             Catch::Contains("duplicate body name"));
  CHECK_THAT(
      error_of(
          "bodies: [{name: a, model: oscillators}]\nadhesion: [{model: pull, between: [a, c]}]"),
      Catch::Contains("adhesion[0].between") && Catch::Contains("'c'"));
  CHECK_THAT(error_of("run: {steps: 1, steps: 2}"), Catch::Contains("duplicate key"));
  CHECK_THAT(error_of("bodies: {name: a}"), Catch::Contains("a list of bodies"));
  CHECK_THAT(error_of("fluid: {model: lbm}"), Catch::Contains("fluid.model"));
  CHECK_THAT(error_of("coupling: {model: x}"), Catch::Contains("coupling.model"));
}

TEST_CASE("hostile text: garbage, binary, deep nesting, huge files", "[scene]") {
  CHECK_THAT(error_of("run: [unclosed"), Catch::Contains("valid YAML"));
  CHECK_THAT(error_of(std::string("run:\0\x01\x02", 8)), Catch::Contains("NUL"));
  CHECK_THAT(error_of("just a string"), Catch::Contains("not a scene"));
  std::string deep = "run: ";
  for (int i = 0; i < 100; ++i)
    deep += "[";
  for (int i = 0; i < 100; ++i)
    deep += "]";
  CHECK_THAT(error_of(deep), Catch::Contains("nested too deeply"));
  LoadLimits small;
  small.max_file_bytes = 10;
  CHECK_THROWS_WITH(load_scene_string(kScene, toys(), {}, small),
                    Catch::Contains("scene too large"));
  CHECK(error_of("") == "(no error)"); // an empty scene is valid: it builds nothing
}

TEST_CASE("overrides (the driver's set option) use the same validation as the file", "[scene]") {
  const Scene s = load_scene_string(
      kScene, toys(), {"run.steps=5", "bodies.b.k=0.09", "bodies.0.n=6", "adhesion.0.force=0.001"});
  CHECK(s.run.steps == 5);
  CHECK(s.bodies[1].params.real("k") == 0.09);
  CHECK(s.bodies[0].params.integer("n") == 6);
  CHECK(s.adhesion[0].params.real("force") == 0.001);
  CHECK_THAT(error_of(kScene, {"bodies.b.k=-1"}), Catch::Contains("bodies[1].k"));
  CHECK_THAT(error_of(kScene, {"bodies.zz.k=1"}), Catch::Contains("no list item 'zz'"));
  CHECK_THAT(error_of(kScene, {"run.steps"}), Catch::Contains("malformed override"));
  CHECK_THAT(error_of(kScene, {"run.stepz=3"}), Catch::Contains("did you mean 'steps'"));
  // A new section can be created by an override.
  CHECK(load_scene_string(kScene, toys(), {"output.dir=elsewhere"}).output.dir == "elsewhere");
}
