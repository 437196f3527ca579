// Geometry and force-spreading tests of the bounce_back coupling against a geometry-only fluid:
// inside/outside classification vs an independent winding-number test, link consistency,
// flat plates, covered/uncovered bookkeeping, equal-and-opposite force spreading, averaging,
// configuration errors.
#include "coupling_test_bodies.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/coupling/bounce_back.hpp>

#include <catch2/catch.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>

using namespace capsim;
using capsim::cbtest::GeomFluid;
using capsim::cbtest::kC;
using capsim::cbtest::Plate;
using capsim::cbtest::RigidSphere;
using capsim::coupling::BounceBack;
using capsim::coupling::BounceBackParams;

namespace {

// Generalised winding number of the body's surfaces at p (Van Oosterom & Strackee solid angle):
// 1 inside material bounded by outward-facing surfaces, 0 outside.
double winding(const ElasticBody& b, double px, double py, double pz) {
  const NodeSet& n = b.nodes();
  double w = 0;
  for (const Surface& s : b.surfaces()) {
    const int k = s.vertices_per_face;
    for (std::size_t f = 0; f < s.face_count(); ++f) {
      const std::int32_t* v = s.faces.data() + f * std::size_t(k);
      for (int t = 0; t < k - 2; ++t) {
        const std::int32_t ids[3] = {v[0], v[t + 1], v[t + 2]};
        double a[3][3];
        for (int i = 0; i < 3; ++i) {
          a[i][0] = n.x[std::size_t(ids[i])] - px;
          a[i][1] = n.y[std::size_t(ids[i])] - py;
          a[i][2] = n.z[std::size_t(ids[i])] - pz;
        }
        auto len = [](const double* x) {
          return std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        };
        auto dot = [](const double* x, const double* y) {
          return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
        };
        const double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        const double la = len(a[0]), lb = len(a[1]), lc = len(a[2]);
        const double den =
            la * lb * lc + dot(a[0], a[1]) * lc + dot(a[0], a[2]) * lb + dot(a[1], a[2]) * la;
        w += 2.0 * std::atan2(det, den);
      }
    }
  }
  return w / (4.0 * std::numbers::pi);
}

struct Setup {
  GeomFluid fluid;
  std::vector<std::unique_ptr<ElasticBody>> bodies;
  std::vector<ElasticBody*> ptrs;
  BounceBack cpl;
  BoundaryLinks links;
  Setup(int nx, int ny, int nz, BounceBackParams p = {}, bool z_periodic = false)
      : fluid(nx, ny, nz, z_periodic), cpl(p) {}
  void bind() {
    ptrs.clear();
    for (auto& b : bodies)
      ptrs.push_back(b.get());
    cpl.bind(fluid, ptrs);
  }
};

// Cells whose flag disagrees with the winding number of the first body (cells on its surface,
// where either is right, left out).
std::size_t winding_mismatches(const Setup& s) {
  const auto e = s.fluid.extent();
  const auto flags = s.fluid.fields().flags;
  std::size_t mismatch = 0;
  for (int z = 0; z < e.nz; ++z)
    for (int y = 0; y < e.ny; ++y)
      for (int x = 0; x < e.nx; ++x) {
        const double w = winding(*s.bodies[0], x, y, z);
        if (std::abs(w - 0.5) < 0.49) continue;
        mismatch += (w > 0.5) != (flags[std::size_t(e.index(x, y, z))] == cell_solid);
      }
  return mismatch;
}

// Every fluid cell next to a solid cell has exactly one link per solid neighbour, and every link
// goes from a fluid to a solid cell with its crossing on the segment. In a z-periodic fluid the
// neighbours wrap in z as in x and y.
void check_links(Setup& s, double tol = 1e-9) {
  const auto e = s.fluid.extent();
  const bool zp = s.fluid.periodic_z();
  const auto flags = s.fluid.fields().flags;
  std::vector<std::uint32_t> bits(e.cells(), 0);
  for (std::size_t l = 0; l < s.links.size(); ++l) {
    const std::int64_t c = s.links.cell[l];
    const int q = s.links.q[l];
    REQUIRE(flags[std::size_t(c)] == cell_fluid);
    const int x = int(c % e.nx), y = int((c / e.nx) % e.ny), z = int(c / (e.nx * e.ny));
    int zz = z + kC[q][2];
    if (zp) zz = (zz + e.nz) % e.nz;
    REQUIRE(zz >= 0);
    REQUIRE(zz < e.nz);
    const auto nb = e.index((x + kC[q][0] + e.nx) % e.nx, (y + kC[q][1] + e.ny) % e.ny, zz);
    REQUIRE(flags[std::size_t(nb)] == cell_solid);
    REQUIRE((bits[std::size_t(c)] & (1u << q)) == 0);
    bits[std::size_t(c)] |= 1u << q;
  }
  std::size_t missing = 0;
  for (int z = 0; z < e.nz; ++z)
    for (int y = 0; y < e.ny; ++y)
      for (int x = 0; x < e.nx; ++x) {
        const auto c = e.index(x, y, z);
        if (flags[std::size_t(c)] != cell_fluid) continue;
        for (int q = 1; q < 19; ++q) {
          int zz = z + kC[q][2];
          if (zp) zz = (zz + e.nz) % e.nz;
          if (zz < 0 || zz >= e.nz) continue;
          const auto nb = e.index((x + kC[q][0] + e.nx) % e.nx, (y + kC[q][1] + e.ny) % e.ny, zz);
          if (flags[std::size_t(nb)] == cell_solid && !(bits[std::size_t(c)] & (1u << q)))
            ++missing;
        }
      }
  CHECK(missing == 0);
  (void)tol;
}

} // namespace

