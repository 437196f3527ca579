// Unit tests of the Bell adhesion model: per-step probabilities (eq. 6) in every regime, the
// rate laws (eqs. 4-5), the pair search, forces of single pairs, parameters, registration.
// Deterministic (no random sampling): exact or round-off tolerances only.
#include "point_body.hpp"
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <sstream>
#include <utility>

using namespace capsim;
using namespace capsim::adhesion;

namespace {
bool in_unit(double w) {
  return std::isfinite(w) && w >= 0.0 && w <= 1.0;
}

// Deterministic pseudo-random coordinates (no dependence on <random> implementations).
double hash01(std::uint64_t k) {
  const CounterRng rng(12345, streams::user);
  return rng.uniform(0, k);
}
} // namespace

TEST_CASE("step_probability is accurate for tiny, moderate and huge k dt") {
  // Tiny: w = k dt - (k dt)^2/2 + ...; 1 - exp(-x) in double would lose all digits.
  for (double kdt : {1e-300, 1e-100, 1e-12, 1e-8}) {
    const double w = step_probability(std::log(kdt));
    CHECK(w == Approx(kdt - 0.5 * kdt * kdt).epsilon(1e-13));
  }
  CHECK((1.0 - std::exp(-1e-17)) == 0.0); // why expm1 is needed
  CHECK(step_probability(std::log(1e-17)) == Approx(1e-17).epsilon(1e-13));
  // Moderate.
  CHECK(step_probability(0.0) == Approx(1.0 - std::exp(-1.0)).epsilon(1e-15));
  CHECK(step_probability(std::log(3.0)) == Approx(1.0 - std::exp(-3.0)).epsilon(1e-15));
  // Huge: exactly 1, no overflow (exp(1000) would be inf).
  for (double x : {39.0, 40.0, 700.0, 1e3, 1e300, std::numeric_limits<double>::infinity()})
    CHECK(step_probability(x) == 1.0);
  // Zero rate and NaN.
  CHECK(step_probability(-std::numeric_limits<double>::infinity()) == 0.0);
  CHECK(step_probability(-1e300) == 0.0);
  CHECK(step_probability(std::numeric_limits<double>::quiet_NaN()) == 0.0);
  // Monotone.
  double prev = 0;
  for (double x = -50; x < 50; x += 0.25) {
    const double w = step_probability(x);
    CHECK(in_unit(w));
    CHECK(w >= prev);
    prev = w;
  }
}

