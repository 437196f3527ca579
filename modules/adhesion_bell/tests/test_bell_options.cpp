// Unit tests of the Bell model's options (bond_reference, max_bonds_per_node,
// neighbour_interval / neighbour_skin, decision_interval) and of the contact observables, on
// a few PointBody nodes worked out by hand. Deterministic: a formation decision is recomputed
// here from the documented random number, CounterRng(seed, streams::bond_formation) at
// (step, capsule node << 32 | substrate node), so the expected bonds are exact.
#include "point_body.hpp"
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/params.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/io/state.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <vector>

using namespace capsim;
using namespace capsim::adhesion;

namespace {
constexpr std::uint64_t kSeed = 7;

std::uint64_t entity(std::int32_t a, std::int32_t b) {
  return (std::uint64_t(std::uint32_t(a)) << 32) | std::uint64_t(std::uint32_t(b));
}
double formation_u(std::int64_t step, std::int32_t a, std::int32_t b) {
  return CounterRng(kSeed, streams::bond_formation).uniform(std::uint64_t(step), entity(a, b));
}

/// Capsule and substrate node clouds; step() clears the forces and runs one model step.
struct Cloud {
  PointBody a{"capsule"}, b{"substrate"};
  BellAdhesion bell;
  explicit Cloud(const BellParams& p) : bell(p, kSeed) {}
  void bind() { bell.bind(a, b); }
  void step(std::int64_t s, int threads = 1) {
    a.nodes().clear_forces();
    b.nodes().clear_forces();
    const StepInfo info{s, 1.0, threads};
    bell.compute_forces(info);
    bell.apply_topology(info);
  }
};

double f_rep(const BellParams& p, double r) {
  return p.u_s_over_kappa * p.kappa / p.l_s * std::exp(-r / p.l_s);
}
} // namespace

TEST_CASE("options: schema keys with ranges, defaults are the paper (vectorised step)") {
  const Schema& s = BellParams::schema();
  for (const char* key : {"bond_reference", "max_bonds_per_node", "neighbour_interval",
                          "neighbour_skin", "decision_interval"})
    REQUIRE(s.find(key));
  const BellParams d = BellParams::from(ParamSet::from(s, {}, "adhesion[0]"));
  CHECK(d.bond_reference == BondReference::paper);
  CHECK(d.max_bonds_per_node == 0);
  CHECK(d.neighbour_interval == 1);
  CHECK(d.neighbour_skin == 0.0);
  CHECK(d.decision_interval == 1);
  CHECK(d.paper_schedule());
  const BellParams t = BellParams::from(
      ParamSet::from(s, {{"bond_reference", std::string("tether")}}, "adhesion[0]"));
  CHECK(t.bond_reference == BondReference::tether);
  CHECK_FALSE(t.paper_schedule());
  CHECK_THROWS_AS(ParamSet::from(s, {{"bond_reference", std::string("rope")}}, "adhesion[0]"),
                  ConfigError);
  CHECK_THROWS_AS(ParamSet::from(s, {{"decision_interval", std::int64_t(0)}}, "adhesion[0]"),
                  ConfigError);
  CHECK_THROWS_AS(ParamSet::from(s, {{"neighbour_interval", std::int64_t(0)}}, "adhesion[0]"),
                  ConfigError);
  CHECK_THROWS_AS(ParamSet::from(s, {{"max_bonds_per_node", std::int64_t(-1)}}, "adhesion[0]"),
                  ConfigError);
  CHECK_THROWS_AS(ParamSet::from(s, {{"neighbour_skin", -0.5}}, "adhesion[0]"), ConfigError);
  BellParams bad{};
  bad.decision_interval = 0;
  try {
    bad.validate("adhesion[2]");
    FAIL("decision_interval 0 accepted");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("adhesion[2].decision_interval"));
  }
}