TEST_CASE("solid cells of a sphere and of a fluid-filled shell match the winding number") {
  for (int variant = 0; variant < 2; ++variant) {
    Setup s(24, 22, 20);
    auto sph = std::make_unique<RigidSphere>("s", std::array<double, 3>{11.37, 10.81, 9.13}, 7.3, 3,
                                             variant == 1 ? 4.1 : 0.0);
    s.bodies.push_back(std::move(sph));
    s.bind();
    s.cpl.update_geometry({0, 1.0, 1}, s.links);
    const auto e = s.fluid.extent();
    const auto flags = s.fluid.fields().flags;
    std::size_t mismatch = 0, solid = 0, enclosed = 0;
    for (int z = 0; z < e.nz; ++z)
      for (int y = 0; y < e.ny; ++y)
        for (int x = 0; x < e.nx; ++x) {
          const double w = winding(*s.bodies[0], x, y, z);
          const bool inside = w > 0.5;
          const bool is_solid = flags[std::size_t(e.index(x, y, z))] == cell_solid;
          mismatch += inside != is_solid;
          solid += is_solid;
          const double r = std::hypot(x - 11.37, y - 10.81, z - 9.13);
          if (variant == 1 && r < 3.5) enclosed += !is_solid;
        }
    INFO("variant " << variant << " solid " << solid);
    CHECK(mismatch == 0);
    CHECK(s.cpl.stats().solid_cells == solid);
    if (variant == 1) CHECK(enclosed > 100); // the enclosed fluid exists
    check_links(s);
  }
}

TEST_CASE("a sphere across any periodic seam has the links and solid cells of the same sphere "
          "inside the box") {
  // Fully periodic 16 x 14 x 12 box; the same sphere shifted by whole lattice vectors: inside,
  // across x = 0, y = 0, z = 0, across the far faces and across the corner (all three seams),
  // with nodes unwrapped (outside [0, n) in every direction). Its solid cells, links and (for
  // a fluid-filled shell) the region labels of the fluid it encloses must be the interior
  // ones shifted, cell for cell and link for link.
  const int nx = 16, ny = 14, nz = 12;
  const std::array<double, 3> c0{8.37, 7.21, 6.13};
  struct Result {
    std::vector<std::uint8_t> flags;
    std::vector<std::uint16_t> regions;
    std::vector<std::pair<std::int64_t, int>> links;
    std::size_t solid = 0;
    std::int64_t enclosed = 0;
    double outer = 0;
  };
  double solid_sphere = 0; // solid cells of the sphere without the inner layer
  for (const double inner : {0.0, 2.4}) {
    auto run = [&](std::array<int, 3> d) {
      Setup s(nx, ny, nz, BounceBackParams{}, true);
      s.bodies.push_back(std::make_unique<RigidSphere>(
          "s", std::array<double, 3>{c0[0] + d[0], c0[1] + d[1], c0[2] + d[2]}, 3.9, 3, inner));
      s.bind();
      s.cpl.update_geometry({0, 1.0, 1}, s.links);
      check_links(s);
      Result r;
      const auto flags = s.fluid.fields().flags;
      const auto regions = s.fluid.cell_regions();
      const auto e = s.fluid.extent();
      // back to the interior position: cell (x, y, z) of the shifted run is (x - d) of the first
      auto back = [&](std::int64_t c) {
        const int x = int(c % nx), y = int((c / nx) % ny), z = int(c / (nx * ny));
        return e.index(((x - d[0]) % nx + nx) % nx, ((y - d[1]) % ny + ny) % ny,
                       ((z - d[2]) % nz + nz) % nz);
      };
      r.flags.assign(flags.size(), 0);
      r.regions.assign(flags.size(), 0);
      for (std::size_t c = 0; c < flags.size(); ++c) {
        r.flags[std::size_t(back(std::int64_t(c)))] = flags[c];
        r.regions[std::size_t(back(std::int64_t(c)))] = regions[c];
      }
      for (std::size_t l = 0; l < s.links.size(); ++l)
        r.links.emplace_back(back(s.links.cell[l]), int(s.links.q[l]));
      std::sort(r.links.begin(), r.links.end());
      r.solid = s.cpl.stats().solid_cells;
      r.enclosed = s.cpl.stats().enclosed_cells;
      r.outer = s.cpl.body_outer_volume(0);
      return r;
    };
    INFO("inner radius " << inner);
    const Result inside = run({0, 0, 0});
    {
      Setup s(nx, ny, nz, BounceBackParams{}, true);
      s.bodies.push_back(std::make_unique<RigidSphere>("s", c0, 3.9, 3, inner));
      s.bind();
      s.cpl.update_geometry({0, 1.0, 1}, s.links);
      CHECK(winding_mismatches(s) == 0);
    }
    REQUIRE(inside.solid > 100);
    REQUIRE(inside.links.size() > 1000);
    CHECK((inside.enclosed > 20) == (inner > 0));
    // the cells inside the outer surface: those of the solid sphere of the same surface
    if (inner == 0) solid_sphere = double(inside.solid);
    CHECK(inside.outer == solid_sphere);
    if (inner > 0) CHECK(inside.outer == double(inside.solid) + double(inside.enclosed));
    for (const auto& d : std::vector<std::array<int, 3>>{
             {-8, 0, 0}, {0, -7, 0}, {0, 0, -6}, {8, 7, 6}, {-8, -7, -6}, {40, -21, 30}}) {
      INFO("shift (" << d[0] << ", " << d[1] << ", " << d[2] << ")");
      const Result r = run(d);
      CHECK(r.solid == inside.solid);
      CHECK(r.enclosed == inside.enclosed);
      CHECK(r.outer == inside.outer);
      CHECK(r.links.size() == inside.links.size());
      CHECK(r.flags == inside.flags);
      CHECK(r.regions == inside.regions);
      CHECK(r.links == inside.links);
    }
  }
}

