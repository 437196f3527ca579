// The vectorised pair kernels of the Bell model (src/bell_kernels.hpp) against the scalar
// bond physics BellBond (eqs. 2-6) and against plain loops: pair by pair, with bonded,
// unbonded, stretched and padding lanes, for both repulsion settings.
#include "bell_kernels.hpp"

#include <capsim/adhesion/bell.hpp>
#include <capsim/core/rng.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

using namespace capsim;
using namespace capsim::adhesion;
namespace bk = capsim::adhesion::bell_kernels;

namespace {
double hash01(std::uint64_t k) {
  return CounterRng(2024, streams::user).uniform(0, k);
}

// Per-pair arrays with room for the padding and the kernels' slack.
struct Pairs {
  std::size_t cap;
  std::vector<std::int32_t> jb, j, bond, tmp_slot;
  std::vector<double> dx, dy, dz, r2, h, tmp_r2;
  explicit Pairs(std::size_t n)
      : cap(n + bk::kLanes + bk::kSlack), jb(cap), j(cap), bond(cap), tmp_slot(cap), dx(cap),
        dy(cap), dz(cap), r2(cap), h(cap), tmp_r2(cap) {}
  bk::PairArrays view() {
    return {jb.data(), j.data(),  bond.data(), dx.data(),       dy.data(),
            dz.data(), r2.data(), h.data(),    tmp_slot.data(), tmp_r2.data()};
  }
};

// n pairs of one capsule node with distances in (0.3, 3.9) dx: every third one bonded.
struct NodePairs {
  std::size_t n, n_pad;
  std::int32_t pad_jb;
  Pairs p;
  std::vector<std::int32_t> slot; // per substrate-local index: bond index, or -1
  std::vector<double> h_old;      // remaining hazards of the node's bonds
  NodePairs(std::size_t n_, std::int32_t substrate_nodes)
      : n(n_), n_pad((n_ + bk::kLanes - 1) / bk::kLanes * bk::kLanes), pad_jb(substrate_nodes),
        p(n_), slot(std::size_t(substrate_nodes) + 1, -1) {
    for (std::size_t q = 0; q < n; ++q) {
      const double r = 0.3 + 3.6 * hash01(4 * q), th = 3.14159 * hash01(4 * q + 1),
                   ph = 6.28318 * hash01(4 * q + 2);
      p.dx[q] = r * std::sin(th) * std::cos(ph);
      p.dy[q] = r * std::sin(th) * std::sin(ph);
      p.dz[q] = r * std::cos(th);
      p.r2[q] = p.dx[q] * p.dx[q] + p.dy[q] * p.dy[q] + p.dz[q] * p.dz[q];
      p.jb[q] = std::int32_t(3 * q + 1);
      p.j[q] = std::int32_t(1000 + 3 * q + 1);
      if (q % 3 == 0) {
        slot[std::size_t(p.jb[q])] = std::int32_t(h_old.size());
        // Small remaining hazards, so that some bonds break in this step.
        h_old.push_back(q % 9 == 0 ? 1e-6 : 0.5 + hash01(4 * q + 3));
      }
    }
    bk::pad_pairs(p.view(), n, n_pad, pad_jb);
  }
};
} // namespace