TEST_CASE("bond_reference tether: born unstressed, force, energy and k_r use r - r_formed") {
  for (const BondReference ref : {BondReference::paper, BondReference::tether}) {
    INFO((ref == BondReference::tether ? "tether" : "paper"));
    BellParams p{};
    p.bond_reference = ref;
    p.k_on = 50;    // w_f = 1 - e^-50 rounds to 1: the bond forms in step 0
    p.k_off = 1e-3; // k_r dt = 1e-3 e^(0.9 stretch)
    const bool tether = ref == BondReference::tether;
    Cloud s(p);
    s.a.add(0.3, -0.2, 4.0); // r = 3 exactly
    s.b.add(0.3, -0.2, 1.0);
    s.bind();
    s.step(0);
    REQUIRE(s.bell.bond_count() == 1);
    REQUIRE(s.bell.bond_rest_length().size() == (tether ? 1u : 0u));
    CHECK(s.bell.rest_length(0) == (tether ? 3.0 : p.l_eq));
    const double h0 = s.bell.bond_hazard_left()[0];
    // Step 1 at the birth length: a tether pulls with nothing but the repulsion.
    s.step(1);
    const double spring1 = tether ? 0.0 : -p.kappa * (3.0 - p.l_eq);
    CHECK(s.a.nodes().fz[0] == Approx(f_rep(p, 3.0) + spring1).epsilon(1e-13));
    CHECK(s.b.nodes().fz[0] == Approx(-(f_rep(p, 3.0) + spring1)).epsilon(1e-13));
    const double us = p.u_s_over_kappa * p.kappa;
    const double u_rep = us * (std::exp(-3.0 / p.l_s) - std::exp(-4.0 / p.l_s));
    CHECK(s.bell.energy() == Approx(u_rep + (tether ? 0.0 : 0.5 * p.kappa * 1.0)).epsilon(1e-12));
    const double ext1 = tether ? 0.0 : 1.0;
    const double h1 = s.bell.bond_hazard_left()[0];
    CHECK(h0 - h1 == Approx(1e-3 * std::exp(0.9 * ext1)).epsilon(1e-12));
    // Stretched by 0.5 from birth: spring -kappa 0.5 (tether), rupture rate e^(0.9 0.5) k_off.
    s.a.set_position(0, 0.3, -0.2, 4.5);
    s.step(2);
    const double ext2 = tether ? 0.5 : 1.5;
    CHECK(s.a.nodes().fz[0] == Approx(f_rep(p, 3.5) - p.kappa * ext2).epsilon(1e-13));
    CHECK(h1 - s.bell.bond_hazard_left()[0] == Approx(1e-3 * std::exp(0.9 * ext2)).epsilon(1e-12));
    Observables obs;
    s.bell.observe(obs);
    const auto& n = obs.names();
    const auto at = [&](const char* key) {
      return obs.values()[std::size_t(std::find(n.begin(), n.end(), key) - n.begin())];
    };
    CHECK(at("mean_bond_tension") == Approx(p.kappa * ext2).epsilon(1e-12));
    CHECK(at("mean_bond_length") == Approx(3.5).epsilon(1e-14));
    EventTable snap;
    s.bell.snapshot(snap);
    REQUIRE(snap.rows.size() == snap.columns.size());
    CHECK(snap.rows[4] == Approx(p.kappa * ext2).epsilon(1e-12));              // tension
    CHECK(snap.rows[5] == Approx(1e-3 * std::exp(0.9 * ext2)).epsilon(1e-12)); // k_r dt
  }
}

