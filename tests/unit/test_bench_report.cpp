// The module benchmarks' report (capsim/core/bench_report.hpp): medians, ratios as medians of
// the per-repetition ratios, the thread choice (--threads, else OMP_NUM_THREADS, else the
// default), the table (one line per case, both references in the header) and the JSON object.
#include <capsim/core/bench_report.hpp>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>

using namespace capsim::bench;

namespace {
// Sets OMP_NUM_THREADS for one scope and restores it.
struct EnvOmp {
  std::optional<std::string> saved;
  explicit EnvOmp(const char* value) {
    if (const char* v = std::getenv("OMP_NUM_THREADS")) saved = v;
    if (value)
      setenv("OMP_NUM_THREADS", value, 1);
    else
      unsetenv("OMP_NUM_THREADS");
  }
  ~EnvOmp() {
    if (saved)
      setenv("OMP_NUM_THREADS", saved->c_str(), 1);
    else
      unsetenv("OMP_NUM_THREADS");
  }
};

BenchReport sample() {
  BenchReport r;
  r.benchmark = "sample";
  r.kernel = "a kernel";
  r.fluid = "lbm_d3q19 70x40x46";
  r.nx = 70;
  r.ny = 40;
  r.nz = 46;
  r.steps = 2;
  r.reps = 3;
  r.notes = {{"bonds", "14800", true}, {"geometry", "flat \"patch\""}};
  // Per-repetition ratios kernel/fluid 0.5, 2.5, 0.1 (median 0.5), while the medians' ratio
  // is 3/4: the report must give the former.
  r.cases.push_back({"fast", 1, {1e-3, 10e-3, 3e-3}, {2e-3, 4e-3, 30e-3}, {1e-3, 1e-3, 1e-3}});
  r.cases.push_back({"no_fluid", 2, {1e-3, 2e-3, 3e-3}, {}, {2e-3, 2e-3, 2e-3}});
  r.targets = {{"fast", 0.4}};
  return r;
}
} // namespace

TEST_CASE("bench report: median, and ratios as medians of per-repetition ratios",
          "[bench_report]") {
  CHECK(median({}) == 0.0);
  CHECK(median({3.0, 1.0, 2.0}) == 2.0);
  CHECK(median({4.0, 1.0, 3.0, 2.0}) == 2.5);
  const BenchReport r = sample();
  CHECK(r.cases[0].over_fluid() == Approx(0.5));
  CHECK(r.cases[0].kernel_ms() == Approx(3.0));
  CHECK(r.cases[0].fluid_ms() == Approx(4.0));
  CHECK(r.cases[0].over_bound() == Approx(3.0));
  CHECK(r.cases[1].over_fluid() == 0.0);
  CHECK(r.bound_model() == "in-place copy, 19 doubles read + 19 written per cell, one array, "
                           "304 B/cell");
  CHECK(r.bound_bytes() == 304.0 * 70 * 40 * 46);
  CHECK_FALSE(r.targets_met()); // 0.5 > 0.4
  BenchReport met = r;
  met.targets[0].max = 0.6;
  CHECK(met.targets_met());
}

TEST_CASE("bench report: threads from --threads, else OMP_NUM_THREADS, else the default",
          "[bench_report]") {
  {
    const EnvOmp env(nullptr);
    CHECK_FALSE(omp_num_threads_env());
    CHECK(pick_threads(0, 3) == 3);
    CHECK(pick_threads(2, 3) == 2);
  }
  {
    const EnvOmp env("4,2");
    CHECK(omp_num_threads_env() == 4);
    CHECK(pick_threads(0, 1) == 4);
    CHECK(pick_threads(1, 3) == 1);
  }
  for (const char* bad : {"", "zero", "0", "-2", "3x"}) {
    const EnvOmp env(bad);
    CHECK_FALSE(omp_num_threads_env());
    CHECK(pick_threads(0, 5) == 5);
  }
}

TEST_CASE("bench report: the table has both references and one line per case", "[bench_report]") {
  std::ostringstream out;
  print_table(sample(), out);
  const std::string s = out.str();
  CHECK_THAT(s, Catch::Contains("# fluid: lbm_d3q19 70x40x46"));
  CHECK_THAT(s, Catch::Contains("# bound: in-place copy, 19 doubles read + 19 written per cell, "
                                "one array, 304 B/cell; lattice 70x40x46"));
  CHECK_THAT(s, Catch::Contains("# bonds: 14800"));
  std::istringstream in(s);
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string name, threads, kernel, fluid, bound, x_fluid, x_bound;
    words >> name >> threads >> kernel >> fluid >> bound >> x_fluid >> x_bound;
    if (name == "case") continue;
    ++rows;
    if (name == "fast") {
      CHECK(threads == "1");
      CHECK(x_fluid == "0.500");
      CHECK(x_bound == "3.000");
    } else {
      CHECK(name == "no_fluid");
      CHECK(threads == "2");
      CHECK(fluid == "-");
      CHECK(x_fluid == "-");
      CHECK(x_bound == "1.000");
    }
  }
  CHECK(rows == 2);
  CHECK_THAT(s, Catch::Contains("# target: fast x_fluid <= 0.4 at every thread count: NOT met"));
}

TEST_CASE("bench report: one JSON object with the cases, machine and setup", "[bench_report]") {
  std::ostringstream out;
  print_json(sample(), out);
  const nlohmann::json j = nlohmann::json::parse(out.str());
  CHECK(j["benchmark"] == "sample");
  CHECK(j["fluid_reference"] == "lbm_d3q19 70x40x46");
  CHECK(j["bound_reference"] ==
        "in-place copy, 19 doubles read + 19 written per cell, one array, 304 B/cell");
  CHECK(j["lattice"] == nlohmann::json::array({70, 40, 46}));
  CHECK(j["reps"] == 3);
  CHECK(j["steps"] == 2);
  CHECK(j["machine"]["hardware_threads"].is_number());
  CHECK(j["machine"]["omp_max_threads"].is_number());
  CHECK(j["machine"].contains("omp_num_threads_env"));
  CHECK(j["setup"]["bonds"] == 14800);
  CHECK(j["setup"]["geometry"] == "flat \"patch\"");
  REQUIRE(j["cases"].size() == 2);
  const auto& a = j["cases"][0];
  CHECK(a["name"] == "fast");
  CHECK(a["threads"] == 1);
  CHECK(a["kernel_ms"].get<double>() == Approx(3.0));
  CHECK(a["fluid_ms"].get<double>() == Approx(4.0));
  CHECK(a["bound_ms"].get<double>() == Approx(1.0));
  CHECK(a["kernel_over_fluid"].get<double>() == Approx(0.5));
  CHECK(a["kernel_over_bound"].get<double>() == Approx(3.0));
  CHECK(a["fluid_over_bound"].get<double>() == Approx(4.0));
  CHECK(a["bound_gb_per_s"].get<double>() == Approx(304.0 * 70 * 40 * 46 / 1e-3 * 1e-9));
  const auto& b = j["cases"][1];
  CHECK(b["fluid_ms"].is_null());
  CHECK(b["kernel_over_fluid"].is_null());
  CHECK(b["kernel_over_bound"].get<double>() == Approx(1.0));
  REQUIRE(j["targets"].size() == 1);
  CHECK(j["targets"][0]["case"] == "fast");
  CHECK(j["targets"][0]["met"] == false);
}