TEST_CASE("BellBond gives eqs. 2-6 by hand at r = 2.5 and r = 1.5 (paper parameters)") {
  // kappa = 3e-7, l_eq = 2, u_s = 14.4 kappa = 4.32e-6, l_s = 0.75, r_cut = 4, k_off = 1.67e-5,
  // k_on = 1e-3, r0 kappa/kT = 0.9, kappa/kT = 2.1; values worked out by hand (10 digits).
  const BellBond b(BellParams{});
  // r = 2.5, d = r - l_eq = 0.5:
  //   eq. 2: U_b = 1/2 3e-7 0.5^2 = 3.75e-8; force -kappa d = -1.5e-7 (pulls the nodes together)
  //   eq. 3: U_s = 4.32e-6 (e^(-2.5/0.75) - e^(-4/0.75)) = 4.32e-6 (0.0356739933 - 0.0048279500)
  //          = 1.332549073e-7; force u_s/l_s e^(-r/l_s) = 5.76e-6 0.0356739933 = 2.054822017e-7
  //   eq. 4: k_r = 1.67e-5 e^(0.9 0.5) = 1.67e-5 1.568312185 = 2.619081350e-5
  //   eq. 5: k_f = k_r (k_on/k_off) e^(-U_b/kT) = k_on e^(0.45 - 2.1 0.25/2) = 1e-3 e^0.1875
  //          = 1.206230249e-3
  //   eq. 6: w = 1 - e^(-k dt), for dt = 1 and dt = 100.
  // r = 1.5, d = -0.5: the same U_b, the spring pushes apart; the repulsion is stronger;
  //   k_r = 1.67e-5 e^-0.45 = 1.064839013e-5, k_f = 1e-3 e^(-0.45 - 0.2625) = 4.904166221e-4.
  struct ByHand {
    double r, u_b, f_b, u_s, f_s, k_r, k_f, w_r1, w_f1, w_r100, w_f100;
  };
  for (const ByHand& h :
       {ByHand{2.5, 3.75e-8, -1.5e-7, 1.332549073e-7, 2.054822017e-7, 2.619081350e-5,
               1.206230249e-3, 2.619047052e-5, 1.205503046e-3, 2.615654549e-3, 1.136319647e-1},
        ByHand{1.5, 3.75e-8, 1.5e-7, 5.637916796e-7, 7.795312314e-7, 1.064839013e-5, 4.904166221e-4,
               1.064833344e-5, 4.902963875e-4, 1.064272273e-3, 4.785853944e-2}}) {
    CAPTURE(h.r);
    CHECK(b.energy(h.r) == Approx(h.u_b).epsilon(1e-12));
    CHECK(b.force(h.r) == Approx(h.f_b).epsilon(1e-12));
    CHECK(b.repulsion.energy(h.r) == Approx(h.u_s).epsilon(1e-9));
    CHECK(b.repulsion.force(h.r) == Approx(h.f_s).epsilon(1e-9));
    CHECK(b.k_r(h.r) == Approx(h.k_r).epsilon(1e-9));
    CHECK(b.k_f(h.r) == Approx(h.k_f).epsilon(1e-9));
    CHECK(b.w_rupture(h.r, 1.0) == Approx(h.w_r1).epsilon(1e-9));
    CHECK(b.w_formation(h.r, 1.0) == Approx(h.w_f1).epsilon(1e-9));
    CHECK(b.w_rupture(h.r, 100.0) == Approx(h.w_r100).epsilon(1e-9));
    CHECK(b.w_formation(h.r, 100.0) == Approx(h.w_f100).epsilon(1e-9));
  }
  // Unstressed bond (r = l_eq): the bare rates; the force and U_b vanish.
  CHECK(b.k_r(2.0) == Approx(1.67e-5).epsilon(1e-14));
  CHECK(b.k_f(2.0) == Approx(1.0e-3).epsilon(1e-14));
  CHECK(b.force(2.0) == 0.0);
  CHECK(b.energy(2.0) == 0.0);
  // Beyond r_cut the repulsion is off (eq. 3 is truncated there).
  CHECK(b.repulsion.force(4.0) == 0.0);
  CHECK(b.repulsion.energy(4.0) == 0.0);
}

TEST_CASE("rates follow eqs. 4-5 and detailed balance") {
  const BellParams p{};
  const BellBond rates(p);
  const double kT_inv = p.kappa_over_kT / p.kappa; // 1/kT in lattice energy units
  for (double r : {0.5, 1.0, 2.0, 2.7, 3.5, 3.99}) {
    const double d = r - p.l_eq;
    const double kr = std::exp(rates.log_rupture(r));
    const double kf = std::exp(rates.log_formation(r));
    CHECK(kr == Approx(p.k_off * std::exp(p.r0_kappa_over_kT * d)).epsilon(1e-13));
    // Eq. 5: k_f/k_r = (k_on/k_off) exp(-U_b/kT), U_b = kappa/2 d^2.
    const double u_b = 0.5 * p.kappa * d * d;
    CHECK(kf / kr == Approx((p.k_on / p.k_off) * std::exp(-u_b * kT_inv)).epsilon(1e-12));
  }
  // At r = l_eq: w_r = 1 - exp(-k_off dt), w_f = 1 - exp(-k_on dt).
  CHECK(rates.w_rupture(p.l_eq, 1.0) == Approx(-std::expm1(-p.k_off)).epsilon(1e-14));
  CHECK(rates.w_formation(p.l_eq, 1.0) == Approx(-std::expm1(-p.k_on)).epsilon(1e-14));
  // dt enters as k dt.
  CHECK(rates.w_rupture(3.0, 0.5) ==
        Approx(-std::expm1(-0.5 * p.k_off * std::exp(p.r0_kappa_over_kT))).epsilon(1e-13));
}