TEST_CASE("bond_reference tether: k_f = k_on at any r < r_cut, set_bonds rests bonds now") {
  BellParams p{};
  p.bond_reference = BondReference::tether;
  p.k_on = 0.3;
  p.k_off = 0;
  Cloud s(p);
  const std::vector<double> rs = {0.7, 1.6, 2.0, 2.9, 3.8};
  for (std::size_t k = 0; k < 200; ++k) { // independent pairs 10 dx apart
    s.b.add(10.0 * double(k), 0.0, 0.0);
    s.a.add(10.0 * double(k), 0.0, rs[k % rs.size()]);
  }
  s.bind();
  s.step(0);
  const double w = 1 - std::exp(-0.3);
  std::vector<std::int32_t> want;
  for (std::int32_t k = 0; k < 200; ++k)
    if (formation_u(0, k, k) < w) want.push_back(k);
  const std::vector<std::int32_t> got(s.bell.bond_nodes_a().begin(), s.bell.bond_nodes_a().end());
  CHECK(got == want);
  REQUIRE_FALSE(want.empty());
  for (std::size_t k = 0; k < got.size(); ++k)
    CHECK(s.bell.rest_length(k) == rs[std::size_t(got[k]) % rs.size()]);
  // Set from outside: born now at the present length, or at given rest lengths; validated.
  const std::vector<std::int32_t> ia = {1, 0}, ib = {1, 0};
  s.bell.set_bonds(ia, ib);
  CHECK(s.bell.rest_length(0) == rs[0]);
  CHECK(s.bell.rest_length(1) == rs[1]);
  const std::vector<double> hz = {1.0, 2.0}, l0 = {2.5, 0.5};
  s.bell.set_bonds(ia, ib, hz, l0);
  CHECK(s.bell.rest_length(0) == 0.5); // follows its bond (grouped by capsule node)
  CHECK(s.bell.rest_length(1) == 2.5);
  const std::vector<double> neg = {1.0, -1.0}, one = {1.0};
  CHECK_THROWS_AS(s.bell.set_bonds(ia, ib, hz, neg), Error);
  CHECK_THROWS_AS(s.bell.set_bonds(ia, ib, hz, one), Error);
  Cloud paper(BellParams{});
  paper.a.add(0, 0, 2);
  paper.b.add(0, 0, 0);
  paper.bind();
  const std::vector<std::int32_t> z = {0};
  const std::vector<double> h1 = {1.0}, l1 = {2.0};
  CHECK_THROWS_AS(paper.bell.set_bonds(z, z, h1, l1), Error); // paper bonds rest at l_eq
}

TEST_CASE("max_bonds_per_node: a node never exceeds the limit, earliest event time wins") {
  // Four capsule nodes over one substrate node (and the mirror case), all within r_cut, with
  // w_f = 1: every pair would bond. The granted ones are those with the smallest first-event
  // time tau = -log(1 - u)/k_f(r) (ties by node ids).
  for (const bool capsule_side : {false, true}) {
    for (std::int64_t limit : {1, 2, 3, 0}) {
      INFO("limit " << limit << (capsule_side ? " on one capsule node" : " on one substrate node"));
      BellParams p{};
      p.k_on = 50;
      p.k_off = 0;
      p.max_bonds_per_node = limit;
      Cloud s(p);
      const std::vector<double> h = {2.2, 2.9, 1.7, 3.4};
      if (capsule_side) {
        s.a.add(0, 0, 0);
        for (int k = 0; k < 4; ++k)
          s.b.add(0.4 * k, 0, -h[std::size_t(k)]);
      } else {
        s.b.add(0, 0, 0);
        for (int k = 0; k < 4; ++k)
          s.a.add(0.4 * k, 0, h[std::size_t(k)]);
      }
      s.bind();
      const BellBond& law = s.bell.physics();
      std::vector<std::pair<double, int>> tau;
      for (int k = 0; k < 4; ++k) {
        const double r = std::hypot(0.4 * k, h[std::size_t(k)]);
        const double u = capsule_side ? formation_u(0, 0, k) : formation_u(0, k, 0);
        tau.push_back({-std::log1p(-u) / law.k_f(r), k});
      }
      std::sort(tau.begin(), tau.end());
      const std::size_t keep = limit == 0 ? 4 : std::size_t(limit);
      std::vector<std::int32_t> want;
      for (std::size_t m = 0; m < keep; ++m)
        want.push_back(tau[m].second);
      std::sort(want.begin(), want.end());
      s.step(0);
      auto ids = capsule_side ? s.bell.bond_nodes_b() : s.bell.bond_nodes_a();
      std::vector<std::int32_t> got(ids.begin(), ids.end());
      std::sort(got.begin(), got.end());
      CHECK(got == want);
      CHECK(s.bell.formed_total() == std::int64_t(keep));
      // Full nodes stay full: later steps form nothing more (k_off = 0: nothing breaks).
      for (std::int64_t t = 1; t < 5; ++t)
        s.step(t);
      CHECK(s.bell.bond_count() == keep);
    }
  }
}

