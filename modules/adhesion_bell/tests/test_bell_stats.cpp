// Statistics of the Bell bonds against exact results, and determinism.
//
// Setup: sets of independent (capsule node, substrate node) pairs, each held at a fixed
// distance r; pairs sit 10 dx apart, beyond r_cut, so they do not interact. Sources:
// validation guide sec. 4 (paper eqs. 4-6).
//  - A bond at fixed r survives each step with probability 1 - w_r, w_r = 1 - exp(-k_r dt):
//    its lifetime L (steps until it breaks, the breaking step included) is geometric,
//    P(L = n) = (1 - w)^(n-1) w, mean 1/w, variance (1 - w)/w^2. The model samples rupture
//    by the integrated hazard (threshold E ~ Exp(1), break when sum k_r dt >= E): the same
//    law, P(L > n) = exp(-n k_r dt) = (1 - w)^n, which these tests check as before.
//  - With rupture and formation, each pair is a two-state Markov chain; its stationary bound
//    fraction is pi = w_f/(w_f + w_r) (-> k_f/(k_f + k_r) = detailed balance, eq. 5, when
//    k dt << 1). The variance of the time- and pair-averaged occupancy over N pairs and T
//    steps is pi (1 - pi) (1 + lam) / ((1 - lam) N T), lam = 1 - w_f - w_r.
// Tolerance: 5 standard deviations of these known variances. The seeds are fixed and every
// draw is a pure function of (seed, stream, step, pair), so each test gives the same numbers
// on every machine and thread count: it cannot be flaky; a 5-sigma miss is a real bug (a
// wrong rate law, a biased or reused random number, a missed or doubled decision).
#include "point_body.hpp"
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/error.hpp>
#include <capsim/io/state.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

using namespace capsim;
using namespace capsim::adhesion;

namespace {

/// n independent pairs at distances rs[k % rs.size()] (pair k: capsule node k, substrate
/// node k, 10 dx from every other pair).
struct Pairs {
  PointBody a{"capsule"}, b{"substrate"};
  BellAdhesion bell;
  std::vector<double> r_of; // distance of pair k
  Pairs(const BellParams& p, std::uint64_t seed, std::size_t n, const std::vector<double>& rs)
      : bell(p, seed) {
    const auto side = static_cast<std::size_t>(std::ceil(std::sqrt(double(n))));
    for (std::size_t k = 0; k < n; ++k) {
      const double x = 10.0 * double(k % side), y = 10.0 * double(k / side);
      const double r = rs[k % rs.size()];
      b.add(x, y, 0.0);
      a.add(x, y, r);
      r_of.push_back(r);
    }
    bell.bind(a, b);
  }
  void step(std::int64_t s, int threads = 1) {
    a.nodes().clear_forces();
    b.nodes().clear_forces();
    const StepInfo info{s, 1.0, threads};
    bell.compute_forces(info);
    bell.apply_topology(info);
  }
};

} // namespace

TEST_CASE("lifetime of a bond at fixed extension is geometric with mean 1/w") {
  BellParams p{};
  p.k_on = 0;      // no re-formation: we watch each bond's first (and only) rupture
  p.k_off = 0.008; // k_r(r = 3) = k_off e^0.9 = 0.0197, w_r = 0.0195
  const double r = 3.0;
  const std::size_t n = 4096;
  Pairs s(p, 2024, n, {r});
  s.bell.form_all_bonds();
  REQUIRE(s.bell.bond_count() == n);
  const double w = s.bell.physics().w_rupture(r, 1.0);
  std::vector<RuptureEvent> ev;
  for (std::int64_t t = 0; t < 3000 && s.bell.bond_count() > 0; ++t)
    s.step(t);
  s.bell.drain_ruptures(ev);
  REQUIRE(ev.size() == n); // every bond broke, exactly once (survival (1-w)^3000 ~ 1e-26)
  double sum = 0, sum2 = 0;
  std::vector<int> survive_counts(3, 0);
  const int checkpoints[3] = {25, 51, 100};
  for (const auto& e : ev) {
    const double L = double(e.step + 1);
    sum += L;
    sum2 += L * L;
    for (int c = 0; c < 3; ++c)
      if (L > checkpoints[c]) ++survive_counts[std::size_t(c)];
    CHECK(e.length == Approx(r));
  }
  const double mean = sum / double(n);
  const double var = sum2 / double(n) - mean * mean;
  const double sigma_mean = std::sqrt((1 - w) / double(n)) / w;
  INFO("w = " << w << ", mean lifetime " << mean << " vs 1/w = " << 1 / w << " (sigma "
              << sigma_mean << "), variance " << var << " vs " << (1 - w) / (w * w));
  CHECK(std::abs(mean - 1 / w) < 5 * sigma_mean);
  // Variance: relative standard error of a geometric sample variance ~ sqrt(8/n) for small w
  // (kurtosis of the exponential distribution: 9).
  CHECK(std::abs(var / ((1 - w) / (w * w)) - 1) < 5 * std::sqrt(8.0 / double(n)));
  // Survival function at three times: binomial counts.
  for (int c = 0; c < 3; ++c) {
    const double sp = std::pow(1 - w, checkpoints[c]);
    const double got = survive_counts[std::size_t(c)] / double(n);
    INFO("S(" << checkpoints[c] << ") = " << got << " vs " << sp);
    CHECK(std::abs(got - sp) < 5 * std::sqrt(sp * (1 - sp) / double(n)));
  }
}