TEST_CASE("probabilities stay in [0,1] for extreme stretch and extreme kappa/kT") {
  for (double q : {1e-12, 1e-6, 2.1, 1e6, 1e12, 1e300}) {
    for (double s : {0.0, 0.9, 1e3}) {
      BellParams p{};
      p.kappa_over_kT = q;
      p.r0_kappa_over_kT = s;
      const BellBond rates(p);
      for (double r : {0.0, 1e-9, 1.0, 2.0, 3.999, 10.0, 1e3, 1e6, 1e100, 1e200, 1e300}) {
        const double wr = rates.w_rupture(r, 1.0), wf = rates.w_formation(r, 1.0);
        CHECK(in_unit(wr));
        CHECK(in_unit(wf));
      }
    }
  }
  // Very large stretch: the bond certainly breaks, a pair that far never forms.
  const BellBond rates(BellParams{});
  CHECK(rates.w_rupture(1e6, 1.0) == 1.0);
  CHECK(rates.w_formation(1e6, 1.0) == 0.0);
  // kappa/kT huge: formation only at (numerically) zero extension.
  BellParams stiff{};
  stiff.kappa_over_kT = 1e12;
  const BellBond rs(stiff);
  CHECK(rs.w_formation(stiff.l_eq, 1.0) == Approx(-std::expm1(-stiff.k_on)));
  CHECK(rs.w_formation(stiff.l_eq + 0.01, 1.0) == 0.0);
  // kappa/kT tiny: the quadratic term vanishes, k_f -> k_on exp(s d).
  BellParams soft{};
  soft.kappa_over_kT = 1e-12;
  const BellBond rt(soft);
  CHECK(std::exp(rt.log_formation(3.5)) ==
        Approx(soft.k_on * std::exp(soft.r0_kappa_over_kT * 1.5)).epsilon(1e-9));
  // k dt tiny (1e-12): computed without cancellation.
  BellParams slow{};
  slow.k_off = 1e-12;
  CHECK(BellBond(slow).w_rupture(slow.l_eq, 1.0) == Approx(1e-12).epsilon(1e-11));
}

TEST_CASE("cell list finds exactly the pairs within the cut-off") {
  // B: a flat 20x12 layer plus a sparse 3-D cloud; A: queries inside, at the border and far
  // outside the box. Compared with all pairs.
  PointBody b("b");
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 20; ++x)
      b.add(x * 0.9, y * 1.1, 0.0);
  for (std::uint64_t k = 0; k < 150; ++k)
    b.add(30 * hash01(3 * k), 20 * hash01(3 * k + 1), -5 + 10 * hash01(3 * k + 2));
  std::vector<std::array<double, 3>> queries;
  for (std::uint64_t k = 0; k < 300; ++k)
    queries.push_back({-8 + 46 * hash01(1000 + 3 * k), -8 + 36 * hash01(1001 + 3 * k),
                       -9 + 18 * hash01(1002 + 3 * k)});
  queries.push_back({1e12, -1e12, 0});
  queries.push_back({5, 5, 1e300});
  for (int sub : {1, 2, 3})
    for (double rc : {0.7, 2.0, 4.0, 50.0}) {
      CellList cells;
      const auto ids = b.adhesive_nodes();
      REQUIRE(cells.build(b.nodes(), ids, rc, sub) == -1);
      for (const auto& q : queries) {
        std::set<int> found, expected;
        cells.for_each_within(q[0], q[1], q[2],
                              [&](std::int32_t j, double dx, double dy, double dz, double r2) {
                                const auto i = std::size_t(ids[std::size_t(j)]);
                                CHECK(dx == q[0] - b.nodes().x[i]);
                                CHECK(dy == q[1] - b.nodes().y[i]);
                                CHECK(dz == q[2] - b.nodes().z[i]);
                                CHECK(r2 == dx * dx + dy * dy + dz * dz);
                                CHECK(found.insert(j).second); // each node once
                              });
        for (std::size_t j = 0; j < ids.size(); ++j) {
          const auto i = std::size_t(ids[j]);
          const double dx = q[0] - b.nodes().x[i], dy = q[1] - b.nodes().y[i],
                       dz = q[2] - b.nodes().z[i];
          if (dx * dx + dy * dy + dz * dz < rc * rc) expected.insert(int(j));
        }
        CHECK(found == expected);
      }
    }
  // A non-finite coordinate is reported, not binned.
  b.set_position(7, std::numeric_limits<double>::quiet_NaN(), 0, 0);
  CellList cells;
  CHECK(cells.build(b.nodes(), b.adhesive_nodes(), 2.0) == 7);
}

