// Unit tests of adhesion in a periodic box (pair_search.hpp's periodic CellList, minimum
// images and one copy per site; the Bell model across the seams): pairs across a seam, the
// same pairs, forces and energy one period away, each site seen once over a substrate wider
// than the period. Deterministic (k_on = k_off = 0 and form_all_bonds, or fixed seeds).
#include "point_body.hpp"
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/error.hpp>

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

using namespace capsim;
using namespace capsim::adhesion;

namespace {
double hash01(std::uint64_t k) {
  const CounterRng rng(4242, streams::user);
  return rng.uniform(0, k);
}

PeriodicBox box_of(double lx, double ly, double lz = 0) {
  PeriodicBox b;
  b.length[0] = lx;
  b.length[1] = ly;
  b.length[2] = lz;
  return b;
}

// A flat substrate layer of nx x ny nodes spaced 1 dx from `origin` at height z.
void add_layer(PointBody& b, int nx, int ny, double origin, double z) {
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x)
      b.add(origin + x, origin + y, z);
}

// A capsule-like cap: a ring of nodes of radius `rad` about (cx, cy) at height z plus the
// centre, and a second ring higher up.
void add_cap(PointBody& a, double cx, double cy, double z) {
  a.add(cx, cy, z);
  for (int k = 0; k < 12; ++k) {
    const double t = 2 * M_PI * k / 12.0;
    a.add(cx + 2.2 * std::cos(t), cy + 2.2 * std::sin(t), z + 0.6);
    a.add(cx + 3.7 * std::cos(t + 0.2), cy + 3.7 * std::sin(t + 0.2), z + 1.7);
  }
}

struct Scene {
  PointBody a{"capsule"}, b{"substrate"};
  BellAdhesion bell;
  explicit Scene(const BellParams& p) : bell(p, 11) {}
  void bind(const PeriodicBox& box) {
    bell.set_period(box);
    bell.bind(a, b);
  }
  // One step on `threads` threads, the forces cleared first.
  void step(std::int64_t s, int threads = 1) {
    for (PointBody* body : {&a, &b})
      body->nodes().clear_forces();
    bell.compute_forces(StepInfo{s, 1.0, threads});
    bell.apply_topology(StepInfo{s, 1.0, threads});
  }
};

BellParams frozen() { // bonds neither form nor break by themselves
  BellParams p{};
  p.k_on = 0;
  p.k_off = 0;
  return p;
}
} // namespace

TEST_CASE("periodic cell list: minimum-image pairs, each once, against all pairs and images") {
  // B: a flat layer spilling over the period plus a 3-D cloud, some nodes far outside the
  // box (unwrapped coordinates); queries anywhere, also several periods away.
  const double L[3] = {20.0, 16.0, 12.0};
  PointBody b("b");
  add_layer(b, 22, 18, -0.5, 0.0);
  for (std::uint64_t k = 0; k < 200; ++k)
    b.add(-25 + 70 * hash01(3 * k), -20 + 50 * hash01(3 * k + 1), -3 + 9 * hash01(3 * k + 2));
  std::vector<std::array<double, 3>> queries;
  for (std::uint64_t k = 0; k < 300; ++k)
    queries.push_back({-45 + 110 * hash01(1000 + 3 * k), -35 + 80 * hash01(1001 + 3 * k),
                       -4 + 10 * hash01(1002 + 3 * k)});
  queries.push_back({19.999, 15.999, 0.5});
  queries.push_back({0.0, 0.0, 0.5});
  queries.push_back({20.0, -16.0, 0.5});
  for (const bool z_periodic : {false, true})
    for (int sub : {1, 2, 3})
      for (double rc : {0.7, 2.0, 4.0, 6.0}) {
        const PeriodicBox box = box_of(L[0], L[1], z_periodic ? L[2] : 0);
        CellList cells;
        cells.set_period(box);
        const auto ids = b.adhesive_nodes();
        REQUIRE(cells.build(b.nodes(), ids, rc, sub) == -1);
        for (const auto& q : queries) {
          struct Hit {
            std::int32_t j;
            double d[3], r2;
          };
          std::vector<Hit> hits;
          cells.for_each_within(q[0], q[1], q[2],
                                [&](std::int32_t j, double dx, double dy, double dz, double r2) {
                                  hits.push_back({j, {dx, dy, dz}, r2});
                                });
          std::set<int> found, expected;
          for (const Hit& h : hits) {
            CHECK(found.insert(h.j).second); // each node once
            const auto i = std::size_t(ids[std::size_t(h.j)]);
            double e[3] = {q[0] - b.nodes().x[i], q[1] - b.nodes().y[i], q[2] - b.nodes().z[i]};
            minimum_image(box, e[0], e[1], e[2]);
            for (int d = 0; d < 3; ++d)
              CHECK(h.d[d] == Approx(e[d]).margin(1e-12)); // the minimum image
            CHECK(h.r2 == h.d[0] * h.d[0] + h.d[1] * h.d[1] + h.d[2] * h.d[2]);
          }
          for (std::size_t j = 0; j < ids.size(); ++j) {
            const auto i = std::size_t(ids[j]);
            // Every image within two periods, independently of minimum_image().
            double best = 1e300;
            for (int kx = -8; kx <= 8; ++kx)
              for (int ky = -8; ky <= 8; ++ky)
                for (int kz = z_periodic ? -4 : 0; kz <= (z_periodic ? 4 : 0); ++kz) {
                  const double dx = q[0] - b.nodes().x[i] - kx * L[0];
                  const double dy = q[1] - b.nodes().y[i] - ky * L[1];
                  const double dz = q[2] - b.nodes().z[i] - kz * L[2];
                  best = std::min(best, dx * dx + dy * dy + dz * dz);
                }
            if (best < rc * rc * (1 - 1e-12)) expected.insert(int(j));
            if (best > rc * rc * (1 + 1e-12)) CHECK(found.count(int(j)) == 0);
          }
          for (int j : expected)
            CHECK(found.count(j) == 1);
        }
      }
  // A period shorter than twice the cut-off has no unique minimum image.
  CellList cells;
  cells.set_period(box_of(7.0, 16.0));
  CHECK_THROWS_AS(cells.build(b.nodes(), b.adhesive_nodes(), 4.0), Error);
}

