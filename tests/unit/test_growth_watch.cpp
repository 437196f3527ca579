#include <capsim/core/growth_watch.hpp>
#include <capsim/core/rng.hpp>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

using namespace capsim;

namespace {
constexpr double kPi = 3.14159265358979323846;
/// Feeds `steps` samples of f(n) (n = 0, 1, ...); the sample at which the watch fires, or -1.
template <class F>
std::int64_t first_fire(GrowthWatch& w, std::int64_t steps, F f) {
  for (std::int64_t n = 0; n < steps; ++n)
    if (w.add(f(n))) return n;
  return -1;
}
} // namespace

TEST_CASE("growth watch: a growing oscillation fires after ln(rise)/rate steps, at its rate",
          "[growth_watch]") {
  // Energy growth rate r (amplitude e^(r n / 2)), period 37 steps, on a drift 1e6 times larger
  // than the oscillation. Windows of 512: the run starts with the second window (the first has
  // no window before it), so it fires at the first window end after ln(100)/r samples of run.
  for (const double r : {1e-3, 3e-3, 1e-2}) {
    GrowthWatch w(512, 100.0);
    const std::int64_t n = first_fire(w, 200000, [&](std::int64_t i) {
      const double t = double(i);
      return 1e-3 * t / 1000.0 + 1e-15 * std::exp(0.5 * r * t) * std::sin(2 * kPi * t / 37.0);
    });
    const double run = std::max(std::ceil(std::log(100.0) / (r * 512.0)), 4.0) * 512.0;
    INFO("rate " << r << ": fired at " << n << ", expected about " << 512 + run);
    CHECK(n > 0);
    CHECK(double(n) <= 512 + run + 512 + 2);
    CHECK(double(n) >= 512 + run - 2);
    CHECK(w.growth_rate() == Approx(r).epsilon(0.02));
    CHECK(w.run_windows() >= 4);
    CHECK(w.run_rise() >= 100.0);
  }
}

TEST_CASE("growth watch: decaying ringing, repeated events, noise and drifts never fire",
          "[growth_watch]") {
  GrowthWatch ring(512, 100.0);
  // an event every 3,000 steps that rings down at 2e-3/step, each 10 times larger than the last
  CHECK(first_fire(ring, 30000, [](std::int64_t i) {
          const double k = double(i / 3000), t = double(i % 3000);
          return std::pow(10.0, k) * 1e-12 * std::exp(-1e-3 * t) * std::sin(2 * kPi * t / 41.0);
        }) == -1);
  // white noise (counter-based uniform draws), 2e6 samples
  const CounterRng rng(7, 0);
  GrowthWatch noise(512, 100.0);
  CHECK(first_fire(noise, 2000000, [&](std::int64_t i) {
          return 1e-9 * (rng.uniform(std::uint64_t(i), 0) - 0.5);
        }) == -1);
  // a smooth drift of any speed: quadratic and exponential settling
  GrowthWatch q(512, 100.0), e(512, 100.0);
  CHECK(first_fire(q, 100000, [](std::int64_t i) { return 1e-9 * double(i) * double(i); }) == -1);
  CHECK(first_fire(e, 100000, [](std::int64_t i) { return std::exp(-double(i) / 3000.0); }) == -1);
  // a signal that is exactly still: no window has energy, nothing fires
  GrowthWatch still(64, 100.0);
  CHECK(first_fire(still, 10000, [](std::int64_t) { return 0.25; }) == -1);
  CHECK(still.energy() == 0.0);
}