TEST_CASE("cell list rebuilt every step stays exact: jitter, moves across cells, id subsets") {
  // One CellList rebuilt as the nodes move (the model's use): small moves keep every node in
  // its cell (the previous sort is reused), large ones do not; contiguous and scattered
  // adhesive subsets. Each build is compared with all pairs, slots in the same visit order as
  // a freshly built list.
  PointBody b("b");
  for (int y = 0; y < 14; ++y)
    for (int x = 0; x < 24; ++x)
      b.add(x * 1.0 + 0.25, y * 1.0 + 0.25, 0.1 * hash01(std::uint64_t(7 * x + 131 * y)));
  const std::size_t nb = b.nodes().size();
  std::vector<std::int32_t> all(nb), range, scattered;
  std::iota(all.begin(), all.end(), 0);
  for (std::int32_t i = 30; i < 200; ++i)
    range.push_back(i);
  for (std::int32_t i = 0; i < std::int32_t(nb); i += 3)
    scattered.push_back(i);
  for (const auto* ids : {&all, &range, &scattered}) {
    CellList cells;
    for (int step = 0; step < 12; ++step) {
      // Per 4 steps: in place, tiny moves (cells kept: the sort is reused), moves of a few per
      // cent of a cell, moves across cells.
      const double amps[4] = {0.0, 1e-7, 0.02, 1.7};
      const double amp = amps[step % 4];
      for (std::size_t i = 0; i < nb; ++i) {
        const std::uint64_t k = 3 * (i + nb * std::uint64_t(step));
        b.set_position(i, b.nodes().x[i] + amp * (hash01(k) - 0.5),
                       b.nodes().y[i] + amp * (hash01(k + 1) - 0.5),
                       b.nodes().z[i] + 0.1 * amp * (hash01(k + 2) - 0.5));
      }
      REQUIRE(cells.build(b.nodes(), *ids, 2.5, 2) == -1);
      CellList fresh;
      REQUIRE(fresh.build(b.nodes(), *ids, 2.5, 2) == -1);
      for (std::uint64_t k = 0; k < 60; ++k) {
        const double q[3] = {-2 + 28 * hash01(5000 + 3 * k), -2 + 18 * hash01(5001 + 3 * k),
                             -1 + 2 * hash01(5002 + 3 * k)};
        std::vector<std::int32_t> got, ref;
        std::set<int> expected;
        cells.for_each_within(q[0], q[1], q[2],
                              [&](std::int32_t j, double dx, double, double, double) {
                                const auto i = std::size_t((*ids)[std::size_t(j)]);
                                CHECK(dx == q[0] - b.nodes().x[i]);
                                got.push_back(j);
                              });
        fresh.for_each_within(
            q[0], q[1], q[2],
            [&](std::int32_t j, double, double, double, double) { ref.push_back(j); });
        CHECK(got == ref);
        for (std::size_t j = 0; j < ids->size(); ++j) {
          const auto i = std::size_t((*ids)[j]);
          const double dx = q[0] - b.nodes().x[i], dy = q[1] - b.nodes().y[i],
                       dz = q[2] - b.nodes().z[i];
          if (dx * dx + dy * dy + dz * dz < 2.5 * 2.5) expected.insert(int(j));
        }
        CHECK(std::set<int>(got.begin(), got.end()) == expected);
        CHECK(got.size() == expected.size());
      }
    }
  }
}

TEST_CASE("for_each_chunk covers every item once and rethrows errors") {
  for (int threads : {1, 2}) {
    std::vector<int> hits(101, 0);
    for_each_chunk(hits.size(), 16, threads, [&](std::size_t, std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i)
        ++hits[i];
    });
    CHECK(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));
    CHECK_THROWS_AS(for_each_chunk(100, 10, threads,
                                   [](std::size_t k, std::size_t, std::size_t) {
                                     if (k == 3) throw Error("chunk 3 failed");
                                   }),
                    Error);
  }
  CHECK(chunk_count(0, 16) == 0);
  CHECK(chunk_count(16, 16) == 1);
  CHECK(chunk_count(17, 16) == 2);
}