TEST_CASE("minimum_image, image_of and one_copy_per_site") {
  CHECK(minimum_image(49.5, 50.0) == -0.5);
  CHECK(minimum_image(-30.0, 50.0) == 20.0);
  CHECK(minimum_image(3.25, 50.0) == 3.25); // bit for bit inside half a period
  CHECK(minimum_image(3.25, 0.0) == 3.25);  // no period
  CHECK(image_of(59.0, 0.5, 50.0) == 50.5);
  CHECK(image_of(9.0, 0.5, 50.0) == 0.5);
  // 52 x 34 nodes from -0.5 over a 50 x 32 period: the rows x = 49.5, 50.5 and y = 31.5, 32.5
  // are images of x = -0.5, 0.5 and y = -0.5, 0.5.
  PointBody s("substrate");
  add_layer(s, 52, 34, -0.5, 0.0);
  const auto kept = one_copy_per_site(s.nodes(), s.adhesive_nodes(), box_of(50, 32));
  CHECK(kept.size() == 50 * 32);
  std::set<std::pair<long, long>> sites;
  for (std::int32_t i : kept) {
    const double x = s.nodes().x[std::size_t(i)], y = s.nodes().y[std::size_t(i)];
    CHECK(x < 49.5);
    CHECK(y < 31.5);
    sites.insert(
        {std::lround(x - 50 * std::floor(x / 50)), std::lround(y - 32 * std::floor(y / 32))});
  }
  CHECK(sites.size() == kept.size());
  // Without a period every node is kept; a narrower body keeps all its nodes.
  CHECK(one_copy_per_site(s.nodes(), s.adhesive_nodes(), PeriodicBox{}).size() == 52 * 34);
  CHECK(one_copy_per_site(s.nodes(), s.adhesive_nodes(), box_of(60, 40)).size() == 52 * 34);
}