TEST_CASE("evaluate_pairs: forces, energy and hazards pair by pair as BellBond (eqs. 2-4)") {
  for (bool repel_bonded : {true, false}) {
    BellParams params{};
    params.repel_bonded = repel_bonded;
    params.k_off = 0.05; // hazards large enough to matter
    const BellBond b(params);
    const double dt = 2.0;
    const bk::PairLaw law(b, repel_bonded, std::log(dt));
    for (std::size_t n : {std::size_t(1), std::size_t(16), std::size_t(37)}) {
      NodePairs np(n, 200);
      std::vector<double> ox(np.n_pad), oy(np.n_pad), oz(np.n_pad);
      const bk::PairTotals t =
          bk::evaluate_pairs(law, np.slot.data(), np.h_old.data(), np.p.view(), np.n_pad, np.pad_jb,
                             ox.data(), oy.data(), oz.data());
      double fx = 0, fy = 0, fz = 0, energy = 0, length = 0;
      for (std::size_t q = 0; q < n; ++q) {
        const Pairs& p = np.p;
        const double r = std::sqrt(p.r2[q]);
        const std::int32_t k = np.slot[std::size_t(p.jb[q])];
        const bool bonded = k >= 0;
        CHECK(p.bond[q] == k);
        // Radial force on the capsule node (positive: away from the substrate node).
        const double w = bonded ? (repel_bonded ? 1.0 : 0.0) : 1.0;
        const double f = w * b.repulsion.force(r) + (bonded ? b.force(r) : 0.0);
        const double g = f / r;
        CHECK(ox[q] == Approx(-g * p.dx[q]).epsilon(1e-13).margin(1e-24));
        CHECK(oy[q] == Approx(-g * p.dy[q]).epsilon(1e-13).margin(1e-24));
        CHECK(oz[q] == Approx(-g * p.dz[q]).epsilon(1e-13).margin(1e-24));
        fx += g * p.dx[q];
        fy += g * p.dy[q];
        fz += g * p.dz[q];
        energy += w * b.repulsion.energy(r) + (bonded ? b.energy(r) : 0.0);
        length += bonded ? r : 0.0;
        if (bonded)
          CHECK(p.h[q] ==
                Approx(np.h_old[std::size_t(k)] - b.k_r(r) * dt).epsilon(1e-12).margin(1e-15));
      }
      for (std::size_t q = n; q < np.n_pad; ++q) { // padding: no force, no bond
        CHECK(ox[q] == 0.0);
        CHECK(np.p.bond[q] == -1);
      }
      CHECK(t.fx == Approx(fx).epsilon(1e-12).margin(1e-22));
      CHECK(t.fy == Approx(fy).epsilon(1e-12).margin(1e-22));
      CHECK(t.fz == Approx(fz).epsilon(1e-12).margin(1e-22));
      CHECK(t.energy == Approx(energy).epsilon(1e-12));
      CHECK(t.length == Approx(length).epsilon(1e-14));
    }
  }
}

TEST_CASE("partition_pairs: survivors, free pairs, ruptures and midpoints as a plain loop") {
  BellParams params{};
  params.k_off = 0.05;
  const BellBond b(params);
  const bk::PairLaw law(b, true, 0.0);
  NodePairs np(53, 200);
  std::vector<double> ox(np.n_pad), oy(np.n_pad), oz(np.n_pad);
  bk::evaluate_pairs(law, np.slot.data(), np.h_old.data(), np.p.view(), np.n_pad, np.pad_jb,
                     ox.data(), oy.data(), oz.data());
  const double px = 3.25, py = -1.5;
  const std::size_t room = np.n_pad + bk::kSlack;
  std::vector<std::int32_t> out_jb(room), out_j(room), free_q(room), broke;
  std::vector<double> out_h(room);
  const bk::Partition part = bk::partition_pairs(
      np.p.view(), np.n, np.n_pad, px, py, out_jb.data(), out_j.data(), out_h.data(), free_q.data(),
      [&](std::size_t q) { broke.push_back(std::int32_t(q)); });
  std::vector<std::int32_t> want_jb, want_j, want_free, want_broke;
  std::vector<double> want_h;
  double mx = 0, my = 0;
  std::size_t matched = 0;
  for (std::size_t q = 0; q < np.n; ++q) {
    const Pairs& p = np.p;
    if (p.bond[q] < 0) {
      want_free.push_back(std::int32_t(q));
      continue;
    }
    ++matched;
    mx += px - 0.5 * p.dx[q];
    my += py - 0.5 * p.dy[q];
    if (p.h[q] > 0) {
      want_jb.push_back(p.jb[q]);
      want_j.push_back(p.j[q]);
      want_h.push_back(p.h[q]);
    } else {
      want_broke.push_back(std::int32_t(q));
    }
  }
  REQUIRE(!want_broke.empty()); // the fixture has bonds that break and bonds that survive
  REQUIRE(!want_jb.empty());
  CHECK(part.matched == matched);
  REQUIRE(part.kept == want_jb.size());
  REQUIRE(part.free == want_free.size());
  CHECK(std::vector<std::int32_t>(out_jb.begin(), out_jb.begin() + long(part.kept)) == want_jb);
  CHECK(std::vector<std::int32_t>(out_j.begin(), out_j.begin() + long(part.kept)) == want_j);
  CHECK(std::vector<double>(out_h.begin(), out_h.begin() + long(part.kept)) == want_h);
  CHECK(std::vector<std::int32_t>(free_q.begin(), free_q.begin() + long(part.free)) == want_free);
  CHECK(broke == want_broke);
  CHECK(part.mid_x == Approx(mx).epsilon(1e-14));
  CHECK(part.mid_y == Approx(my).epsilon(1e-14));
}