TEST_CASE("repulsion: energy continuous at r_cut, force = -dU/dr, documented jump") {
  const BellParams p{};
  const ExpRepulsion rep{p.u_s_over_kappa * p.kappa, p.l_s, p.r_cut()};
  CHECK(rep.energy(p.r_cut() * (1 - 1e-12)) == Approx(0.0).margin(1e-18));
  CHECK(rep.energy(p.r_cut()) == 0.0);
  CHECK(rep.force(p.r_cut()) == 0.0);
  CHECK(rep.force_jump() == Approx(14.4 * 3e-7 / 0.75 * std::exp(-4.0 / 0.75)));
  for (double r : {0.3, 1.0, 2.5, 3.9}) {
    const double h = 1e-6;
    CHECK(rep.force(r) == Approx(-(rep.energy(r + h) - rep.energy(r - h)) / (2 * h)).epsilon(1e-7));
  }
}

namespace {
struct OnePair {
  PointBody a{"capsule"}, b{"substrate"};
  BellAdhesion bell;
  explicit OnePair(const BellParams& p, double r) : bell(p, 7) {
    a.add(0.3, -0.2, 1.0 + r);
    b.add(0.3, -0.2, 1.0);
    bell.bind(a, b);
  }
  void step(std::int64_t s) {
    a.nodes().clear_forces();
    b.nodes().clear_forces();
    const StepInfo info{s, 1.0, 1};
    bell.compute_forces(info);
    bell.apply_topology(info);
  }
};
} // namespace

TEST_CASE("single pair: bond spring plus repulsion, opposite forces") {
  BellParams p{};
  p.k_off = 0; // the bond cannot break
  p.k_on = 0;  // nor form by itself
  const double r = 2.6;
  OnePair s(p, r);
  s.step(0);
  CHECK(s.bell.bond_count() == 0);
  const double us = p.u_s_over_kappa * p.kappa;
  const double f_rep = us / p.l_s * std::exp(-r / p.l_s);
  CHECK(s.a.nodes().fz[0] == Approx(f_rep).epsilon(1e-14));
  CHECK(s.b.nodes().fz[0] == Approx(-f_rep).epsilon(1e-14));
  CHECK(s.bell.energy() == Approx(us * (std::exp(-r / p.l_s) - std::exp(-4.0 / p.l_s))));
  s.bell.form_all_bonds();
  REQUIRE(s.bell.bond_count() == 1);
  s.step(1);
  const double f = f_rep - p.kappa * (r - p.l_eq);
  CHECK(s.a.nodes().fz[0] == Approx(f).epsilon(1e-13));
  CHECK(s.b.nodes().fz[0] == Approx(-f).epsilon(1e-13));
  CHECK(s.a.nodes().fx[0] == 0.0);
  // Stretch far beyond r_cut: no repulsion, the bond still pulls (and never breaks: k_off=0).
  s.a.set_position(0, 0.3, -0.2, 1.0 + 9.0);
  s.step(2);
  REQUIRE(s.bell.bond_count() == 1);
  CHECK(s.a.nodes().fz[0] == Approx(-p.kappa * (9.0 - p.l_eq)).epsilon(1e-14));
  CHECK(s.bell.energy() == Approx(0.5 * p.kappa * 49.0).epsilon(1e-14));
  CHECK(s.bell.pairs_in_range() == 0);
}

TEST_CASE("cut_at_r_cut: a bond stretched past r_cut pulls in that step, then breaks") {
  BellParams p{};
  p.k_off = 0; // no Bell rupture: only the cut can break it
  p.k_on = 0;
  p.cut_at_r_cut = true;
  OnePair s(p, 3.9); // inside r_cut = 4
  s.bell.form_all_bonds();
  s.step(0);
  REQUIRE(s.bell.bond_count() == 1); // inside r_cut the option changes nothing
  CHECK(s.bell.broken_last_step() == 0);
  s.a.set_position(0, 0.3, -0.2, 1.0 + 4.2); // straight above the substrate node: r = 4.2
  s.step(1);
  // Forces are those of the bonds present at the start of the step: it still pulls ...
  CHECK(s.a.nodes().fz[0] == Approx(-p.kappa * (4.2 - p.l_eq)).epsilon(1e-14));
  // ... and is gone from the next step on, recorded as a rupture.
  CHECK(s.bell.bond_count() == 0);
  CHECK(s.bell.broken_last_step() == 1);
  std::vector<RuptureEvent> ev;
  s.bell.drain_ruptures(ev);
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].length == Approx(4.2).epsilon(1e-12));
  s.step(2);
  CHECK(s.a.nodes().fz[0] == 0.0); // no bond, no repulsion beyond r_cut
  // The default keeps the bond (the test above: it pulls at 9 dx).
  CHECK_FALSE(BellParams{}.cut_at_r_cut);
}

