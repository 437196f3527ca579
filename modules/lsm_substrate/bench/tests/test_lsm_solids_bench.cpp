// The "solids" benchmark: registration, its options (bad ones refused with the usage, --help),
// a short run through a registry holding every module of the build (both references and a
// line per case), and the answer of a registry that lacks the modules it builds.
#include <capsim/bench/solids.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/modules.hpp>

#include <catch2/catch.hpp>

#include <sstream>
#include <string>
#include <vector>

using namespace capsim;

TEST_CASE("registry: benchmark 'solids'", "[lsm_substrate][solids_bench]") {
  Registry reg;
  register_builtin_modules(reg);
  const BenchmarkInfo* b = reg.benchmark("solids");
  REQUIRE(b != nullptr);
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"--frobnicate"},
                                             {"--threads", "0"},
                                             {"--threads", "1,x"},
                                             {"--reps", "0"},
                                             {"--steps"}}) {
    std::ostringstream bad;
    CHECK(b->run(reg, args, bad) == 2);
    CHECK(bad.str().find("usage: capsim bench solids") != std::string::npos);
  }
  std::ostringstream help;
  CHECK(b->run(reg, {"--help"}, help) == 0);
  CHECK(help.str().find("--json") != std::string::npos);
  const bool all = reg.find("lsm_substrate") && reg.find("lsm_shell") && reg.find("lbm_d3q19");
  if (!all) return; // a build without one of them: the next case checks the answer
  std::ostringstream out;
  CHECK(b->run(reg, {"--reps", "2", "--steps", "1", "--threads", "1"}, out) == 0);
  CHECK(out.str().find("# fluid: lbm_d3q19 70x40x46") != std::string::npos);
  CHECK(out.str().find("# bound: in-place copy") != std::string::npos);
  for (const char* name : {"rk4/substrate", "rk4/shell", "rk4/total", "verlet/total"})
    CHECK(out.str().find(std::string(name) + "  ") != std::string::npos);
}

TEST_CASE("benchmark 'solids' builds its modules through the registry and names a missing one",
          "[lsm_substrate][solids_bench]") {
  Registry reg;
  modules::register_solids_bench(reg);
  std::ostringstream out;
  CHECK(reg.benchmark("solids")->run(reg, {"--reps", "5", "--threads", "1"}, out) == 2);
  CHECK(out.str().find("lsm_substrate") != std::string::npos);
}