TEST_CASE("bell: a pair across the x seam bonds at its minimum-image length and pulls across") {
  for (const BondReference ref : {BondReference::paper, BondReference::tether}) {
    BellParams p = frozen();
    p.bond_reference = ref; // tether: the scalar step of the model options
    Scene s(p);
    s.a.add(49.8, 5.0, 3.5);
    s.b.add(0.3, 5.0, 0.0);
    s.bind(box_of(50, 32));
    s.bell.form_all_bonds();
    REQUIRE(s.bell.bond_count() == 1);
    const double dx = -0.5, dz = 3.5, r = std::hypot(dx, dz); // minimum image of x_a - x_b
    if (ref == BondReference::tether) CHECK(s.bell.bond_rest_length()[0] == Approx(r));
    s.step(0);
    REQUIRE(s.bell.bond_count() == 1);
    const BellBond bond(p);
    const double rest = ref == BondReference::tether ? r : p.l_eq;
    const double f = bond.repulsion.force(r) - p.kappa * (r - rest); // along x_a - x_b
    CHECK(s.a.nodes().fx[0] == Approx(f * dx / r).epsilon(1e-12));
    CHECK(s.a.nodes().fz[0] == Approx(f * dz / r).epsilon(1e-12));
    CHECK(s.b.nodes().fx[0] == Approx(-f * dx / r).epsilon(1e-12));
    if (ref == BondReference::paper) {
      // Attractive: the capsule node is pulled towards +x, across the seam at x = 50.
      CHECK(f < 0);
      CHECK(s.a.nodes().fx[0] > 0);
      CHECK(s.bell.energy() == Approx(bond.energy(r) + bond.repulsion.energy(r)).epsilon(1e-12));
    }
    Observables obs;
    s.bell.observe(obs);
    const auto value = [&](const std::string& name) {
      for (std::size_t k = 0; k < obs.names().size(); ++k)
        if (obs.names()[k] == name) return obs.values()[k];
      FAIL("no observable " << name);
      return 0.0;
    };
    CHECK(value("mean_bond_length") == Approx(r));
    CHECK(value("pairs_in_range") == 1.0);
    // The contact centre is the anchor's image next to the capsule: x = 50.3, not 0.3.
    CHECK(value("contact_x") == Approx(50.3));
    EventTable snap;
    s.bell.snapshot(snap);
    REQUIRE(snap.rows.size() == snap.columns.size());
    CHECK(snap.rows[3] == Approx(r)); // length
    // Stretched beyond r_cut across the seam: the spring alone, still the minimum image.
    s.a.set_position(0, 49.8, 5.0, 5.0);
    s.step(1);
    REQUIRE(s.bell.bond_count() == 1);
    const double r2 = std::hypot(dx, 5.0);
    CHECK(s.a.nodes().fx[0] == Approx(-p.kappa * (r2 - rest) * dx / r2).epsilon(1e-12));
    CHECK(s.a.nodes().fx[0] > 0);
  }
}

TEST_CASE("bell: the capsule one period away has the same pairs, forces and energy") {
  // Substrate 22 x 12 nodes over a 20 x 10 period; a cap on the corner of the seams.
  const double Lx = 20, Ly = 10;
  for (const bool options : {false, true}) {
    struct Run {
      std::vector<std::pair<std::int32_t, std::int32_t>> bonds;
      std::vector<double> fa, fb;
      double energy;
      std::size_t pairs;
    };
    const auto run = [&](double shift_x, double shift_y, bool stochastic) {
      BellParams p = stochastic ? BellParams{} : frozen();
      if (stochastic) p.k_on = 0.05;
      if (options) p.neighbour_interval = 2;
      Scene s(p);
      add_layer(s.b, 22, 12, -0.5, 0.0);
      add_cap(s.a, 19.6 + shift_x, 9.7 + shift_y, 2.0);
      s.bind(box_of(Lx, Ly));
      if (!stochastic) s.bell.form_all_bonds();
      for (int t = 0; t < 6; ++t)
        s.step(t);
      Run out;
      for (std::size_t k = 0; k < s.bell.bond_count(); ++k)
        out.bonds.push_back({s.bell.bond_nodes_a()[k], s.bell.bond_nodes_b()[k]});
      for (const NodeSet* n : {&s.a.nodes(), &s.b.nodes()})
        for (std::size_t i = 0; i < n->size(); ++i)
          for (double v : {n->fx[i], n->fy[i], n->fz[i]})
            (n == &s.a.nodes() ? out.fa : out.fb).push_back(v);
      out.energy = s.bell.energy();
      out.pairs = std::size_t(s.bell.pairs_in_range());
      return out;
    };
    for (const bool stochastic : {false, true}) {
      const Run ref = run(0, 0, stochastic);
      REQUIRE(ref.bonds.size() > 20);
      for (const auto& [sx, sy] :
           {std::pair{Lx, 0.0}, std::pair{0.0, -Ly}, std::pair{-2 * Lx, Ly}}) {
        INFO("shift " << sx << ", " << sy << (stochastic ? " stochastic" : " frozen"));
        const Run moved = run(sx, sy, stochastic);
        CHECK(moved.bonds == ref.bonds);
        CHECK(moved.pairs == ref.pairs);
        CHECK(moved.energy == Approx(ref.energy).epsilon(1e-10));
        REQUIRE(moved.fa.size() == ref.fa.size());
        for (std::size_t k = 0; k < ref.fa.size(); ++k)
          CHECK(moved.fa[k] == Approx(ref.fa[k]).margin(1e-16));
        for (std::size_t k = 0; k < ref.fb.size(); ++k)
          CHECK(moved.fb[k] == Approx(ref.fb[k]).margin(1e-16));
      }
    }
  }
}