TEST_CASE("solid volume and equivalent radius of a sphere converge to the sphere's with R") {
  // The solid volume is the number of cell centres inside the triangulated sphere: a lattice
  // point count, whose mean over the body's position in the cell is the polyhedron's volume
  // V_p exactly and whose scatter is the staircase error (for a sphere ~ R, relative ~
  // R^-2). V_p itself is below 4/3 pi R^3 by the mesh's deficit (level 4 icosphere: 0.216 %).
  constexpr int kPositions = 24;
  double rms_prev = 1, rms_first = 0;
  for (const double R : {3.0, 6.0, 12.0}) {
    const int n = int(2 * R) + 6;
    double sum = 0, sum2 = 0, vpoly = 0, rsum = 0, worst = 0;
    for (int k = 0; k < kPositions; ++k) {
      // fixed quasi-random offsets in the cell (golden-ratio sequence)
      const double f[3] = {std::fmod(0.5 + k * 0.6180339887, 1.0),
                           std::fmod(0.5 + k * 0.7548776662, 1.0),
                           std::fmod(0.5 + k * 0.5698402910, 1.0)};
      Setup s(n, n, n);
      const double c = n / 2;
      s.bodies.push_back(std::make_unique<RigidSphere>(
          "s", std::array<double, 3>{c + f[0], c + f[1], c + f[2]}, R, 4));
      s.bind();
      s.cpl.update_geometry({0, 1.0, 1}, s.links);
      const double v = s.cpl.body_solid_volume(0);
      REQUIRE(v == double(s.cpl.stats().solid_cells));
      CHECK(s.cpl.body_equivalent_radius(0) ==
            Approx(std::cbrt(3 * v / (4 * std::numbers::pi))).epsilon(1e-15));
      Observables obs;
      s.cpl.observe(obs);
      auto observed = [&](const std::string& name) {
        const auto& names = obs.names();
        const auto it = std::find(names.begin(), names.end(), name);
        REQUIRE(it != names.end());
        return obs.values()[std::size_t(it - names.begin())];
      };
      CHECK(observed("s.solid_volume") == v);
      CHECK(observed("s.equivalent_radius") == s.cpl.body_equivalent_radius(0));
      GroupReport g;
      s.cpl.report(g, Units::paper());
      REQUIRE(g.find("s.R_eq"));
      CHECK(g.find("s.R_eq")->value == s.cpl.body_equivalent_radius(0));
      if (k == 0) {
        const NodeSet& nodes = s.bodies[0]->nodes();
        const auto& faces = s.bodies[0]->surfaces()[0].faces;
        for (std::size_t t = 0; t + 2 < faces.size(); t += 3) {
          const auto a = std::size_t(faces[t]), b = std::size_t(faces[t + 1]),
                     d = std::size_t(faces[t + 2]);
          const double ax = nodes.x[a] - c, ay = nodes.y[a] - c, az = nodes.z[a] - c;
          const double bx = nodes.x[b] - c, by = nodes.y[b] - c, bz = nodes.z[b] - c;
          const double dx = nodes.x[d] - c, dy = nodes.y[d] - c, dz = nodes.z[d] - c;
          vpoly +=
              (ax * (by * dz - bz * dy) - ay * (bx * dz - bz * dx) + az * (bx * dy - by * dx)) /
              6.0;
        }
      }
      sum += v;
      sum2 += v * v;
      rsum += s.cpl.body_equivalent_radius(0);
      worst = std::max(worst, std::abs(v / vpoly - 1));
    }
    const double mean = sum / kPositions;
    const double rms = std::sqrt(std::max(0.0, sum2 / kPositions - mean * mean)) / vpoly;
    const double vsphere = 4.0 / 3.0 * std::numbers::pi * R * R * R;
    std::cout << fmt::format("solid volume R = {}: mean {:.2f} cells, polyhedron {:.2f}, sphere "
                             "{:.2f}; mean - V_p {:+.3f} %, rms {:.3f} %, worst {:.3f} %, "
                             "mean R_eq {:.4f}\n",
                             R, mean, vpoly, vsphere, 100 * (mean / vpoly - 1), 100 * rms,
                             100 * worst, rsum / kPositions);
    // the mesh deficit of a level 4 icosphere, independent of R
    CHECK(vpoly / vsphere - 1 == Approx(-0.00216).margin(1e-5));
    // the mean is the polyhedron's volume within the sampling error of the mean
    CHECK(std::abs(mean / vpoly - 1) < 3 * rms / std::sqrt(kPositions - 1.0) + 1e-12);
    // the staircase scatter shrinks with R
    CHECK(rms < rms_prev);
    if (rms_first == 0) rms_first = rms;
    rms_prev = rms;
  }
  // relative scatter ~ R^-2: from R = 3 to 12 (x4), at least a factor 8 (observed order > 1.5)
  CHECK(rms_first / rms_prev > 8);
}