TEST_CASE("max_bonds_per_node: a rupture frees its place for a formation in the same step") {
  BellParams p{};
  p.k_on = 50;
  p.k_off = 0;
  p.max_bonds_per_node = 1;
  Cloud s(p);
  s.b.add(0, 0, 0);
  s.a.add(0, 0, 2.5);
  s.a.add(0.5, 0, 2.5);
  s.bind();
  const std::vector<std::int32_t> a0 = {0}, b0 = {0};
  s.bell.set_bonds(a0, b0);
  s.step(0);
  REQUIRE(s.bell.bond_count() == 1); // node 1 refused: substrate node 0 is full
  CHECK(s.bell.bond_nodes_a()[0] == 0);
  CHECK(s.bell.formed_total() == 0);
  // A bond cut in this step (cut_at_r_cut, r >= r_cut) leaves its place to node 1 at once.
  BellParams pc = p;
  pc.cut_at_r_cut = true;
  Cloud c(pc);
  c.b.add(0, 0, 0);
  c.a.add(0, 0, 4.5); // bonded beyond r_cut: cut in this step
  c.a.add(0.5, 0, 2.5);
  c.bind();
  c.bell.set_bonds(a0, b0);
  c.step(0);
  CHECK(c.bell.broken_last_step() == 1);
  REQUIRE(c.bell.bond_count() == 1); // the place it left is taken in the same step
  CHECK(c.bell.bond_nodes_a()[0] == 1);
}

TEST_CASE("neighbour_interval: a pair entering r_cut between searches is seen as documented") {
  // One pair at r = 6 (beyond r_cut = 4) when the list is built at step 0; the capsule node
  // moves to r = 3 before step 3. w_f = 1: the pair bonds in the first step it is seen.
  struct Case {
    double skin;
    std::int64_t seen_at; // first step in which the pair is a candidate
  };
  for (const Case c : {Case{0.0, 10}, Case{1.0, 3}, Case{5.0, 3}}) {
    INFO("skin " << c.skin);
    BellParams p{};
    p.k_on = 50;
    p.k_off = 0;
    p.neighbour_interval = 10;
    p.neighbour_skin = c.skin;
    Cloud s(p);
    s.a.add(0, 0, 6.0);
    s.b.add(0, 0, 0);
    s.bind();
    for (std::int64_t t = 0; t < 12; ++t) {
      if (t == 3) s.a.set_position(0, 0, 0, 3.0);
      s.step(t);
      INFO("step " << t);
      const bool seen = t >= c.seen_at;
      CHECK(s.bell.bond_count() == (seen ? 1u : 0u));
      if (t >= 3 && t < c.seen_at) {
        CHECK(s.a.nodes().fz[0] == 0.0); // not a candidate: no repulsion either
        CHECK(s.bell.pairs_in_range() == 0);
      }
      if (t == c.seen_at) CHECK(s.a.nodes().fz[0] == Approx(f_rep(p, 3.0)).epsilon(1e-13));
    }
  }
  // Within the skin at the search: seen without a new search (moved 0.55 < skin/2 = 1).
  BellParams p{};
  p.k_on = 50;
  p.k_off = 0;
  p.neighbour_interval = 1000;
  p.neighbour_skin = 2.0;
  Cloud s(p);
  s.a.add(0, 0, 4.5);
  s.b.add(0, 0, 0);
  s.bind();
  s.step(0);
  CHECK(s.bell.bond_count() == 0);
  s.a.set_position(0, 0, 0, 3.95);
  s.step(1);
  CHECK(s.bell.bond_count() == 1);
  // A bond always acts, listed or not: the list renewed with the node beyond r_cut + skin,
  // the bond still pulls (and the list is not needed for it).
  s.a.set_position(0, 0, 0, 9.0);
  for (std::int64_t t = 2; t < 4; ++t)
    s.step(t);
  CHECK(s.bell.bond_count() == 1);
  CHECK(s.a.nodes().fz[0] == Approx(-p.kappa * (9.0 - p.l_eq)).epsilon(1e-14));
}

