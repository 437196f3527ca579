// The module benchmarks' report: see capsim/core/bench_report.hpp.
#include <capsim/core/bench_report.hpp>

#include <capsim/interfaces/fluid.hpp>

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <thread>

namespace capsim::bench {

namespace {

// Median of a[r] / b[r] over the repetitions both have.
double median_ratio(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> q;
  for (std::size_t r = 0; r < std::min(a.size(), b.size()); ++r)
    if (b[r] > 0) q.push_back(a[r] / b[r]);
  return median(std::move(q));
}

// A JSON string literal.
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\')
      o += {'\\', c};
    else if (static_cast<unsigned char>(c) < 0x20)
      o += fmt::format("\\u{:04x}", int(c));
    else
      o += c;
  }
  return o + "\"";
}

// A finite number, or null.
std::string number(double v, bool present = true) {
  return present && std::isfinite(v) ? fmt::format("{:.6g}", v) : "null";
}

// A target: 1 met, 0 not met, -1 not checked (no case it names has a fluid reference).
int target_state(const BenchReport& r, const BenchTarget& t) {
  int state = -1;
  for (const BenchCase& c : r.cases)
    if (c.name == t.name && !c.fluid.empty()) {
      if (!(c.over_fluid() <= t.max)) return 0;
      state = 1;
    }
  return state;
}

} // namespace

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

std::optional<int> omp_num_threads_env() {
  const char* env = std::getenv("OMP_NUM_THREADS");
  if (!env || !*env) return std::nullopt;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (end == env || (*end != '\0' && *end != ',') || v < 1 || v > 1024) return std::nullopt;
  return int(v);
}

int pick_threads(int requested, int fallback) {
  if (requested > 0) return requested;
  if (const std::optional<int> env = omp_num_threads_env()) return *env;
  return std::max(1, fallback);
}