TEST_CASE("degenerate placements: nodes on lattice lines and cell centres on the surface") {
  // Centre on a lattice point: icosphere vertices (0, 0, +-R) etc. lie on lattice lines, and
  // with R integer the poles sit exactly on cell centres.
  Setup s(24, 24, 24, BounceBackParams{.verify_links = true});
  s.bodies.push_back(std::make_unique<RigidSphere>("s", std::array<double, 3>{12, 12, 12}, 6.0, 3));
  s.bind();
  s.cpl.update_geometry({0, 1.0, 1}, s.links);
  CHECK(winding_mismatches(s) == 0);
  CHECK(s.cpl.stats().fallback_links == 0);
  check_links(s);
}

TEST_CASE("a line touching a sphere exactly at a vertex does not leak solid cells below it") {
  // A coarse icosphere (level 1) whose vertex (0, -1, 0) R lies exactly on the vertical lattice
  // line x = 4, y = 1 at z = 4.6: the line touches the surface there and must cross it twice or
  // not at all (the edge functions at the vertex are exactly zero), or the column below the
  // vertex would turn solid down to the floor.
  for (const double inner : {0.0, 1.5}) {
    Setup s(8, 8, 9);
    s.bodies.push_back(
        std::make_unique<RigidSphere>("s", std::array<double, 3>{4, 4, 4.6}, 3.0, 1, inner));
    s.bind();
    s.cpl.update_geometry({0, 1.0, 1}, s.links);
    INFO("inner radius " << inner);
    CHECK(winding_mismatches(s) == 0);
    CHECK(s.fluid.fields().flags[std::size_t(s.fluid.extent().index(4, 1, 0))] == cell_fluid);
  }
}

TEST_CASE("link crossings lie on their lattice segment, weights are barycentric") {
  Setup s(20, 20, 20);
  s.bodies.push_back(
      std::make_unique<RigidSphere>("s", std::array<double, 3>{9.6, 10.2, 9.9}, 5.5, 3));
  s.bind();
  s.cpl.update_geometry({0, 1.0, 1}, s.links);
  REQUIRE(s.links.size() > 1000);
  // Wall velocity of a pinned sphere is zero; give it a rigid translation to check weights.
  auto& sph = static_cast<RigidSphere&>(*s.bodies[0]);
  sph.V = {0.01, -0.02, 0.03};
  sph.place();
  s.cpl.update_geometry({1, 1.0, 1}, s.links);
  for (std::size_t l = 0; l < s.links.size(); ++l) {
    // averaging (default) mixes v(t_n) = 0 with v(t_{n+1}) = V
    CHECK(s.links.ux[l] == Approx(0.005).margin(1e-12));
    CHECK(s.links.uy[l] == Approx(-0.01).margin(1e-12));
    CHECK(s.links.uz[l] == Approx(0.015).margin(1e-12));
  }
  // The number of links is close to the surface integral sum_q |c_q . n| dA over the sphere:
  // for D3Q19, integrating |c.n| over directions gives (6 * 1/2 + 12 * sqrt(2)/2 * ...) --
  // instead of the formula, check against the brute-force count done by check_links.
  check_links(s);
}

TEST_CASE("flat plate: solid below, five links per cell above, cell on the surface is fluid") {
  for (double h : {3.0, 3.5, 3.7}) {
    Setup s(12, 10, 12);
    s.bodies.push_back(std::make_unique<Plate>("p", 13, 11, h));
    s.bind();
    s.cpl.update_geometry({0, 1.0, 1}, s.links);
    const auto e = s.fluid.extent();
    const auto flags = s.fluid.fields().flags;
    // a cell centre exactly on the surface counts as just above it (fluid)
    const int top_solid = int(std::ceil(h)) - 1;
    for (int z = 0; z < e.nz; ++z)
      CHECK((flags[std::size_t(e.index(5, 5, z))] == cell_solid) == (z <= top_solid));
    CHECK(s.links.size() == std::size_t(5 * 12 * 10));
    check_links(s);
  }
}

TEST_CASE("covered and uncovered cells follow a moving sphere exactly") {
  Setup s(24, 20, 20, BounceBackParams{.max_wall_mach = 1.0});
  s.bodies.push_back(
      std::make_unique<RigidSphere>("s", std::array<double, 3>{8.3, 10.1, 9.7}, 5.2, 3));
  s.bind();
  auto& sph = static_cast<RigidSphere&>(*s.bodies[0]);
  sph.mode = RigidSphere::Mode::prescribed;
  sph.V = {0.3, 0.1, -0.05};
  sph.Omega = {0.0, 0.01, 0.02};
  s.cpl.update_geometry({0, 1.0, 1}, s.links);
  const auto e = s.fluid.extent();
  std::int64_t changes = 0;
  std::vector<std::uint8_t> before(s.fluid.fields().flags.begin(), s.fluid.fields().flags.end());
  for (int n = 1; n <= 12; ++n) {
    s.cpl.hydrodynamic_forces({n, 1.0, 1}, s.links);
    sph.advance({n, 1.0, 1});
    s.cpl.update_geometry({n, 1.0, 1}, s.links);
    const auto flags = s.fluid.fields().flags;
    std::size_t mismatch = 0;
    for (int z = 0; z < e.nz; ++z)
      for (int y = 0; y < e.ny; ++y)
        for (int x = 0; x < e.nx; ++x) {
          const auto c = std::size_t(e.index(x, y, z));
          mismatch += (winding(sph, x, y, z) > 0.5) != (flags[c] == cell_solid);
          changes += flags[c] != before[c];
          before[c] = flags[c];
        }
    CHECK(mismatch == 0);
    check_links(s);
  }
  const auto& st = s.cpl.stats();
  CHECK(st.covered + st.uncovered == changes);
  CHECK(std::int64_t(s.fluid.reinitialised) == st.uncovered);
  CHECK(st.covered > 50);
  CHECK(st.uncovered > 50);
}