TEST_CASE("neighbour_skin: two nodes that each move more than skin/2 toward each other are seen") {
  // Verlet's rule: a pair beyond r_cut + skin at the search (6.5 > 4 + 2) can come within r_cut
  // only after one of its nodes has moved more than skin/2. Both move 1.3 (more than skin/2 = 1,
  // less than the skin): r = 3.9 < r_cut, and the list must have been renewed to see it.
  BellParams p{};
  p.k_on = 50;
  p.k_off = 0;
  p.neighbour_interval = 1000;
  p.neighbour_skin = 2.0;
  Cloud s(p);
  s.a.add(0, 0, 6.5);
  s.b.add(0, 0, 0);
  s.bind();
  s.step(0);
  CHECK(s.bell.bond_count() == 0);
  CHECK(s.bell.pairs_in_range() == 0);
  s.a.set_position(0, 0, 0, 6.5 - 1.3);
  s.b.set_position(0, 0, 0, 1.3);
  s.step(1);
  CHECK(s.bell.pairs_in_range() == 1);
  CHECK(s.bell.bond_count() == 1);
}

TEST_CASE("decision_interval: decisions only at t % N == 0, w_f = 1 - exp(-k_f N dt)") {
  BellParams p{};
  p.k_on = 0.02;
  p.k_off = 0;
  p.decision_interval = 5;
  Cloud s(p);
  for (std::size_t k = 0; k < 300; ++k) {
    s.b.add(10.0 * double(k), 0.0, 0.0);
    s.a.add(10.0 * double(k), 0.0, 2.5);
  }
  s.bind();
  const double w = 1 - std::exp(-s.bell.physics().k_f(2.5) * 5.0);
  std::vector<std::int32_t> want;
  for (std::int64_t t = 0; t < 11; ++t) {
    s.step(t);
    INFO("step " << t);
    if (t % 5 == 0) {
      for (std::int32_t k = 0; k < 300; ++k)
        if (!std::binary_search(want.begin(), want.end(), k) && formation_u(t, k, k) < w)
          want.insert(std::upper_bound(want.begin(), want.end(), k), k);
    } else {
      CHECK(s.bell.formed_last_step() == 0);
    }
    const std::vector<std::int32_t> got(s.bell.bond_nodes_a().begin(), s.bell.bond_nodes_a().end());
    CHECK(got == want);
  }
  CHECK(want.size() > 20);
}

TEST_CASE("decision_interval: rupture by the hazard integrated over the N steps") {
  // k_r dt = e^(0.9 * 0.5) = 1.568 per step at r = 2.5: a remaining hazard of 2 is used up in
  // step 2, but the bond keeps pulling until the decision at step 5.
  BellParams p{};
  p.k_on = 0;
  p.k_off = 1.0;
  p.decision_interval = 5;
  Cloud s(p);
  s.a.add(0, 0, 2.5);
  s.b.add(0, 0, 0);
  s.bind();
  const std::vector<std::int32_t> one = {0};
  const std::vector<double> h = {2.0};
  s.bell.set_bonds(one, one, h);
  const double dh = std::exp(0.9 * 0.5);
  for (std::int64_t t = 1; t <= 5; ++t) {
    s.step(t);
    INFO("step " << t);
    if (t < 5) {
      REQUIRE(s.bell.bond_count() == 1);
      CHECK(s.bell.bond_hazard_left()[0] == Approx(2.0 - double(t) * dh).epsilon(1e-12));
      CHECK(s.a.nodes().fz[0] == Approx(f_rep(p, 2.5) - p.kappa * 0.5).epsilon(1e-13));
    }
  }
  CHECK(s.bell.bond_count() == 0);
  CHECK(s.bell.broken_last_step() == 1);
  // A used-up hazard is valid state between decisions (a checkpoint may hold it).
  const std::vector<double> used = {-0.3};
  CHECK_NOTHROW(s.bell.set_bonds(one, one, used));
  BellParams every{};
  BellAdhesion b1(every, 1);
  b1.bind(s.a, s.b);
  CHECK_THROWS_AS(b1.set_bonds(one, one, used), Error);
}