TEST_CASE("repel_bonded false: a bonded pair feels its spring alone, an unbonded one repels") {
  BellParams p{};
  p.k_off = 0;
  p.k_on = 0;
  p.repel_bonded = false;
  const double r = 2.6;
  const double us = p.u_s_over_kappa * p.kappa;
  const double f_rep = us / p.l_s * std::exp(-r / p.l_s);
  OnePair s(p, r);
  s.step(0); // unbonded: the repulsion as before
  CHECK(s.a.nodes().fz[0] == Approx(f_rep).epsilon(1e-14));
  const std::vector<std::int32_t> one{0};
  s.bell.set_bonds(one, one); // the energy of a set bond list (no force pass)
  CHECK(s.bell.energy() == Approx(0.5 * p.kappa * (r - p.l_eq) * (r - p.l_eq)).epsilon(1e-13));
  s.step(1);
  CHECK(s.a.nodes().fz[0] == Approx(-p.kappa * (r - p.l_eq)).epsilon(1e-14));
  CHECK(s.b.nodes().fz[0] == Approx(p.kappa * (r - p.l_eq)).epsilon(1e-14));
  CHECK(s.bell.energy() == Approx(0.5 * p.kappa * (r - p.l_eq) * (r - p.l_eq)).epsilon(1e-13));
  // The default repels bonded pairs too (the test above).
  CHECK(BellParams{}.repel_bonded);
}

TEST_CASE("extreme stretch ruptures at once and leaves no NaN") {
  BellParams p{};
  OnePair s(p, 2.0);
  s.bell.form_all_bonds();
  s.a.set_position(0, 0.0, 0.0, 1.0 + 1e7); // substrate node at z = 1
  s.step(0);
  CHECK(s.bell.bond_count() == 0);
  CHECK(s.bell.broken_last_step() == 1);
  CHECK(std::isfinite(s.a.nodes().fz[0]));
  CHECK(std::isfinite(s.bell.energy()));
  std::vector<RuptureEvent> ev;
  s.bell.drain_ruptures(ev);
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].step == 0);
  CHECK(ev[0].length == Approx(1e7).epsilon(1e-9));
  CHECK(ev[0].dx == 0.0); // a single bond is its own contact centre
  CHECK(ev[0].r == 0.0);
}

TEST_CASE("non-finite positions raise NumericalInstability") {
  OnePair s(BellParams{}, 2.0);
  s.a.set_position(0, std::numeric_limits<double>::quiet_NaN(), 0, 0);
  CHECK_THROWS_AS(s.step(0), NumericalInstability);
  OnePair t(BellParams{}, 2.0);
  t.b.set_position(0, 0, std::numeric_limits<double>::infinity(), 0);
  CHECK_THROWS_AS(t.step(0), NumericalInstability);
}

TEST_CASE("bind rejects one body twice and duplicate adhesive nodes") {
  BellAdhesion bell(BellParams{}, 1);
  PointBody a("a", 3), b("b", 3);
  CHECK_THROWS_AS(bell.bind(a, a), ConfigError);
  b.set_adhesive({0, 1, 1});
  CHECK_THROWS_AS(bell.bind(a, b), Error);
  b.set_adhesive({0, 5});
  CHECK_THROWS_AS(bell.bind(a, b), Error);
}