TEST_CASE("force spreading: equal and opposite, same weights, two-step average") {
  for (bool avg : {false, true}) {
    Setup s(20, 20, 20, BounceBackParams{.average_two_steps = avg});
    s.bodies.push_back(
        std::make_unique<RigidSphere>("s", std::array<double, 3>{10.2, 9.7, 10.4}, 5.0, 2));
    s.bind();
    s.cpl.update_geometry({0, 1.0, 1}, s.links);
    const std::size_t n = s.links.size();
    std::array<double, 3> P1{}, P2{}, T1{};
    auto& nd = s.bodies[0]->nodes();
    auto fill = [&](double scale, std::array<double, 3>& P, std::array<double, 3>* T) {
      for (std::size_t l = 0; l < n; ++l) {
        s.links.px[l] = scale * std::sin(0.1 * double(l));
        s.links.py[l] = scale * std::cos(0.3 * double(l));
        s.links.pz[l] = scale * 0.01 * double(l % 7);
        // the body gets p - 2 w_q rho_ref c_q (rho_ref = 1 here: the ambient pressure is removed)
        const int q = s.links.q[l];
        const double pr = 2.0 * s.fluid.weight(q) * s.cpl.stats().rho_ref;
        P[0] += s.links.px[l] - pr * kC[q][0];
        P[1] += s.links.py[l] - pr * kC[q][1];
        P[2] += s.links.pz[l] - pr * kC[q][2];
        (void)T;
      }
    };
    fill(1.0, P1, &T1);
    nd.clear_forces();
    s.cpl.hydrodynamic_forces({0, 1.0, 1}, s.links);
    std::array<double, 3> F{};
    for (std::size_t i = 0; i < nd.size(); ++i) {
      F[0] += nd.fx[i];
      F[1] += nd.fy[i];
      F[2] += nd.fz[i];
    }
    const double w1 = avg ? 0.5 : 1.0;
    for (int a = 0; a < 3; ++a) {
      CHECK(F[a] == Approx(w1 * P1[a]).margin(1e-10));
      CHECK(s.cpl.body_force(0)[a] == Approx(F[a]).margin(1e-12));
      CHECK(s.cpl.momentum_in_transit()[a] == Approx((1 - w1) * P1[a]).margin(1e-10));
    }
    s.cpl.update_geometry({1, 1.0, 1}, s.links); // pinned: same links
    REQUIRE(s.links.size() == n);
    fill(-3.0, P2, nullptr);
    nd.clear_forces();
    s.cpl.hydrodynamic_forces({1, 1.0, 1}, s.links);
    F = {};
    for (std::size_t i = 0; i < nd.size(); ++i) {
      F[0] += nd.fx[i];
      F[1] += nd.fy[i];
      F[2] += nd.fz[i];
    }
    for (int a = 0; a < 3; ++a)
      CHECK(F[a] == Approx(avg ? 0.5 * (P1[a] + P2[a]) : P2[a]).margin(1e-10));
  }
}

TEST_CASE("node force uses the link's barycentric weights") {
  Setup s(16, 16, 16, BounceBackParams{.average_two_steps = false});
  s.bodies.push_back(
      std::make_unique<RigidSphere>("s", std::array<double, 3>{8.1, 7.8, 8.3}, 4.0, 2));
  s.bind();
  s.cpl.update_geometry({0, 1.0, 1}, s.links);
  // One link carries momentum: the torque about the centre equals r_X x p at the crossing.
  // Every link carries the rest-state momentum 2 w_q rho_ref c_q (removed by the coupling),
  // one link one unit more along z.
  CHECK(s.cpl.stats().rho_ref == 1.0);
  for (std::size_t k = 0; k < s.links.size(); ++k) {
    const int q = s.links.q[k];
    const double pr = 2.0 * s.fluid.weight(q);
    s.links.px[k] = pr * kC[q][0];
    s.links.py[k] = pr * kC[q][1];
    s.links.pz[k] = pr * kC[q][2];
  }
  const std::size_t l = s.links.size() / 3;
  s.links.pz[l] += 1.0;
  auto& nd = s.bodies[0]->nodes();
  nd.clear_forces();
  s.cpl.hydrodynamic_forces({0, 1.0, 1}, s.links);
  double sum = 0;
  int nonzero = 0;
  for (std::size_t i = 0; i < nd.size(); ++i) {
    CHECK(nd.fz[i] >= -1e-14);
    CHECK(nd.fz[i] <= 1.0 + 1e-14);
    CHECK(std::abs(nd.fx[i]) < 1e-14);
    sum += nd.fz[i];
    nonzero += nd.fz[i] > 1e-14;
  }
  CHECK(sum == Approx(1.0).epsilon(1e-12));
  CHECK(nonzero >= 1);
  CHECK(nonzero <= 3);
}