TEST_CASE("scan_row: the candidate pairs of a query are those of CellList::for_each_within") {
  // A jittered 12 x 9 x 2 block of substrate nodes, queries above and inside it.
  NodeSet nodes;
  std::vector<std::int32_t> ids;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 12; ++x) {
        const auto k = std::uint64_t(nodes.x.size());
        nodes.x.push_back(x + 0.2 * hash01(3 * k));
        nodes.y.push_back(y + 0.2 * hash01(3 * k + 1));
        nodes.z.push_back(-z + 0.2 * hash01(3 * k + 2));
        ids.push_back(std::int32_t(k));
      }
  nodes.fx.assign(nodes.x.size(), 0.0);
  nodes.fy = nodes.fx;
  nodes.fz = nodes.fx;
  const double rc = 4.0;
  CellList cells;
  REQUIRE(cells.build(nodes, ids, rc, 2) == -1);
  Pairs p(nodes.x.size());
  for (int k = 0; k < 20; ++k) {
    const double px = -2 + 16 * hash01(1000 + 3 * std::uint64_t(k)),
                 py = -2 + 13 * hash01(1001 + 3 * std::uint64_t(k)),
                 pz = -1 + 4 * hash01(1002 + 3 * std::uint64_t(k));
    std::size_t n = 0;
    cells.for_each_row(px, py, pz,
                       [&](std::size_t s0, std::size_t s1, double qx, double qy, double qz) {
                         n = bk::scan_row(cells, qx, qy, qz, rc * rc, s0, s1, n, p.view());
                       });
    std::vector<std::int32_t> want;
    std::vector<double> want_r2;
    cells.for_each_within(px, py, pz, [&](std::int32_t jb, double, double, double, double r2) {
      want.push_back(jb);
      want_r2.push_back(r2);
    });
    REQUIRE(n == want.size());
    for (std::size_t q = 0; q < n; ++q) {
      CHECK(p.jb[q] == want[q]);
      CHECK(p.j[q] == ids[std::size_t(want[q])]);
      CHECK(p.r2[q] == Approx(want_r2[q]).epsilon(1e-15));
      CHECK(p.dx[q] == px - nodes.x[std::size_t(p.j[q])]);
    }
  }
}

TEST_CASE("substrate forces in (x, y, z, 0) rows: the same sums as the scalar loop") {
  // 11 nodes (two groups of 4 and a remainder), contiguous ids 5..15 and scattered ids.
  NodeSet nodes;
  nodes.fx.resize(40);
  nodes.fy.resize(40);
  nodes.fz.resize(40);
  for (std::size_t k = 0; k < 40; ++k) {
    nodes.fx[k] = hash01(5000 + k) - 0.5;
    nodes.fy[k] = hash01(6000 + k) - 0.5;
    nodes.fz[k] = hash01(7000 + k) - 0.5;
  }
  std::vector<std::int32_t> contiguous(11), scattered(11);
  for (std::size_t k = 0; k < 11; ++k) {
    contiguous[k] = std::int32_t(5 + k);
    scattered[k] = std::int32_t((7 * k + 3) % 40);
  }
  for (bool is_contiguous : {true, false}) {
    const std::vector<std::int32_t>& ids = is_contiguous ? contiguous : scattered;
    std::vector<double> acc(4 * ids.size(), -1.0);
    bk::soa_to_aos(nodes, ids, is_contiguous, acc.data());
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const auto j = std::size_t(ids[k]);
      CHECK(acc[4 * k] == nodes.fx[j]);
      CHECK(acc[4 * k + 1] == nodes.fy[j]);
      CHECK(acc[4 * k + 2] == nodes.fz[j]);
      CHECK(acc[4 * k + 3] == 0.0);
    }
    // 9 pair forces onto distinct local indices, added as rows and as three scalar sums.
    const std::int32_t jb[9] = {3, 0, 10, 7, 1, 4, 9, 2, 6};
    double fx[9], fy[9], fz[9];
    for (std::size_t q = 0; q < 9; ++q) {
      fx[q] = hash01(8000 + q) * 1e-7;
      fy[q] = -hash01(8100 + q) * 1e-7;
      fz[q] = hash01(8200 + q) * 3e-7;
    }
    std::vector<double> want = acc;
    for (std::size_t q = 0; q < 9; ++q) {
      want[4 * std::size_t(jb[q])] += fx[q];
      want[4 * std::size_t(jb[q]) + 1] += fy[q];
      want[4 * std::size_t(jb[q]) + 2] += fz[q];
    }
    bk::add_forces_aos(acc.data(), jb, fx, fy, fz, 9);
    CHECK(acc == want);
    NodeSet out = nodes;
    bk::aos_to_soa(acc.data(), ids, is_contiguous, out);
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const auto j = std::size_t(ids[k]);
      CHECK(out.fx[j] == acc[4 * k]);
      CHECK(out.fy[j] == acc[4 * k + 1]);
      CHECK(out.fz[j] == acc[4 * k + 2]);
    }
  }
}