TEST_CASE("survival under a changing extension is the product of the per-step survivals") {
  // The integrated hazard must use each step's own k_r(r): bonds whose length alternates
  // between 2.0 and 3.5 every step survive n steps with probability prod (1 - w_r(r_t)).
  BellParams p{};
  p.k_on = 0;
  p.k_off = 0.004; // w_r(2.0) = 0.0040, w_r(3.5) = 0.0153
  const std::size_t n = 4096;
  Pairs s(p, 4242, n, {2.0});
  s.bell.form_all_bonds();
  REQUIRE(s.bell.bond_count() == n);
  const double rs[2] = {2.0, 3.5};
  const int checkpoints[3] = {20, 61, 150};
  double log_survival = 0;
  int c = 0;
  for (std::int64_t t = 0; t < 150; ++t) {
    const double r = rs[t % 2];
    for (std::size_t k = 0; k < n; ++k)
      s.a.set_position(k, s.b.nodes().x[k], s.b.nodes().y[k], r);
    s.step(t);
    log_survival += std::log1p(-s.bell.physics().w_rupture(r, 1.0));
    if (t + 1 == checkpoints[c]) {
      const double sp = std::exp(log_survival);
      const double got = double(s.bell.bond_count()) / double(n);
      INFO("S(" << checkpoints[c] << ") = " << got << " vs " << sp);
      CHECK(std::abs(got - sp) < 5 * std::sqrt(sp * (1 - sp) / double(n)));
      ++c;
    }
  }
  REQUIRE(c == 3);
}

TEST_CASE("bound fraction at fixed extension matches the stationary state (several r)") {
  BellParams p{};
  p.k_on = 0.02;
  p.k_off = 0.01;
  p.kappa_over_kT = 1.0;
  const std::vector<double> rs = {1.0, 2.0, 2.5, 3.0, 3.5};
  const std::size_t n = 4000; // 800 pairs per distance
  Pairs s(p, 77, n, rs);
  const BellBond& rates = s.bell.physics();
  double w_min = 1;
  for (double r : rs)
    w_min = std::min(w_min, rates.w_formation(r, 1) + rates.w_rupture(r, 1));
  const auto burn = static_cast<std::int64_t>(std::ceil(20.0 / w_min)); // start: all unbound
  const std::int64_t T = 4000;
  std::vector<double> occupied(rs.size(), 0.0);
  std::vector<char> bonded(n);
  for (std::int64_t t = 0; t < burn + T; ++t) {
    s.step(t);
    if (t < burn) continue;
    std::fill(bonded.begin(), bonded.end(), 0);
    for (std::int32_t i : s.bell.bond_nodes_a())
      bonded[std::size_t(i)] = 1;
    for (std::size_t k = 0; k < n; ++k)
      occupied[k % rs.size()] += bonded[k];
  }
  const double per = double(n / rs.size());
  for (std::size_t m = 0; m < rs.size(); ++m) {
    const double wf = rates.w_formation(rs[m], 1), wr = rates.w_rupture(rs[m], 1);
    const double pi = wf / (wf + wr);
    const double kf = std::exp(rates.log_formation(rs[m])), kr = std::exp(rates.log_rupture(rs[m]));
    const double lam = 1 - wf - wr;
    const double sigma = std::sqrt(pi * (1 - pi) * (1 + lam) / ((1 - lam) * per * double(T)));
    const double got = occupied[m] / (per * double(T));
    INFO("r = " << rs[m] << ": bound " << got << ", stationary w_f/(w_f+w_r) = " << pi
                << ", k_f/(k_f+k_r) = " << kf / (kf + kr) << ", sigma " << sigma);
    CHECK(std::abs(got - pi) < 5 * sigma);
  }
}