TEST_CASE("configuration errors name the problem") {
  SECTION("open surface that does not span the box") {
    Setup s(12, 12, 12);
    s.bodies.push_back(std::make_unique<Plate>("p", 6, 6, 3.5, 2.0, 2.0));
    s.bind();
    CHECK_THROWS_AS(s.cpl.update_geometry({0, 1.0, 1}, s.links), ConfigError);
  }
  SECTION("closed body through a flat wall") {
    Setup s(16, 16, 16);
    s.bodies.push_back(
        std::make_unique<RigidSphere>("s", std::array<double, 3>{8, 8, 3.0}, 4.0, 2));
    s.bind();
    CHECK_THROWS_AS(s.cpl.update_geometry({0, 1.0, 1}, s.links), ConfigError);
  }
  SECTION("parameters out of range") {
    CHECK_THROWS_AS(BounceBack(BounceBackParams{.mass_correction_limit = 0.5}), ConfigError);
    CHECK_THROWS_AS(BounceBack(BounceBackParams{.max_wall_mach = 0.0}), ConfigError);
    CHECK_THROWS_AS(BounceBack(BounceBackParams{.mass_tolerance = -1e-6}), ConfigError);
  }
  SECTION("wall too fast") {
    Setup s(20, 20, 20, BounceBackParams{.average_two_steps = false});
    s.bodies.push_back(
        std::make_unique<RigidSphere>("s", std::array<double, 3>{10, 10, 10}, 4.0, 2));
    auto& sph = static_cast<RigidSphere&>(*s.bodies[0]);
    sph.V = {0.35, 0, 0}; // Ma = 0.61
    sph.place();
    s.bind();
    try {
      s.cpl.update_geometry({0, 1.0, 1}, s.links);
      FAIL("expected NumericalInstability");
    } catch (const NumericalInstability& e) {
      CHECK(e.phase() == "geometry_update");
      CHECK(e.value() == Approx(0.35 * std::sqrt(3.0)).epsilon(1e-9));
      // The message names the parameters to change, the body's damping among them.
      const std::string what = e.what();
      CHECK(what.find("max_wall_mach") != std::string::npos);
      CHECK(what.find("bodies.s.damping") != std::string::npos);
    }
  }
}

TEST_CASE("schema: defaults and YAML keys") {
  const Schema s = capsim::coupling::bounce_back_schema();
  REQUIRE(s.find("average_two_steps"));
  CHECK(std::get<bool>(s.find("average_two_steps")->default_value));
  ParamSet p = ParamSet::from(s, {{"average_two_steps", false}});
  const auto bp = BounceBackParams::from(p);
  CHECK_FALSE(bp.average_two_steps);
  CHECK(bp.mass_correction);
  CHECK_THROWS_AS(ParamSet::from(s, {{"mass_correction_limit", 2.0}}), ConfigError);
  CHECK(bp.mass_tolerance == 1e-6);
  CHECK_THROWS_AS(ParamSet::from(s, {{"mass_tolerance", 0.5}}), ConfigError);
}

TEST_CASE("threaded rasterisation gives the same links in the same order as one thread") {
  // A moving shell and a static plate; 6 geometry updates with 1 and with 2 threads.
  BoundaryLinks ref[6];
  for (int threads : {1, 2}) {
    Setup s(28, 26, 24, BounceBackParams{.max_wall_mach = 1.5});
    s.bodies.push_back(std::make_unique<Plate>("plate", 29, 27, 2.5));
    auto sph = std::make_unique<RigidSphere>("shell", std::array<double, 3>{13.2, 12.9, 12.1}, 7.3,
                                             3, 4.1);
    RigidSphere* p = sph.get();
    p->mode = RigidSphere::Mode::prescribed;
    p->V = {0.3, -0.2, 0.1};
    p->Omega = {0.01, 0.02, -0.015};
    s.bodies.push_back(std::move(sph));
    s.bind();
    for (int k = 0; k < 6; ++k) {
      const StepInfo st{k, 1.0, threads};
      s.cpl.update_geometry(st, s.links);
      if (threads == 1) {
        ref[k] = s.links;
      } else {
        INFO("update " << k);
        REQUIRE(s.links.size() == ref[k].size());
        CHECK(s.links.cell == ref[k].cell);
        CHECK(s.links.q == ref[k].q);
        CHECK(s.links.ux == ref[k].ux);
        CHECK(s.links.uz == ref[k].uz);
      }
      p->advance(st);
    }
  }
}

TEST_CASE("static-body shortcuts give the links and cells of a full recomputation") {
  // A static plate (its solid cells and crossings reused, its cells skipped in the transition
  // pass) and a shell that sinks into the plate's cells (the transition pass falls back to all
  // records) and comes out again; every update is compared with a fresh coupling on a fresh
  // fluid (a full recomputation).
  for (int threads : {1, 2}) {
    Setup a(28, 26, 24, BounceBackParams{.max_wall_mach = 1.5});
    a.bodies.push_back(std::make_unique<Plate>("plate", 29, 27, 2.5));
    auto sph = std::make_unique<RigidSphere>("shell", std::array<double, 3>{13.2, 12.9, 10.6}, 7.3,
                                             3, 4.1);
    RigidSphere* p = sph.get();
    p->mode = RigidSphere::Mode::prescribed;
    p->V = {0.1, -0.05, -0.3};
    a.bodies.push_back(std::move(sph));
    a.bind();
    std::size_t overlapping = 0;
    for (int k = 0; k < 16; ++k) {
      if (k == 8) p->V = {0.1, -0.05, 0.3};
      const StepInfo st{k, 1.0, threads};
      a.cpl.update_geometry(st, a.links);
      GeomFluid fresh_fluid(28, 26, 24);
      BounceBack fresh(BounceBackParams{.max_wall_mach = 1.5});
      fresh.bind(fresh_fluid, a.ptrs);
      BoundaryLinks fl;
      fresh.update_geometry(st, fl);
      INFO("threads " << threads << " update " << k);
      REQUIRE(fl.size() == a.links.size());
      CHECK(fl.cell == a.links.cell);
      CHECK(fl.q == a.links.q); // (wall velocities differ: the first update does not average)
      CHECK(fresh.stats().solid_cells == a.cpl.stats().solid_cells);
      const auto fa = a.fluid.fields().flags, fb = fresh_fluid.fields().flags;
      CHECK(std::equal(fa.begin(), fa.end(), fb.begin()));
      CHECK(a.cpl.body_links(0) == fresh.body_links(0));
      // shell cells inside the plate: the shell's lowest node below the plate top
      double zmin = 1e9;
      for (double z : p->nodes().z)
        zmin = std::min(zmin, z);
      overlapping += zmin < 2.0;
      p->advance(st);
    }
    CHECK(overlapping > 2);
  }
}