double time_fluid_steps(Fluid& fluid, std::int64_t& step, int threads, int steps) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) {
    const StepInfo info{step++, 1.0, threads};
    fluid.apply_boundaries(info, nullptr);
    fluid.collide_stream(info);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double BenchCase::over_fluid() const {
  return median_ratio(kernel, fluid);
}
double BenchCase::over_bound() const {
  return median_ratio(kernel, bound);
}

std::string BenchReport::bound_model() const {
  return fmt::format("in-place copy, {} doubles read + {} written per cell, one array, {} B/cell",
                     q, q, 16 * q);
}

double BenchReport::bound_bytes() const {
  return 16.0 * double(q) * double(nx) * double(ny) * double(nz);
}

bool BenchReport::targets_met() const {
  return std::none_of(targets.begin(), targets.end(),
                      [&](const BenchTarget& t) { return target_state(*this, t) == 0; });
}

void print_table(const BenchReport& r, std::ostream& out) {
  out << fmt::format("# capsim bench {}: {}; {} step(s) x {} repetition(s), medians over the "
                     "repetitions\n",
                     r.benchmark, r.kernel, r.steps, r.reps);
  out << "# fluid: "
      << (r.fluid.empty() ? std::string("not timed (no fluid module registered)") : r.fluid)
      << "\n";
  out << fmt::format("# bound: {}; lattice {}x{}x{}\n", r.bound_model(), r.nx, r.ny, r.nz);
  out << "# both references measured in the same process with the same threads, repetition by "
         "repetition with the kernel\n";
  for (const BenchNote& n : r.notes)
    out << "# " << n.key << ": " << n.value << "\n";
  out << "# x_fluid = kernel / fluid, x_bound = kernel / bound: medians of the per-repetition "
         "ratios\n";
  std::size_t w = 4;
  for (const BenchCase& c : r.cases)
    w = std::max(w, c.name.size());
  out << fmt::format("{:<{}} {:>7} {:>11} {:>10} {:>10} {:>8} {:>8}\n", "case", w, "threads",
                     "kernel_ms", "fluid_ms", "bound_ms", "x_fluid", "x_bound");
  for (const BenchCase& c : r.cases) {
    const bool f = !c.fluid.empty();
    out << fmt::format("{:<{}} {:>7} {:>11.4f} {:>10} {:>10.4f} {:>8} {:>8.3f}\n", c.name, w,
                       c.threads, c.kernel_ms(), f ? fmt::format("{:.4f}", c.fluid_ms()) : "-",
                       c.bound_ms(), f ? fmt::format("{:.3f}", c.over_fluid()) : "-",
                       c.over_bound());
  }
  for (const BenchTarget& t : r.targets) {
    const int state = target_state(r, t);
    out << fmt::format("# target: {} x_fluid <= {} at every thread count: {}\n", t.name, t.max,
                       state < 0 ? "not checked (no fluid reference)"
                       : state   ? "met"
                                 : "NOT met");
  }
}

void print_json(const BenchReport& r, std::ostream& out) {
  const std::optional<int> env = omp_num_threads_env();
  out << "{\"benchmark\": " << quoted(r.benchmark) << ", \"kernel\": " << quoted(r.kernel)
      << ", \"fluid_reference\": " << (r.fluid.empty() ? std::string("null") : quoted(r.fluid))
      << ", \"bound_reference\": " << quoted(r.bound_model())
      << fmt::format(", \"lattice\": [{}, {}, {}], \"bound_bytes_per_sweep\": {:.0f}", r.nx, r.ny,
                     r.nz, r.bound_bytes())
      << fmt::format(", \"steps\": {}, \"reps\": {}, \"statistic\": \"median\"", r.steps, r.reps)
      << fmt::format(", \"machine\": {{\"hardware_threads\": {}, \"omp_max_threads\": {}, "
                     "\"omp_num_threads_env\": {}, \"compiler\": {}}}",
                     std::thread::hardware_concurrency(), omp_get_max_threads(),
                     env ? std::to_string(*env) : std::string("null"),
#if defined(__clang__)
                     quoted(std::string("clang ") + __clang_version__)
#elif defined(__GNUC__)
                     quoted(std::string("g++ ") + __VERSION__)
#else
                     quoted("unknown")
#endif
                         )
      << ", \"setup\": {";
  for (std::size_t i = 0; i < r.notes.size(); ++i)
    out << (i ? ", " : "") << quoted(r.notes[i].key) << ": "
        << (r.notes[i].numeric ? r.notes[i].value : quoted(r.notes[i].value));
  out << "}, \"cases\": [";
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const BenchCase& c = r.cases[i];
    const bool f = !c.fluid.empty();
    const double bound_s = median(c.bound);
    out << (i ? ", " : "")
        << fmt::format("{{\"name\": {}, \"threads\": {}, \"kernel_ms\": {}, \"fluid_ms\": {}, "
                       "\"bound_ms\": {}, \"kernel_over_fluid\": {}, \"kernel_over_bound\": {}, "
                       "\"fluid_over_bound\": {}, \"bound_gb_per_s\": {}}}",
                       quoted(c.name), c.threads, number(c.kernel_ms()), number(c.fluid_ms(), f),
                       number(c.bound_ms()), number(c.over_fluid(), f), number(c.over_bound()),
                       number(median_ratio(c.fluid, c.bound), f),
                       number(r.bound_bytes() / bound_s * 1e-9, bound_s > 0));
  }
  out << "], \"targets\": [";
  bool first = true;
  for (const BenchTarget& t : r.targets)
    for (const BenchCase& c : r.cases)
      if (c.name == t.name) {
        const bool f = !c.fluid.empty();
        out << (first ? "" : ", ")
            << fmt::format("{{\"case\": {}, \"threads\": {}, \"max_kernel_over_fluid\": {}, "
                           "\"met\": {}}}",
                           quoted(c.name), c.threads, number(t.max),
                           f ? (c.over_fluid() <= t.max ? "true" : "false") : "null");
        first = false;
      }
  out << "]}\n";
}

} // namespace capsim::bench