TEST_CASE("small k dt: bound fraction approaches detailed balance k_f/(k_f+k_r)") {
  // Rates 1e-3 (the paper's k_on): the per-step chain differs from the continuous-time
  // detailed balance by O(k dt) ~ 1e-4 in pi, far below 5 sigma here (~0.01), so the test
  // compares with k_f/(k_f+k_r) directly.
  BellParams p{};
  p.k_on = 2e-3;
  p.k_off = 1e-3;
  p.kappa_over_kT = 2.1;
  const std::vector<double> rs = {2.0, 3.0};
  const std::size_t n = 2000;
  Pairs s(p, 5, n, rs);
  s.bell.form_all_bonds();
  // Start every pair from the stationary law so no burn-in is needed (its own stream).
  const CounterRng init(5, streams::initial_conditions);
  std::vector<std::int32_t> sa, sb;
  const BellBond& rates = s.bell.physics();
  for (std::size_t k = 0; k < n; ++k) {
    const double kf = std::exp(rates.log_formation(s.r_of[k])),
                 kr = std::exp(rates.log_rupture(s.r_of[k]));
    if (init.uniform(0, k) < kf / (kf + kr)) {
      sa.push_back(std::int32_t(k));
      sb.push_back(std::int32_t(k));
    }
  }
  s.bell.set_bonds(sa, sb);
  const std::int64_t T = 20000;
  std::vector<double> occupied(rs.size(), 0.0);
  std::vector<char> bonded(n);
  for (std::int64_t t = 0; t < T; ++t) {
    s.step(t);
    std::fill(bonded.begin(), bonded.end(), 0);
    for (std::int32_t i : s.bell.bond_nodes_a())
      bonded[std::size_t(i)] = 1;
    for (std::size_t k = 0; k < n; ++k)
      occupied[k % rs.size()] += bonded[k];
  }
  const double per = double(n / rs.size());
  for (std::size_t m = 0; m < rs.size(); ++m) {
    const double kf = std::exp(rates.log_formation(rs[m])), kr = std::exp(rates.log_rupture(rs[m]));
    const double pi = kf / (kf + kr);
    const double wf = rates.w_formation(rs[m], 1), wr = rates.w_rupture(rs[m], 1);
    const double lam = 1 - wf - wr;
    const double sigma = std::sqrt(pi * (1 - pi) * (1 + lam) / ((1 - lam) * per * double(T)));
    const double got = occupied[m] / (per * double(T));
    INFO("r = " << rs[m] << ": bound " << got << " vs k_f/(k_f+k_r) = " << pi << " (sigma " << sigma
                << ", chain value " << wf / (wf + wr) << ")");
    CHECK(std::abs(got - pi) < 5 * sigma);
  }
}

TEST_CASE("large k dt: the bound fraction follows eq. 6, not the continuous limit") {
  // k_on = 2, k_off = 1: w_f = 0.86, w_r = 0.63 at l_eq, so w_f/(w_f+w_r) = 0.578 while
  // k_f/(k_f+k_r) = 0.667. A test that can tell the two apart (difference >> 5 sigma).
  BellParams p{};
  p.k_on = 2.0;
  p.k_off = 1.0;
  const std::size_t n = 2000;
  Pairs s(p, 9, n, {p.l_eq});
  const std::int64_t T = 500;
  double occ = 0;
  for (std::int64_t t = 0; t < 20 + T; ++t) {
    s.step(t);
    if (t >= 20) occ += double(s.bell.bond_count());
  }
  const double got = occ / (double(n) * double(T));
  const double wf = s.bell.physics().w_formation(p.l_eq, 1),
               wr = s.bell.physics().w_rupture(p.l_eq, 1);
  const double pi = wf / (wf + wr), lam = 1 - wf - wr;
  const double sigma = std::sqrt(pi * (1 - pi) * (1 + lam) / ((1 - lam) * double(n) * double(T)));
  CHECK(std::abs(got - pi) < 5 * sigma);
  CHECK(std::abs(got - 2.0 / 3.0) > 20 * sigma);
}