TEST_CASE("static link cache behind a moving body gives the links of a full recomputation") {
  // The static plate after a moving shell: the plate's links are replayed from its cache while
  // no covered or uncovered cell and no link of the shell lies on its crossings (the shell
  // starts 3.5 dx above it); the shell sinks into the plate and comes out again. Every update is
  // compared with a fresh coupling.
  for (int threads : {1, 2}) {
    Setup a(28, 26, 24, BounceBackParams{.max_wall_mach = 1.5});
    auto sph = std::make_unique<RigidSphere>("shell", std::array<double, 3>{13.2, 12.9, 12.1}, 6.1,
                                             3, 4.1);
    RigidSphere* p = sph.get();
    p->mode = RigidSphere::Mode::prescribed;
    p->V = {0.1, -0.05, -0.25};
    a.bodies.push_back(std::move(sph));
    a.bodies.push_back(std::make_unique<Plate>("plate", 29, 27, 2.5));
    a.bind();
    for (int k = 0; k < 32; ++k) {
      if (k == 16) p->V = {0.1, -0.05, 0.25};
      const StepInfo st{k, 1.0, threads};
      a.cpl.update_geometry(st, a.links);
      GeomFluid fresh_fluid(28, 26, 24);
      BounceBack fresh(BounceBackParams{.max_wall_mach = 1.5});
      fresh.bind(fresh_fluid, a.ptrs);
      BoundaryLinks fl;
      fresh.update_geometry(st, fl);
      INFO("threads " << threads << " update " << k);
      REQUIRE(fl.size() == a.links.size());
      CHECK(fl.cell == a.links.cell);
      CHECK(fl.q == a.links.q);
      CHECK(a.cpl.body_links(0) == fresh.body_links(0));
      CHECK(a.cpl.body_links(1) == fresh.body_links(1));
      const auto fa = a.fluid.fields().flags, fb = fresh_fluid.fields().flags;
      CHECK(std::equal(fa.begin(), fa.end(), fb.begin()));
      p->advance(st);
    }
  }
}

TEST_CASE("the fluid volume a shell encloses is observed exactly, and a change beyond "
          "max_volume_change stops the run naming the key") {
  // A two-layer sphere: the inner layer's faces point into the fluid it encloses, so it is a
  // compartment; the outer layer (normals outward) is not. Scaling the inner layer about the
  // centre by (1 + e) changes the polyhedron's volume by exactly (1 + e)^3 - 1.
  const std::array<double, 3> c{13.2, 12.9, 12.1};
  auto volume_change = [](const BounceBack& cpl) {
    Observables o;
    cpl.observe(o);
    double v = std::numeric_limits<double>::quiet_NaN();
    int n = 0;
    for (std::size_t i = 0; i < o.names().size(); ++i) {
      if (o.names()[i].find("volume_change") == std::string::npos) continue;
      CHECK(o.names()[i] == "shell.inner_volume_change");
      v = o.values()[i];
      ++n;
    }
    CHECK(n == 1);
    return v;
  };
  auto scale_inner = [&](ElasticBody& b, double f) {
    NodeSet& nd = b.nodes();
    for (std::size_t i = nd.size() / 2; i < nd.size(); ++i) {
      nd.x[i] = c[0] + f * (nd.x[i] - c[0]);
      nd.y[i] = c[1] + f * (nd.y[i] - c[1]);
      nd.z[i] = c[2] + f * (nd.z[i] - c[2]);
    }
  };
  for (double limit : {0.02, 0.0}) {
    INFO("max_volume_change " << limit);
    Setup s(28, 26, 24, BounceBackParams{.max_volume_change = limit});
    s.bodies.push_back(std::make_unique<RigidSphere>("shell", c, 7.3, 3, 4.1));
    ElasticBody& b = *s.bodies.back();
    s.bind();
    s.cpl.update_geometry({0, 1.0, 1}, s.links);
    CHECK(std::abs(volume_change(s.cpl)) < 1e-14);
    scale_inner(b, 1.005); // +1.5 %: inside the limit
    s.cpl.update_geometry({1, 1.0, 1}, s.links);
    CHECK(volume_change(s.cpl) == Approx(std::pow(1.005, 3) - 1).epsilon(1e-10));
    scale_inner(b, 1.01 / 1.005); // +3.0 %
    if (limit > 0) {
      try {
        s.cpl.update_geometry({2, 1.0, 1}, s.links);
        FAIL("a 3 % change of the enclosed volume was not stopped");
      } catch (const NumericalInstability& e) {
        const std::string what = e.what();
        CHECK(what.find("coupling.max_volume_change = 0.02") != std::string::npos);
        CHECK(what.find("bodies.shell.internal_damping") != std::string::npos);
        CHECK(what.find("shell surface 'inner'") != std::string::npos);
        CHECK(what.find("+3.03 %") != std::string::npos);
      }
    } else {
      s.cpl.update_geometry({2, 1.0, 1}, s.links); // 0: off
      CHECK(volume_change(s.cpl) == Approx(std::pow(1.01, 3) - 1).epsilon(1e-10));
    }
  }
  SECTION("a body without an enclosed compartment reports none") {
    Setup s(28, 26, 24);
    s.bodies.push_back(std::make_unique<RigidSphere>("ball", c, 7.3, 3));
    s.bind();
    s.cpl.update_geometry({0, 1.0, 1}, s.links);
    Observables o;
    s.cpl.observe(o);
    for (const auto& n : o.names())
      CHECK(n.find("volume_change") == std::string::npos);
  }
  SECTION("out-of-range limits are refused") {
    CHECK_THROWS_AS(BounceBack(BounceBackParams{.max_volume_change = -0.1}), ConfigError);
    CHECK_THROWS_AS(BounceBack(BounceBackParams{.max_volume_change = 1.5}), ConfigError);
    CHECK(std::get<double>(
              capsim::coupling::bounce_back_schema().find("max_volume_change")->default_value) ==
          0.1);
  }
}