TEST_CASE("bell: over a substrate wider than the period each site is seen once") {
  // 52 x 34 nodes over the 50 x 32 period (the demo box): a capsule node at the seams has as
  // many candidate pairs as one in the interior, and its bonds anchor at distinct sites.
  const auto pairs_at = [](double x, double y, std::vector<std::int32_t>* anchors) {
    Scene s(frozen());
    add_layer(s.b, 52, 34, -0.5, 0.0);
    s.a.add(x, y, 1.7);
    s.bind(box_of(50, 32));
    s.bell.form_all_bonds();
    if (anchors) anchors->assign(s.bell.bond_nodes_b().begin(), s.bell.bond_nodes_b().end());
    s.step(0);
    return s.bell.pairs_in_range();
  };
  const std::int64_t interior = pairs_at(25.1, 16.2, nullptr);
  REQUIRE(interior > 30);
  // (The same offsets from the lattice as the interior position, so the same pair count.)
  for (const auto& [x, y] : {std::pair{49.1, 16.2}, std::pair{0.1, 16.2}, std::pair{50.1, 31.2},
                             std::pair{-0.9, 0.2}, std::pair{99.1, -15.8}}) {
    INFO("capsule node at " << x << ", " << y);
    std::vector<std::int32_t> anchors;
    CHECK(pairs_at(x, y, &anchors) == interior);
    CHECK(std::int64_t(anchors.size()) == interior);
    CHECK(std::set<std::int32_t>(anchors.begin(), anchors.end()).size() == anchors.size());
  }
}

TEST_CASE("bell: a period shorter than 2 (r_cut + skin) is rejected at bind") {
  Scene s(BellParams{});
  s.a.add(0, 0, 1);
  s.b.add(0, 0, 0);
  s.bell.set_period(box_of(50, 7.5));
  CHECK_THROWS_AS(s.bell.bind(s.a, s.b), ConfigError);
  BellParams listed{};
  listed.neighbour_interval = 5;
  listed.neighbour_skin = 1.5; // r_cut + skin = 5.5 > 5
  Scene t(listed);
  t.a.add(0, 0, 1);
  t.b.add(0, 0, 0);
  t.bell.set_period(box_of(10, 32));
  CHECK_THROWS_WITH(t.bell.bind(t.a, t.b), Catch::Contains("neighbour_skin"));
  t.bell.set_period(box_of(11, 32));
  CHECK_NOTHROW(t.bell.bind(t.a, t.b));
}

TEST_CASE("bell in a periodic box: 1 and 3 threads give the same bonds and forces, bit for bit") {
  for (const bool options : {false, true}) {
    const auto run = [&](int threads) {
      BellParams p{};
      p.k_on = 0.05;
      if (options) p.bond_reference = BondReference::tether;
      Scene s(p);
      add_layer(s.b, 22, 12, -0.5, 0.0);
      for (int k = 0; k < 6; ++k) // caps on the seams and in the interior: many chunks
        add_cap(s.a, 19.6 - 3.3 * k, 9.7 - 1.7 * k, 2.0);
      s.bind(box_of(20, 10));
      std::vector<double> out;
      for (int t = 0; t < 8; ++t)
        s.step(t, threads);
      for (const NodeSet* n : {&s.a.nodes(), &s.b.nodes()})
        for (std::size_t i = 0; i < n->size(); ++i)
          out.insert(out.end(), {n->fx[i], n->fy[i], n->fz[i]});
      out.push_back(s.bell.energy());
      for (std::size_t k = 0; k < s.bell.bond_count(); ++k)
        out.insert(out.end(), {double(s.bell.bond_nodes_a()[k]), double(s.bell.bond_nodes_b()[k]),
                               s.bell.bond_hazard_left()[k]});
      return out;
    };
    const std::vector<double> one = run(1);
    CHECK(one.size() > 600);
    CHECK(run(3) == one);
  }
}