TEST_CASE("formation only within r_cut, k dt >> 1 and k dt ~ 1e-12") {
  BellParams p{};
  p.k_on = 1e6; // w_f = 1 wherever a pair may bind
  const double rc = p.r_cut();
  const std::size_t n = 600;
  Pairs s(p, 3, n, {rc * (1 - 1e-9), rc, rc * (1 + 1e-9), 1.0, 5.0, 2.0});
  s.step(0);
  std::vector<char> bonded(n, 0);
  for (std::int32_t i : s.bell.bond_nodes_a())
    bonded[std::size_t(i)] = 1;
  for (std::size_t k = 0; k < n; ++k) {
    INFO("pair " << k << " at r = " << s.r_of[k]);
    CHECK(bool(bonded[k]) == (s.r_of[k] < rc)); // every pair inside forms in one step
  }
  for (std::int64_t t = 1; t < 200; ++t)
    s.step(t);
  for (std::int32_t i : s.bell.bond_nodes_a())
    CHECK(s.r_of[std::size_t(i)] < rc);

  // k_off dt >> 1: every bond breaks in its first step.
  BellParams fast{};
  fast.k_on = 0;
  fast.k_off = 1e8;
  Pairs f(fast, 3, 500, {1.0, 2.0, 3.9});
  f.bell.form_all_bonds();
  REQUIRE(f.bell.bond_count() == 500);
  f.step(0);
  CHECK(f.bell.bond_count() == 0);
  CHECK(f.bell.broken_last_step() == 500);

  // k dt ~ 1e-12: 4096 bonds over 1000 steps expect 4e-9 ruptures/formations in all.
  BellParams slow{};
  slow.k_on = 1e-12;
  slow.k_off = 1e-12;
  Pairs w(slow, 3, 4096, {2.0, 3.0});
  w.bell.form_all_bonds();
  const std::size_t half = 2048;
  // Keep half bonded, half free, so both kinds of decision are exercised.
  std::vector<std::int32_t> ia, ib;
  for (std::size_t k = 0; k < half; ++k) {
    ia.push_back(std::int32_t(k));
    ib.push_back(std::int32_t(k));
  }
  w.bell.set_bonds(ia, ib);
  for (std::int64_t t = 0; t < 1000; ++t)
    w.step(t);
  CHECK(w.bell.formed_total() == 0);
  CHECK(w.bell.broken_total() == 0);
  CHECK(w.bell.bond_count() == half);
}

TEST_CASE("kappa/kT very large or very small: sane bond counts, no NaN") {
  for (double q : {1e-12, 1e12}) {
    BellParams p{};
    p.kappa_over_kT = q;
    p.k_on = 0.5;
    p.k_off = 0.01;
    const std::size_t n = 400;
    Pairs s(p, 11, n, {p.l_eq, 3.0});
    for (std::int64_t t = 0; t < 100; ++t)
      s.step(t);
    std::vector<char> bonded(n, 0);
    for (std::int32_t i : s.bell.bond_nodes_a())
      bonded[std::size_t(i)] = 1;
    std::size_t at_leq = 0, at_3 = 0;
    for (std::size_t k = 0; k < n; ++k)
      (k % 2 == 0 ? at_leq : at_3) += bonded[k];
    INFO("kappa/kT = " << q << ": bonded at l_eq " << at_leq << ", at r = 3: " << at_3);
    CHECK(at_leq > 150); // w_f = 0.39/step at l_eq either way: nearly all bound
    if (q > 1)
      CHECK(at_3 == 0); // exp(-q/2) = 0: never forms away from l_eq
    else
      CHECK(at_3 > 150); // quadratic term negligible: k_f = k_on e^0.9
    for (std::size_t i = 0; i < n; ++i)
      CHECK(std::isfinite(s.a.nodes().fz[i]));
    CHECK(std::isfinite(s.bell.energy()));
  }
}

