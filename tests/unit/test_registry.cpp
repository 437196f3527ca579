#include "toy_modules.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/modules.hpp>

#include <catch2/catch.hpp>

using namespace capsim;

TEST_CASE("unknown module names list the valid ones", "[registry]") {
  Registry r;
  test::register_toys(r);
  CHECK(r.body("oscillators").name == "oscillators");
  CHECK_THROWS_WITH(r.body("oscilators", "bodies[0].model"),
                    Catch::Contains("bodies[0].model") && Catch::Contains("one of: oscillators"));
  CHECK_THROWS_WITH(r.fluid("lbm"), Catch::Contains("no fluid module is built in"));
}

TEST_CASE("registering a name twice is an error", "[registry]") {
  Registry r;
  test::register_toys(r);
  CHECK_THROWS_AS(test::register_toys(r), Error);
}

TEST_CASE("the builtin list registers every module compiled in", "[registry]") {
  Registry r;
  register_builtin_modules(r);
  const auto folders = builtin_module_folders();
  // Every compiled-in module folder registers at least one module or benchmark.
  CHECK(r.list().size() + r.benchmarks().size() >= folders.size());
  for (const auto& e : r.list()) {
    CHECK(!e.summary.empty());
    for (const auto& p : e.schema->specs()) {
      INFO(e.name << "." << p.key);
      CHECK(!p.doc.empty());
    }
  }
}