TEST_CASE("contact observables of a hand-built bond set") {
  BellParams p{};
  p.k_on = 0;
  p.k_off = 0;
  Cloud s(p);
  // Substrate anchors around the origin: the contact centre is (0, 0, 0).
  s.b.add(-1, 0, 0);
  s.b.add(1, 0, 0);
  s.b.add(0, -1, 0);
  s.b.add(0, 1, 0);
  s.a.add(-1.5, 0, 2); // rear: d = (-0.5, 0, 2), stretch sqrt(4.25) - 2
  s.a.add(1, 0, 3);    // front: d = (0, 0, 3), stretch 1
  s.a.add(0, -1, 2);   // x = cx: neither rear nor front, stretch 0
  s.a.add(0, 1, 2);
  s.bind();
  const std::vector<std::int32_t> ids = {0, 1, 2, 3};
  s.bell.set_bonds(ids, ids);
  const BellContact m = s.bell.contact();
  CHECK(m.bonds == 4);
  CHECK(m.bonded_nodes == 4);
  CHECK(m.cx == 0.0);
  CHECK(m.cy == 0.0);
  CHECK(m.cz == 0.0);
  // In-plane distances 1.5, 1, 1, 1: RMS sqrt((2.25 + 3)/4), max 1.5.
  CHECK(m.radius_rms == Approx(std::sqrt(1.3125)).epsilon(1e-14));
  CHECK(m.radius_max == Approx(1.5).epsilon(1e-14));
  // Moment about +y, (z - cz) T_x - (x - cx) T_z with T = -kappa e d / r: rear bond
  // T = -kappa e0 (-0.5, 0, 2)/r0 gives 2 (0.5 kappa e0/r0) - (-1.5)(-2 kappa e0/r0) =
  // -2 kappa e0/r0; front bond T = (0, 0, -kappa) gives -(1)(-kappa) = kappa.
  const double r0 = std::sqrt(4.25), e0 = r0 - 2.0;
  CHECK(m.tension_moment == Approx(p.kappa * (1.0 - 2.0 * e0 / r0)).epsilon(1e-13));
  CHECK(m.rear == 1);
  CHECK(m.front == 1);
  CHECK(m.stretch_rear == Approx(e0).epsilon(1e-14));
  CHECK(m.stretch_front == Approx(1.0).epsilon(1e-14));
  Observables obs;
  s.bell.observe(obs);
  const auto& n = obs.names();
  const auto at = [&](const char* key) {
    const auto it = std::find(n.begin(), n.end(), key);
    REQUIRE(it != n.end());
    return obs.values()[std::size_t(it - n.begin())];
  };
  CHECK(at("contact_radius_rms") == m.radius_rms);
  CHECK(at("contact_radius_max") == m.radius_max);
  CHECK(at("tension_moment_y") == m.tension_moment);
  CHECK(at("mean_stretch_rear") == m.stretch_rear);
  CHECK(at("mean_stretch_front") == m.stretch_front);
  CHECK(at("bonds_rear") == 1.0);
  CHECK(at("bonds_front") == 1.0);
  CHECK(at("bonded_capsule_nodes") == 4.0);
  CHECK(at("contact_x") == 0.0);
  // Two bonds on one capsule node, mirror images: one bonded node at the centre, no moment.
  Cloud t(p);
  t.b.add(-1, 3, 0);
  t.b.add(1, 3, 0);
  t.a.add(0, 3, 2);
  t.bind();
  const std::vector<std::int32_t> aa = {0, 0}, bb = {0, 1};
  t.bell.set_bonds(aa, bb);
  const BellContact q = t.bell.contact();
  CHECK(q.bonds == 2);
  CHECK(q.bonded_nodes == 1);
  CHECK(q.cy == 3.0);
  CHECK(q.radius_rms == 0.0);
  CHECK(q.tension_moment == 0.0);
  CHECK(q.rear + q.front == 0);
  // Tether: the stretch is measured from the rest length.
  BellParams pt = p;
  pt.bond_reference = BondReference::tether;
  Cloud u(pt);
  u.b.add(0, 0, 0);
  u.a.add(-1, 0, 2.0);
  u.b.add(2, 0, 0);
  u.a.add(3, 0, 2.0);
  u.bind();
  const std::vector<std::int32_t> two = {0, 1}, tb = {0, 1};
  const std::vector<double> hz = {1.0, 1.0}, l0 = {1.0, 2.0};
  u.bell.set_bonds(two, tb, hz, l0);
  const BellContact v = u.bell.contact();
  CHECK(v.cx == 1.0);
  CHECK(v.stretch_rear == Approx(std::sqrt(5.0) - 1.0).epsilon(1e-14));
  CHECK(v.stretch_front == Approx(std::sqrt(5.0) - 2.0).epsilon(1e-14));
  // No bonds: zeros.
  Cloud none(p);
  none.a.add(0, 0, 2);
  none.b.add(0, 0, 0);
  none.bind();
  const BellContact z = none.bell.contact();
  CHECK(z.bonds == 0);
  CHECK(z.radius_rms == 0.0);
  CHECK(z.tension_moment == 0.0);
}