namespace {
/// A jittered dense patch over a grid: many overlapping candidate pairs, mobile bodies, so
/// any thread-count dependence of forces would feed back into positions and decisions.
struct Patch {
  PointBody a{"capsule"}, b{"substrate"};
  BellAdhesion bell;
  /// subset: 0 every substrate node adhesive; 1 a contiguous range not starting at 0; 2 a
  /// scattered subset. preload: forces already on the nodes when the adhesion adds its own.
  bool preload = false;
  explicit Patch(const BellParams& p, std::uint64_t seed = 31337, int subset = 0) : bell(p, seed) {
    const CounterRng j(99, streams::user);
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x)
        b.add(x, y, 0.0);
    std::uint64_t k = 0;
    for (int y = 0; y < 11; ++y)
      for (int x = 0; x < 11; ++x, ++k)
        a.add(6.0 + 1.1 * x + 0.3 * j.uniform(0, k), 6.0 + 1.1 * y + 0.3 * j.uniform(1, k),
              1.6 + 1.2 * j.uniform(2, k));
    a.mobile = true;
    b.mobile = true;
    std::vector<std::int32_t> ids;
    for (std::int32_t i = 0; i < std::int32_t(b.nodes().size()); ++i)
      if (subset == 0 || (subset == 1 && i >= 30 && i < 540) || (subset == 2 && i % 7 != 3))
        ids.push_back(i);
    b.set_adhesive(ids);
    bell.bind(a, b);
  }
  void step(std::int64_t s, int threads) {
    a.nodes().clear_forces();
    b.nodes().clear_forces();
    if (preload)
      for (std::size_t i = 0; i < b.nodes().size(); ++i) {
        b.nodes().fx[i] = 1e-6 * std::sin(0.37 * double(i) + double(s));
        b.nodes().fz[i] = 1e-6 * std::cos(0.21 * double(i) - double(s));
      }
    const StepInfo info{s, 1.0, threads};
    bell.compute_forces(info);
    bell.apply_topology(info);
    a.advance(info);
    b.advance(info);
  }
};

struct History {
  std::vector<std::int32_t> bonds;
  std::vector<double> forces, positions;
  std::vector<double> energy;
  std::vector<RuptureEvent> ruptures;
};

void record(Patch& s, History& h) {
  h.bonds.insert(h.bonds.end(), s.bell.bond_nodes_a().begin(), s.bell.bond_nodes_a().end());
  h.bonds.insert(h.bonds.end(), s.bell.bond_nodes_b().begin(), s.bell.bond_nodes_b().end());
  h.bonds.push_back(-1);
  for (const auto* n : {&s.a.nodes(), &s.b.nodes()}) {
    h.forces.insert(h.forces.end(), n->fx.begin(), n->fx.end());
    h.forces.insert(h.forces.end(), n->fz.begin(), n->fz.end());
    h.positions.insert(h.positions.end(), n->z.begin(), n->z.end());
  }
  h.energy.push_back(s.bell.energy());
  s.bell.drain_ruptures(h.ruptures);
}

bool same_bits(const std::vector<double>& x, const std::vector<double>& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
}
bool same_events(const std::vector<RuptureEvent>& x, const std::vector<RuptureEvent>& y) {
  if (x.size() != y.size()) return false;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (x[k].step != y[k].step || x[k].a_node != y[k].a_node || x[k].b_node != y[k].b_node ||
        std::memcmp(&x[k].dx, &y[k].dx, sizeof(double)) != 0 ||
        std::memcmp(&x[k].length, &y[k].length, sizeof(double)) != 0)
      return false;
  return true;
}

/// The two histories are the same bit for bit: bonds, forces, positions and rupture events.
void check_same(const History& x, const History& y) {
  CHECK(x.bonds == y.bonds);
  CHECK(same_bits(x.forces, y.forces));
  CHECK(same_bits(x.positions, y.positions));
  CHECK(same_events(x.ruptures, y.ruptures));
}

BellParams busy_params() {
  BellParams p{};
  p.k_on = 0.05; // many events per step
  p.k_off = 0.02;
  p.kappa = 3e-5; // forces large enough to move the nodes visibly over the run
  return p;
}
} // namespace