TEST_CASE("set_bonds validates and round-trips") {
  PointBody a("a"), b("b");
  for (int k = 0; k < 4; ++k) {
    a.add(k, 0, 2);
    b.add(k, 0, 0);
  }
  BellAdhesion bell(BellParams{}, 1);
  bell.bind(a, b);
  const std::vector<std::int32_t> ia = {2, 0, 2, 1}, ib = {3, 1, 2, 0};
  bell.set_bonds(ia, ib);
  const std::vector<std::int32_t> ga(bell.bond_nodes_a().begin(), bell.bond_nodes_a().end());
  const std::vector<std::int32_t> gb(bell.bond_nodes_b().begin(), bell.bond_nodes_b().end());
  CHECK(ga == std::vector<std::int32_t>{0, 1, 2, 2}); // grouped by capsule node
  CHECK(gb == std::vector<std::int32_t>{1, 0, 3, 2}); // order within a node kept
  const std::vector<std::int32_t> dup_a = {0, 0}, dup_b = {1, 1};
  CHECK_THROWS_AS(bell.set_bonds(dup_a, dup_b), Error);
  const std::vector<std::int32_t> bad_a = {9}, bad_b = {0};
  CHECK_THROWS_AS(bell.set_bonds(bad_a, bad_b), Error);
  // Remaining hazards (the rupture state): fresh thresholds E = -log u in (0, 37.5] without
  // them; restored exactly, in the grouped order, with them; rejected unless positive.
  bell.set_bonds(ia, ib);
  REQUIRE(bell.bond_hazard_left().size() == 4);
  for (double h : bell.bond_hazard_left()) {
    CHECK(h > 0);
    CHECK(h <= 37.5);
  }
  const std::vector<double> ih = {0.5, 1.5, 2.5, 3.5};
  bell.set_bonds(ia, ib, ih);
  const std::vector<double> gh(bell.bond_hazard_left().begin(), bell.bond_hazard_left().end());
  CHECK(gh == std::vector<double>{1.5, 3.5, 0.5, 2.5}); // follows its bond
  const std::vector<double> short_h = {1.0}, zero_h = {1.0, 0.0, 1.0, 1.0},
                            nan_h = {1.0, 1.0, std::nan(""), 1.0};
  CHECK_THROWS_AS(bell.set_bonds(ia, ib, short_h), Error);
  CHECK_THROWS_AS(bell.set_bonds(ia, ib, zero_h), Error);
  CHECK_THROWS_AS(bell.set_bonds(ia, ib, nan_h), Error);
}

TEST_CASE("snapshot: one row per bond, positions about the contact centre, w_r of eqs. 4 and 6") {
  PointBody a("a"), b("b");
  const double z[3] = {2.0, 2.5, 3.4}; // capsule node heights over substrate nodes at z = 0
  for (int k = 0; k < 3; ++k) {
    a.add(2.0 * k, 1.0, z[k]);
    b.add(2.0 * k, 1.0, 0.0);
  }
  BellParams p{};
  BellAdhesion bell(p, 1);
  bell.bind(a, b);
  EventTable t;
  bell.snapshot(t);
  CHECK(t.stream == "bond_state");
  CHECK(t.rows.empty());
  const std::vector<std::int32_t> ia = {0, 1, 2}, ib = {0, 1, 2};
  bell.set_bonds(ia, ib);
  bell.snapshot(t);
  const std::size_t nc = t.columns.size();
  REQUIRE(nc == 9);
  REQUIRE(t.rows.size() == 3 * nc);
  const BellBond rates(p);
  double sx = 0, sy = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double* r = &t.rows[k * nc];
    sx += r[0];
    sy += r[1];
    CHECK(r[0] == Approx(2.0 * double(k) - 2.0)); // midpoints at x = 0, 2, 4: centre 2
    CHECK(r[2] == Approx(std::abs(r[0])));
    CHECK(r[3] == Approx(z[k]).epsilon(1e-14));
    CHECK(r[4] == Approx(p.kappa * (z[k] - p.l_eq)).epsilon(1e-12));
    CHECK(r[5] == Approx(p.k_off * std::exp(p.r0_kappa_over_kT * (z[k] - p.l_eq))).epsilon(1e-12));
    CHECK(r[6] == Approx(rates.w_rupture(z[k], 1.0)).epsilon(1e-12));
    CHECK(r[7] == double(k));
    CHECK(r[8] == double(k));
  }
  CHECK(std::abs(sx) < 1e-12);
  CHECK(std::abs(sy) < 1e-12);
}