TEST_CASE("growth watch: a kick on a noisy floor does not fire, steady growth of the same "
          "size does",
          "[growth_watch]") {
  // A noise floor (second-difference energy 5e-27) and, at step 5000, a ringing (starting at
  // 7 times that) that jumps by 1e6 in energy
  // within 300 steps and then rings down at 1e-3/step: whatever the noise did before, the run
  // has the kick's one or two window factors and nothing else. The same 1e6 gained over 3,000
  // steps of steady growth fires.
  const CounterRng rng(3, 0);
  auto signal = [&](double ramp, double decay) {
    return [&rng, ramp, decay](std::int64_t i) {
      const double t = double(i) - 5000.0;
      const double noise = 1e-13 * (rng.uniform(std::uint64_t(i), 0) - 0.5);
      double amp = 0;
      if (t > 0) {
        const double r = std::log(1e6) / ramp; // energy rate while it rises
        amp = t < ramp ? std::exp(0.5 * r * t) : 1e3 * std::exp(-0.5 * decay * (t - ramp));
      }
      return noise + 1e-11 * amp * std::sin(2 * kPi * t / 37.0);
    };
  };
  for (int seed_shift = 0; seed_shift < 8; ++seed_shift) {
    GrowthWatch kick(512, 100.0);
    // shift the kick against the window boundaries
    auto f = signal(300.0, 1e-3);
    CHECK(first_fire(kick, 20000, [&](std::int64_t i) { return f(i - 64 * seed_shift); }) == -1);
  }
  GrowthWatch steady(512, 100.0);
  const std::int64_t n = first_fire(steady, 20000, signal(3000.0, 1e-3));
  CHECK(n > 5000);
  CHECK(n < 8100);
}

TEST_CASE("growth watch: a rise by uneven factors does not fire, the same rise at a steady "
          "rate does",
          "[growth_watch]") {
  // Window energies that rise in every window, by the uneven factors of a capsule sinking into
  // its bonds (the s = 5 demo run of docs/modules/coupling_bounce_back.md: 3.5, 2.1, 1.3, 4.0,
  // 5.7, then 1.6, 9, 1.2, 3), 1.6e5 in all; and the same total at one factor per window.
  auto feed = [](const std::vector<double>& factors) {
    std::vector<double> amp{1.0};
    for (double g : factors)
      amp.push_back(amp.back() * std::sqrt(g));
    // the signal is the double sum of a_n = amp_j sin(2 pi n / 37), so that the watch's second
    // difference is exactly a_n and window j (samples 2 + 512 j ... 513 + 512 j) has energy
    // amp_j^2 / 2
    GrowthWatch w(512, 100.0);
    double d = 0, s = 0;
    return first_fire(w, std::int64_t(512 * amp.size() + 2), [&](std::int64_t i) {
      if (i < 2) return 0.0;
      const std::size_t j = std::size_t(i - 2) / 512;
      d += 1e-10 * amp[j] * std::sin(2 * kPi * double(i) / 37.0);
      s += d;
      return s;
    });
  };
  const std::vector<double> uneven{3.47, 2.1, 1.33, 4.03, 5.7, 1.6, 9.0, 1.2, 3.0};
  double total = 1;
  for (double g : uneven)
    total *= g;
  const std::vector<double> steady(uneven.size(), std::pow(total, 1.0 / double(uneven.size())));
  CHECK(feed(uneven) == -1);
  CHECK(feed(steady) > 0);
}

TEST_CASE("growth watch: state() and set_state() continue the same sequence", "[growth_watch]") {
  auto f = [](std::int64_t i) {
    const double t = double(i);
    return 1e-14 * std::exp(1e-3 * t) * std::cos(2 * kPi * t / 29.0) + 1e-6 * t;
  };
  GrowthWatch a(300, 50.0), b(300, 50.0);
  for (std::int64_t i = 0; i < 1777; ++i)
    a.add(f(i));
  b.set_state(a.state());
  for (std::int64_t i = 1777; i < 20000; ++i) {
    const bool fa = a.add(f(i)), fb = b.add(f(i));
    REQUIRE(fa == fb);
    REQUIRE(a.energy() == b.energy());
    if (fa) break;
  }
  CHECK(a.fired());
  CHECK(a.run_rise() == b.run_rise());
}