TEST_CASE("1 and 2 OpenMP threads give an identical bond history") {
  const BellParams p = busy_params();
  History h1, h2;
  Patch s1(p), s2(p);
  for (std::int64_t t = 0; t < 300; ++t) {
    s1.step(t, 1);
    record(s1, h1);
    s2.step(t, 2);
    record(s2, h2);
  }
  CHECK(s1.bell.formed_total() > 1000); // the test exercises many decisions
  CHECK(s1.bell.broken_total() > 1000);
  check_same(h1, h2);
  CHECK(same_bits(h1.energy, h2.energy));
  // And the seed matters (the comparison is not vacuous).
  Patch other(p, 4);
  History h3;
  for (std::int64_t t = 0; t < 300; ++t) {
    other.step(t, 2);
    record(other, h3);
  }
  CHECK(h3.bonds != h1.bonds);
}

TEST_CASE("1 and 2 threads: identical with substrate subsets and forces already present") {
  // One thread adds the substrate forces through its own copy of the accumulators (and
  // transposes a contiguous id range 4 nodes at a time); threads add them in a serial pass.
  const BellParams p = busy_params();
  for (int subset : {1, 2}) {
    History h1, h2;
    Patch s1(p, 31337, subset), s2(p, 31337, subset);
    s1.preload = s2.preload = true;
    for (std::int64_t t = 0; t < 150; ++t) {
      s1.step(t, 1);
      record(s1, h1);
      s2.step(t, 2);
      record(s2, h2);
    }
    CHECK(s1.bell.formed_total() > 300);
    CHECK(s1.bell.broken_total() > 300);
    check_same(h1, h2);
  }
}

TEST_CASE("a restart from saved bonds and node state continues bit for bit") {
  const BellParams p = busy_params();
  Patch full(p);
  History ref;
  for (std::int64_t t = 0; t < 200; ++t) {
    full.step(t, 2);
    if (t >= 100) record(full, ref);
    if (t == 99) { // events before the restart point are not compared
      full.bell.drain_ruptures(ref.ruptures);
      ref.ruptures.clear();
    }
  }
  // Run to step 100, "checkpoint" (node state + bond list + remaining hazards), restore into
  // fresh objects.
  Patch first(p);
  for (std::int64_t t = 0; t < 100; ++t)
    first.step(t, 1);
  Patch second(p);
  second.a.nodes() = first.a.nodes();
  second.b.nodes() = first.b.nodes();
  const std::vector<std::int32_t> ba(first.bell.bond_nodes_a().begin(),
                                     first.bell.bond_nodes_a().end());
  const std::vector<std::int32_t> bb(first.bell.bond_nodes_b().begin(),
                                     first.bell.bond_nodes_b().end());
  const std::vector<double> bh(first.bell.bond_hazard_left().begin(),
                               first.bell.bond_hazard_left().end());
  second.bell.set_bonds(ba, bb, bh);
  History cont;
  for (std::int64_t t = 100; t < 200; ++t) {
    second.step(t, 2);
    record(second, cont);
  }
  check_same(cont, ref);
}

TEST_CASE("rupture events are relative to the contact centre and buffered with a cap") {
  BellParams p{};
  p.k_on = 0;
  p.k_off = 1e8; // all break at once
  p.rupture_buffer = 3;
  PointBody a("capsule"), b("substrate");
  // Four bonds around (5, 7): midpoints at (5 +- 1, 7) and (5, 7 +- 2).
  const double pts[4][2] = {{4, 7}, {6, 7}, {5, 5}, {5, 9}};
  for (const auto& q : pts) {
    a.add(q[0], q[1], 2.0);
    b.add(q[0], q[1], 0.0);
  }
  BellAdhesion bell(p, 1);
  bell.bind(a, b);
  std::vector<std::int32_t> ids = {0, 1, 2, 3};
  bell.set_bonds(ids, ids);
  const StepInfo info{17, 1.0, 1};
  bell.compute_forces(info);
  CHECK(bell.buffered_ruptures() == 0); // decided, not yet committed
  bell.apply_topology(info);
  std::vector<RuptureEvent> ev;
  bell.drain_ruptures(ev);
  REQUIRE(ev.size() == 3); // capacity 3: the fourth was dropped and counted
  Observables obs;
  bell.observe(obs);
  const auto& names = obs.names();
  CHECK(obs.values()[std::size_t(std::find(names.begin(), names.end(), "ruptures_dropped") -
                                 names.begin())] == 1.0);
  CHECK(obs.values()[std::size_t(std::find(names.begin(), names.end(), "bonds_broken") -
                                 names.begin())] == 4.0);
  Observables again; // "since the previous observe()": nothing new
  bell.observe(again);
  CHECK(again.values()[std::size_t(std::find(names.begin(), names.end(), "bonds_broken") -
                                   names.begin())] == 0.0);
  for (const auto& e : ev) {
    CHECK(e.step == 17);
    CHECK(e.length == Approx(2.0));
    CHECK(e.r == Approx(std::hypot(e.dx, e.dy)));
    const double ex = a.nodes().x[std::size_t(e.a_node)] - 5.0;
    const double ey = a.nodes().y[std::size_t(e.a_node)] - 7.0;
    CHECK(e.dx == Approx(ex).margin(1e-12));
    CHECK(e.dy == Approx(ey).margin(1e-12));
  }
  bell.drain_ruptures(ev);
  CHECK(ev.size() == 3);
}