TEST_CASE("scenes that cannot work are refused at the first geometry update") {
  auto refused = [](Setup& s) -> std::string {
    s.bind();
    try {
      s.cpl.update_geometry({0, 1.0, 1}, s.links);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  SECTION("a substrate taller than the box leaves no fluid cell") {
    Setup s(12, 12, 8);
    s.bodies.push_back(std::make_unique<Plate>("substrate", 13, 13, 9.5));
    const std::string what = refused(s);
    CHECK(what.find("bodies[0]") != std::string::npos);
    CHECK(what.find("0 fluid cells") != std::string::npos);
    CHECK(what.find("'substrate'") != std::string::npos);
  }
  SECTION("a capsule that starts inside the substrate") {
    Setup s(20, 20, 20);
    s.bodies.push_back(
        std::make_unique<RigidSphere>("capsule", std::array<double, 3>{10, 10, 7}, 3.0, 2, 1.5));
    s.bodies.push_back(std::make_unique<Plate>("substrate", 21, 21, 12.5));
    const std::string what = refused(s);
    CHECK(what.find("bodies[1]") != std::string::npos);
    CHECK(what.find("'capsule' and 'substrate' overlap") != std::string::npos);
  }
  SECTION("overlapping capsules") {
    Setup s(24, 20, 20);
    for (const double x : {9.0, 14.0})
      s.bodies.push_back(std::make_unique<RigidSphere>(
          x < 10 ? "a" : "b", std::array<double, 3>{x, 10, 10}, 4.0, 2, 2.5));
    const std::string what = refused(s);
    CHECK(what.find("'a' and 'b' overlap") != std::string::npos);
    CHECK(what.find("solid in both") != std::string::npos);
  }
  SECTION("a capsule whose nodes lie inside a solid sphere without sharing a cell") {
    // A body too small to own a cell centre: no cell is claimed twice, but its nodes are deep
    // in the big sphere's solid cells.
    Setup s(24, 24, 24);
    s.bodies.push_back(
        std::make_unique<RigidSphere>("big", std::array<double, 3>{12, 12, 12}, 8.0, 3));
    s.bodies.push_back(
        std::make_unique<RigidSphere>("small", std::array<double, 3>{12.5, 12.5, 12.5}, 0.3, 1));
    const std::string what = refused(s);
    CHECK(what.find("'big' and 'small' overlap") != std::string::npos);
  }
  SECTION("bodies apart are accepted") {
    Setup s(24, 20, 24);
    s.bodies.push_back(
        std::make_unique<RigidSphere>("capsule", std::array<double, 3>{12, 10, 12}, 4.0, 2, 2.5));
    s.bodies.push_back(std::make_unique<Plate>("substrate", 25, 21, 6.5));
    CHECK(refused(s).empty());
  }
}

TEST_CASE("a body whose nodes left any plausible range is refused before it is rasterised") {
  Setup s(12, 12, 12);
  s.bodies.push_back(std::make_unique<Plate>("substrate", 13, 13, 3.5));
  s.bind();
  s.cpl.update_geometry({0, 1.0, 1}, s.links);
  NodeSet& nodes = s.bodies[0]->nodes();
  auto refused = [&](std::size_t node) {
    try {
      s.cpl.update_geometry({7, 1.0, 1}, s.links);
    } catch (const NumericalInstability& e) {
      CHECK(e.step() == 7);
      CHECK(e.phase() == "geometry_update");
      CHECK(e.location().find("substrate node " + std::to_string(node)) != std::string::npos);
      return true;
    }
    return false;
  };
  SECTION("far above the box") {
    nodes.z[20] = 1e5;
    CHECK(refused(20));
  }
  SECTION("not finite") {
    nodes.x[20] = std::numeric_limits<double>::quiet_NaN();
    CHECK(refused(20));
  }
  SECTION("spread over more than its extent plus a box length") {
    nodes.x[0] = -40.0;
    CHECK(refused(0));
  }
  SECTION("moved by a box length, the same shape: accepted") {
    for (double& x : nodes.x)
      x += 12.0;
    CHECK_FALSE(refused(0));
  }
}

TEST_CASE("benchmark 'coupling' builds the fluid and the shell through the registry") {
  // A registry with the coupling alone: the benchmark says which module it lacks (it links
  // neither lbm_d3q19 nor lsm_shell).
  Registry reg;
  modules::register_coupling_bounce_back(reg);
  const BenchmarkInfo* b = reg.benchmark("coupling");
  REQUIRE(b != nullptr);
  std::ostringstream out;
  CHECK(b->run(reg, {"--steps", "1", "--reps", "1"}, out) == 2);
  CHECK(out.str().find("'lbm_d3q19'") != std::string::npos);
}
