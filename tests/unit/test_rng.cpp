#include <capsim/core/rng.hpp>

#include <catch2/catch.hpp>
#include <cmath>
#include <omp.h>
#include <vector>

using namespace capsim;

TEST_CASE("counter-based draws depend only on (seed, stream, step, entity)", "[rng]") {
  const CounterRng a(42, streams::bond_rupture), b(42, streams::bond_rupture);
  CHECK(a.uniform(7, 123) == b.uniform(7, 123));
  CHECK(a.uniform(7, 123) != a.uniform(8, 123));
  CHECK(a.uniform(7, 123) != a.uniform(7, 124));
  CHECK(a.uniform(7, 123) != CounterRng(43, streams::bond_rupture).uniform(7, 123));
  CHECK(a.uniform(7, 123) != CounterRng(42, streams::bond_formation).uniform(7, 123));
}

TEST_CASE("draws are identical for any thread count", "[rng]") {
  const CounterRng r(5, streams::bond_formation);
  const int n = 100000;
  std::vector<double> one(n), two(n);
  omp_set_num_threads(1);
#pragma omp parallel for
  for (int i = 0; i < n; ++i)
    one[std::size_t(i)] = r.uniform(3, std::uint64_t(i));
  omp_set_num_threads(2);
#pragma omp parallel for
  for (int i = 0; i < n; ++i)
    two[std::size_t(i)] = r.uniform(3, std::uint64_t(i));
  CHECK(one == two);
}

TEST_CASE("uniform draws lie in (0,1) with the right mean and variance", "[rng]") {
  // 1e6 draws: the mean has sigma = sqrt(1/12/1e6) = 2.9e-4; a 5-sigma bound never trips for
  // this fixed seed, and would for a biased generator.
  const CounterRng r(1, streams::user);
  const int n = 1000000;
  double s = 0, s2 = 0, lo = 1, hi = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform(0, std::uint64_t(i));
    s += u;
    s2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  CHECK(lo > 0.0);
  CHECK(hi < 1.0);
  CHECK(std::fabs(mean - 0.5) < 5 * std::sqrt(1.0 / 12 / n));
  CHECK(std::fabs(var - 1.0 / 12) < 5 * std::sqrt(1.0 / 180 / n));
}