// --- model options (bond_reference, max_bonds_per_node, neighbour_interval, decision_interval)

namespace {
/// Moves every node of the patch along a fixed path (the same for every model instance), so
/// that two instances see exactly the same positions whatever their forces.
void prescribed_motion(Patch& s, std::int64_t t) {
  for (std::size_t i = 0; i < s.a.nodes().size(); ++i) {
    const double ph = 0.05 * double(t) + 0.7 * double(i);
    s.a.nodes().x[i] += 0.03 * std::cos(ph);
    s.a.nodes().z[i] += 0.04 * std::sin(ph);
  }
}
/// The bonded pairs, sorted (the scalar step keeps a node's bonds in another order).
std::vector<std::int64_t> bond_list(const BellAdhesion& b) {
  std::vector<std::int64_t> v;
  for (std::size_t k = 0; k < b.bond_count(); ++k)
    v.push_back(std::int64_t(b.bond_nodes_a()[k]) << 32 | b.bond_nodes_b()[k]);
  std::sort(v.begin(), v.end());
  return v;
}
} // namespace

TEST_CASE("options at neutral values: the scalar step gives the vectorised step's bonds") {
  // max_bonds_per_node larger than any node can reach, or a candidate-pair list with a skin
  // large enough that no pair is missed (nodes move 0.05 dx a step, skin 1 dx, searched every
  // 7 steps): the same decisions as the default step, pair by pair and step by step; forces
  // to round-off (the scalar step sums in another order).
  BellParams loose = busy_params();
  loose.max_bonds_per_node = 1000000;
  BellParams listed = busy_params();
  listed.neighbour_interval = 7;
  listed.neighbour_skin = 1.0;
  for (const BellParams& q : {loose, listed}) {
    Patch ref(busy_params()), opt(q);
    for (Patch* s : {&ref, &opt})
      s->a.mobile = s->b.mobile = false;
    for (std::int64_t t = 0; t < 200; ++t) {
      prescribed_motion(ref, t);
      prescribed_motion(opt, t);
      ref.step(t, 1);
      opt.step(t, 2);
      INFO("step " << t);
      REQUIRE(bond_list(ref.bell) == bond_list(opt.bell));
      REQUIRE(ref.bell.pairs_in_range() == opt.bell.pairs_in_range());
      for (std::size_t i = 0; i < ref.a.nodes().size(); ++i)
        REQUIRE(opt.a.nodes().fz[i] == Approx(ref.a.nodes().fz[i]).margin(1e-14));
      REQUIRE(opt.bell.energy() == Approx(ref.bell.energy()).epsilon(1e-12));
    }
    CHECK(ref.bell.formed_total() > 1000);
    CHECK(ref.bell.broken_total() > 1000);
  }
}

