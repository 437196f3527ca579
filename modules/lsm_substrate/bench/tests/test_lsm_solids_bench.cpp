// The "solids" benchmark: registration (moved here from test_lsm_substrate together with the
// benchmark itself) and a short run.
#include <capsim/bench/solids.hpp>
#include <capsim/core/registry.hpp>

#include <catch2/catch.hpp>

#include <sstream>

using namespace capsim;

TEST_CASE("registry: benchmark 'solids'", "[lsm_substrate][solids_bench]") {
  Registry reg;
  modules::register_solids_bench(reg);
  const BenchmarkInfo* b = reg.benchmark("solids");
  REQUIRE(b != nullptr);
  std::ostringstream out;
  CHECK(b->run(reg, {"--reps", "5", "--threads", "1"}, out) == 0);
  CHECK(out.str().find("fluid") != std::string::npos);
  std::ostringstream bad;
  CHECK(b->run(reg, {"--frobnicate"}, bad) == 2);
}