TEST_CASE("options: the list, the rest lengths and used-up hazards survive save/load") {
  BellParams p{};
  p.bond_reference = BondReference::tether;
  p.neighbour_interval = 10; // frozen list: its content is state that changes results
  p.decision_interval = 4;
  p.k_on = 0.2;
  p.k_off = 0.3;
  auto build = [&](Cloud& c) {
    for (int k = 0; k < 6; ++k) {
      c.b.add(k, 0, 0);
      c.a.add(k + 0.3, 0.2, 2.0 + 0.3 * k);
    }
    c.bind();
  };
  Cloud ref(p), first(p), second(p);
  build(ref);
  build(first);
  build(second);
  auto move = [](Cloud& c, std::int64_t t) {
    for (std::size_t i = 0; i < 6; ++i)
      c.a.set_position(i, double(i) + 0.3, 0.2,
                       2.0 + 0.3 * double(i) + 0.1 * std::sin(0.3 * double(t + i)));
  };
  for (std::int64_t t = 0; t < 7; ++t) {
    move(ref, t);
    ref.step(t);
    move(first, t);
    first.step(t);
  }
  StateWriter w;
  first.bell.save_state(w);
  StateReader r(w.bytes(), "test");
  second.bell.load_state(r);
  CHECK(r.at_end());
  for (std::int64_t t = 7; t < 40; ++t) {
    move(ref, t);
    ref.step(t);
    move(second, t);
    second.step(t);
    INFO("step " << t);
    REQUIRE(
        std::vector<std::int32_t>(ref.bell.bond_nodes_b().begin(), ref.bell.bond_nodes_b().end()) ==
        std::vector<std::int32_t>(second.bell.bond_nodes_b().begin(),
                                  second.bell.bond_nodes_b().end()));
    REQUIRE(ref.a.nodes().fz == second.a.nodes().fz);
  }
  CHECK(ref.bell.formed_total() > 3);
  CHECK(ref.bell.broken_total() > 3);
}

TEST_CASE("bench adhesion --set: times the model with bell parameters, rejects bad ones") {
  std::ostringstream out;
  CHECK(run_adhesion_benchmark({"--steps", "5", "--patch", "2", "--threads", "1", "--set",
                                "decision_interval=3", "--set", "bond_reference=tether"},
                               out) == 0);
  CHECK_THAT(out.str(), Catch::Contains("set decision_interval: 3"));
  CHECK_THAT(out.str(), Catch::Contains("set bond_reference: tether"));
  std::ostringstream bad_key, bad_value, no_value;
  CHECK(run_adhesion_benchmark({"--set", "nope=1"}, bad_key) == 2);
  CHECK_THAT(bad_key.str(), Catch::Contains("nope"));
  CHECK(run_adhesion_benchmark({"--set", "decision_interval=0"}, bad_value) == 2);
  CHECK_THAT(bad_value.str(), Catch::Contains("decision_interval"));
  CHECK(run_adhesion_benchmark({"--set", "k_on"}, no_value) == 2);
}