TEST_CASE("decision_interval: decision probabilities over N steps are 1 - exp(-k N dt)") {
  // Formation: 4096 free pairs at r = 2.5, N = 10, k_f N dt = 0.5; the fraction bonded at the
  // first decision (step 0) is binomial with w = 1 - e^-0.5. Rupture (k_on = 0): 4096 bonds
  // at r = 3 set before step 1, k_r dt = 0.004; the survivors after the decision at step
  // 10 m are binomial with S = exp(-10 m k_r dt), and nothing breaks in between. Tolerance
  // 5 sigma (a two-sided miss probability of 6e-7 per check; the seeds are fixed).
  const std::size_t n = 4096;
  {
    BellParams p{};
    p.decision_interval = 10;
    p.k_off = 0;
    const BellBond law(p);
    p.k_on = 0.05 / law.k_f(2.5) * p.k_on; // k_f(2.5) N dt = 0.5
    Pairs s(p, 11, n, {2.5});
    s.step(0);
    const double w = 1 - std::exp(-0.5);
    CHECK(s.bell.physics().k_f(2.5) * 10 == Approx(0.5).epsilon(1e-12));
    const double got = double(s.bell.bond_count()) / double(n);
    INFO("bonded fraction " << got << " vs " << w);
    CHECK(std::abs(got - w) < 5 * std::sqrt(w * (1 - w) / double(n)));
  }
  {
    BellParams p{};
    p.decision_interval = 10;
    p.k_on = 0;
    p.k_off = 0.004 / std::exp(0.9); // k_r(3) dt = 0.004
    Pairs s(p, 12, n, {3.0});
    s.bell.form_all_bonds();
    for (int m = 1; m <= 5; ++m) {
      for (std::int64_t t = 10 * (m - 1) + 1; t < 10 * m; ++t) {
        s.step(t);
        CHECK(s.bell.broken_last_step() == 0);
      }
      s.step(10 * m);
      const double sp = std::exp(-0.004 * 10 * m);
      const double got = double(s.bell.bond_count()) / double(n);
      INFO("decision " << m << ": surviving " << got << " vs " << sp);
      CHECK(std::abs(got - sp) < 5 * std::sqrt(sp * (1 - sp) / double(n)));
    }
  }
}

TEST_CASE("options: 1 and 2 threads identical, no node above max_bonds_per_node") {
  BellParams p = busy_params();
  p.bond_reference = BondReference::tether;
  p.max_bonds_per_node = 2;
  p.neighbour_interval = 5;
  p.neighbour_skin = 0.5;
  p.decision_interval = 3;
  History h1, h2;
  Patch s1(p), s2(p);
  std::int64_t full = 0; // steps x nodes at the limit: the limit is reached
  for (std::int64_t t = 0; t < 300; ++t) {
    s1.step(t, 1);
    record(s1, h1);
    s2.step(t, 2);
    record(s2, h2);
    std::vector<int> na(s1.a.nodes().size(), 0), nb(s1.b.nodes().size(), 0);
    for (std::int32_t i : s1.bell.bond_nodes_a())
      ++na[std::size_t(i)];
    for (std::int32_t j : s1.bell.bond_nodes_b())
      ++nb[std::size_t(j)];
    REQUIRE(*std::max_element(na.begin(), na.end()) <= 2);
    REQUIRE(*std::max_element(nb.begin(), nb.end()) <= 2);
    full += std::count(na.begin(), na.end(), 2) + std::count(nb.begin(), nb.end(), 2);
  }
  CHECK(full > 1000);
  CHECK(s1.bell.formed_total() > 300);
  CHECK(s1.bell.broken_total() > 300);
  check_same(h1, h2);
  CHECK(same_bits(h1.energy, h2.energy));
}

TEST_CASE("options: a restart through save_state/load_state continues bit for bit") {
  BellParams p = busy_params();
  p.bond_reference = BondReference::tether;
  p.max_bonds_per_node = 3;
  p.neighbour_interval = 50; // frozen list (no skin): the list is state that changes results
  p.decision_interval = 4;
  Patch full(p), first(p), second(p);
  History ref, cont;
  for (std::int64_t t = 0; t < 200; ++t) {
    prescribed_motion(full, t); // (pairs cross r_cut while the list is frozen)
    full.step(t, 2);
    if (t >= 137) record(full, ref);
    if (t == 136) full.bell.drain_ruptures(ref.ruptures), ref.ruptures.clear();
  }
  for (std::int64_t t = 0; t < 137; ++t) { // 137: between two searches and two decisions
    prescribed_motion(first, t);
    first.step(t, 1);
  }
  StateWriter w;
  first.bell.save_state(w);
  second.a.nodes() = first.a.nodes();
  second.b.nodes() = first.b.nodes();
  StateReader r(w.bytes(), "test");
  second.bell.load_state(r);
  CHECK(r.at_end());
  second.bell.drain_ruptures(cont.ruptures);
  cont.ruptures.clear();
  for (std::int64_t t = 137; t < 200; ++t) {
    prescribed_motion(second, t);
    second.step(t, 2);
    record(second, cont);
  }
  check_same(cont, ref);
}