TEST_CASE("parameters: paper defaults, ranges, errors name the key") {
  const Schema& s = BellParams::schema();
  const ParamSet ps = ParamSet::from(s, {});
  const BellParams p = BellParams::from(ps);
  CHECK(p.kappa == 3.0e-7);
  CHECK(p.l_eq == 2.0);
  CHECK(p.r_cut() == 4.0);
  CHECK(p.k_on == 1.0e-3);
  CHECK(p.k_off == 1.67e-5);
  CHECK(p.r0_kappa_over_kT == 0.9);
  CHECK(p.u_s_over_kappa == 14.4);
  CHECK(p.l_s == 0.75);
  CHECK(s.find("r0_kappa_over_kT")->unit == "1/dx");
  CHECK(s.find("kappa_over_kT")->unit == "1/dx^2");
  auto key_of = [](auto&& f) {
    try {
      f();
    } catch (const ConfigError& e) {
      return e.key_path();
    }
    return std::string("(no error)");
  };
  CHECK(key_of([&] {
          (void)ParamSet::from(s, {{"kappa", -1.0}}, "adhesion[0]");
        }) == "adhesion[0].kappa");
  CHECK(key_of([&] {
          (void)ParamSet::from(s, {{"kappa_over_kT", 0.0}}, "adhesion[0]");
        }) == "adhesion[0].kappa_over_kT");
  CHECK(key_of([&] {
          (void)ParamSet::from(s, {{"kapa", 1.0}}, "adhesion[0]");
        }) == "adhesion[0].kapa");
  BellParams bad{};
  bad.l_s = 0;
  CHECK(key_of([&] { BellAdhesion b(bad, 1, "adhesion[2]"); }) == "adhesion[2].l_s");
  bad = BellParams{};
  bad.k_off = std::numeric_limits<double>::quiet_NaN();
  CHECK(key_of([&] { BellAdhesion b(bad, 1); }) == "adhesion.k_off");
  bad = BellParams{};
  bad.r_cut_factor = 1e3;
  bad.l_eq = 1e306;
  CHECK(key_of([&] { BellAdhesion b(bad, 1); }) == "adhesion.r_cut_factor");
}

TEST_CASE("registration: model 'bell' and benchmark 'adhesion'") {
  Registry reg;
  modules::register_adhesion_bell(reg);
  const auto& info = reg.adhesion("bell");
  CHECK(info.summary.find("Bell") != std::string::npos);
  const BuildContext ctx{"adhesion[0]", "adhesion[0]", nullptr, 42, 1, nullptr};
  auto model = info.create(ParamSet::from(info.schema, {{"k_off", 3.3e-6}}), ctx);
  REQUIRE(model);
  CHECK(model->model() == "bell");
  CHECK(dynamic_cast<BellAdhesion&>(*model).params().k_off == 3.3e-6);
  const BenchmarkInfo* bench = reg.benchmark("adhesion");
  REQUIRE(bench);
  std::ostringstream out;
  CHECK(bench->run(reg, {"--steps", "10", "--patch", "4", "--threads", "1"}, out) == 0);
  CHECK(out.str().find("# bound: in-place copy") != std::string::npos);
  std::ostringstream bad;
  CHECK(bench->run(reg, {"--frobnicate"}, bad) == 2);
}

TEST_CASE("observables and report") {
  OnePair s(BellParams{}, 2.5);
  s.bell.form_all_bonds();
  s.step(0);
  Observables obs;
  s.bell.observe(obs);
  const auto& n = obs.names();
  for (const char* want :
       {"bonds", "bonds_formed", "bonds_broken", "bonds_formed_total", "bonds_broken_total",
        "pairs_in_range", "mean_bond_tension", "mean_bond_length", "energy", "ruptures_dropped"})
    CHECK(std::find(n.begin(), n.end(), want) != n.end());
  const auto at = [&](const char* key) {
    return obs.values()[std::size_t(std::find(n.begin(), n.end(), key) - n.begin())];
  };
  CHECK(at("mean_bond_length") == Approx(2.5));
  CHECK(at("mean_bond_tension") == Approx(3e-7 * 0.5));
  GroupReport rep;
  s.bell.report(rep, Units::paper());
  REQUIRE(rep.find("T_implied"));
  // The default kappa/kT = 2.1 corresponds to about room temperature in the paper's units.
  CHECK(rep.find("T_implied")->value == Approx(298.0).margin(5.0));
  CHECK(rep.find("r0")->value == Approx(0.9 / 2.1));
  CHECK_FALSE(rep.has_warnings());
  CHECK(s.bell.memory_bytes() > 0);
}
