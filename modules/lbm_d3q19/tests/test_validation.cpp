// Validation of the D3Q19 fluid against analytic solutions (default suite, about 10 s).
// Each case prints its setup, the error and the wall time at several resolutions; the cases
// and their references are in lbm_cases.hpp, derivations in docs/validation/fluid.md.
#include "lbm_cases.hpp"

#include <capsim/core/units.hpp>

#include <catch2/catch.hpp>

#include <cstdio>

using namespace capsim;
using namespace capsim::lbm_cases;

namespace {
void print_header(const char* title, const char* ref, const char* err) {
  std::printf("\n# %s\n# reference: %s\n# %-6s %5s %9s %13s %10s   (error = %s)\n", title, ref,
              "tau", "N", "steps", "error", "wall_s", err);
}
void print_row(const Result& r) {
  std::printf("  %-6.3g %5d %9lld %13.4e %10.4f\n", r.tau, r.resolution,
              static_cast<long long>(r.steps), r.error, r.seconds);
}
void print_physical(int H, double tau) {
  const Units u(0.8e-6, 1e-6, 1000.0, tau);
  std::printf("# physical (paper units, dx = 0.8 um, water): H = %d dx = %.3g m, dt = %.3g s\n", H,
              u.length_m(H), u.dt());
}
} // namespace

TEST_CASE("Couette flow: halfway bounce-back with moving wall is exact to round-off",
          "[lbm][validation]") {
  print_header("Couette flow, bottom wall at rest, top wall at V = 1e-3 (nx = ny = 1)",
               "Kruger et al., The Lattice Boltzmann Method (2017) sec. 5.3.3; guide "
               "validation.md sec. 1",
               "max|u - V (z+1/2)/H| / V at steady state");
  print_physical(32, 1.0);
  for (double tau : {0.6, 1.0, 1.5})
    for (int H : {8, 16, 32}) {
      const Result r = couette_steady(H, tau);
      print_row(r);
      // Round-off accumulated over up to 1.2e5 steps stays below 1e-10 (observed <= 1.1e-11);
      // any modelling error (wall position, missing wall term) would be O(1e-2).
      CHECK(r.error < 1e-10);
    }
}

TEST_CASE("Poiseuille flow with Guo forcing matches the exact BGK solution to round-off",
          "[lbm][validation]") {
  print_header("Poiseuille flow, body force g, resting walls H apart (nx = ny = 1)",
               "Ginzburg, Verhaeghe & d'Humieres, Commun. Comput. Phys. 3, 427 (2008); Guo et "
               "al., PRE 65, 046308 (2002)",
               "max|u - u_exact| / u_centre, u_exact with slip g(16 Lambda - 3)/(24 nu)");
  for (double tau : {0.6, 0.8, 1.0, 1.5}) {
    std::vector<Result> rs;
    for (int H : {8, 16, 32}) {
      const Result r = poiseuille_steady(H, tau);
      print_row(r);
      CHECK(r.error < 1e-10);
      rs.push_back(r);
    }
    // Against the continuum no-slip parabola the same runs are NOT exact (next test case).
    std::printf("  tau %.3g: max deviation from the no-slip parabola / u_centre:", tau);
    for (const auto& r : rs)
      std::printf(" %.4e", r.extra);
    std::printf("\n");
  }
}

TEST_CASE("Poiseuille flow: error against the no-slip parabola converges with order 2",
          "[lbm][convergence]") {
  print_header("Poiseuille flow vs. the continuum solution g z'(H - z')/(2 nu) (no slip)",
               "Ginzburg et al. (2008): the halfway wall slips by g(16 Lambda - 3)/(24 nu)",
               "max|u - u_noslip| / u_centre");
  for (double tau : {0.6, 1.5}) {
    std::vector<Result> rs;
    for (int H : {8, 16, 32}) {
      Result r = poiseuille_steady(H, tau);
      r.error = r.extra; // measured max |u - u_noslip| / u_centre
      print_row(r);
      rs.push_back(r);
    }
    for (std::size_t i = 1; i < rs.size(); ++i) {
      const double p = order(rs[i - 1], rs[i]);
      std::printf("  observed order H=%d->%d: %.4f\n", rs[i - 1].resolution, rs[i].resolution, p);
      CHECK(p >= 1.9);
    }
  }
}

TEST_CASE("Shear-wave decay: measured viscosity converges to (tau - 1/2)/3, order >= 1.9 in k",
          "[lbm][validation][convergence]") {
  print_header("Shear wave u_x = U sin(k z), k = 2 pi/L, periodic box (nx = ny = 1)",
               "Kruger et al. (2017) sec. 4.5.1; Dellar, PRE 64, 031203 (2001)",
               "|nu_measured / nu - 1|");
  for (double tau : {0.6, 1.0, 1.5}) {
    std::vector<Result> rs;
    for (int L : {16, 32, 64, 128}) {
      const Result r = shear_wave(L, tau);
      print_row(r);
      rs.push_back(r);
    }
    for (std::size_t i = 1; i < rs.size(); ++i) {
      const double p = order(rs[i - 1], rs[i]);
      std::printf("  tau %.3g observed order L=%d->%d: %.4f (nu_measured %.10f, nu %.10f)\n", tau,
                  rs[i - 1].resolution, rs[i].resolution, p, rs[i].extra, (tau - 0.5) / 3.0);
      CHECK(p >= 1.9);
    }
    CHECK(rs.back().error < 1e-3);
  }
}

TEST_CASE("Couette start-up transient converges with order >= 1.9 in dx", "[lbm][convergence]") {
  print_header("Impulsively started Couette flow, wall starts at step 7, compared at "
               "t = H^2/2 (nu t/H^2 = 1/12, tau = 1)",
               "series solution, e.g. Pozrikidis, Intro. Theor. Comput. Fluid Dyn. (2011) 6.15",
               "relative L2 error");
  std::vector<Result> rs;
  for (int H : {8, 16, 32, 64, 128}) {
    const Result r = couette_startup(H);
    print_row(r);
    CHECK(r.extra == 0.0); // fluid exactly at rest before top_wall_start_step
    rs.push_back(r);
  }
  for (std::size_t i = 1; i < rs.size(); ++i) {
    const double p = order(rs[i - 1], rs[i]);
    std::printf("  observed order H=%d->%d: %.4f\n", rs[i - 1].resolution, rs[i].resolution, p);
    CHECK(p >= 1.9);
  }
}

namespace {
// A z-periodic box of nx x ny x (H + 1) cells whose top layer z = H is solid; links from the
// fluid layers z = 0 (through the periodic image) and z = H - 1 into it act as two walls at
// z = -1/2 and z = H - 1/2, the bottom at rest and the top moving at (V, 0, 0).
LbmD3Q19 make_link_channel(int nx, int ny, int H, double tau, Vec3 force, BoundaryLinks& links,
                           double V) {
  LbmD3Q19 f(LbmD3Q19Params{.nx = nx,
                            .ny = ny,
                            .nz = H + 1,
                            .tau = tau,
                            .bottom_wall = false,
                            .top_wall = false,
                            .body_force = force});
  auto flags = f.cell_flags();
  const GridExtent e = f.extent();
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x)
      flags[std::size_t(e.index(x, y, H))] = cell_solid;
  links.clear();
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x)
      for (int q = 1; q < f.directions(); ++q) {
        const int cz = f.direction(q)[2];
        if (cz == 0) continue;
        const int z = cz < 0 ? 0 : H - 1;
        links.cell.push_back(e.index(x, y, z));
        links.q.push_back(std::int8_t(q));
        links.ux.push_back(cz > 0 ? V : 0.0);
        links.uy.push_back(0.0);
        links.uz.push_back(0.0);
      }
  links.px.assign(links.size(), 0.0);
  links.py.assign(links.size(), 0.0);
  links.pz.assign(links.size(), 0.0);
  return f;
}
} // namespace

TEST_CASE("BoundaryLinks: a plane of links reproduces the built-in moving wall",
          "[lbm][validation][links]") {
  const int nx = 3, ny = 2, H = 16;
  const double tau = 0.8, V = 1e-3;
  BoundaryLinks links;
  LbmD3Q19 viaLinks = make_link_channel(nx, ny, H, tau, {0, 0, 0}, links, V);
  LbmD3Q19 walls(LbmD3Q19Params{.nx = nx, .ny = ny, .nz = H, .tau = tau, .top_wall_velocity = V});
  const std::int64_t steps = settle_steps(H, tau);
  const double t0 = now_s();
  double max_diff = 0;
  StepInfo s;
  for (std::int64_t n = 0; n < steps; ++n) {
    s.step = n;
    viaLinks.apply_boundaries(s, &links);
    viaLinks.collide_stream(s);
    walls.apply_boundaries(s, nullptr);
    walls.collide_stream(s);
    if (n % 97 == 0 || n + 1 == steps)
      for (int z = 0; z < H; ++z)
        for (int y = 0; y < ny; ++y)
          for (int x = 0; x < nx; ++x) {
            const auto a = viaLinks.fields(), b = walls.fields();
            const auto la = std::size_t(viaLinks.extent().index(x, y, z));
            const auto lb = std::size_t(walls.extent().index(x, y, z));
            max_diff = std::max({max_diff, std::abs(a.ux[la] - b.ux[lb]),
                                 std::abs(a.uz[la] - b.uz[lb]), std::abs(a.rho[la] - b.rho[lb])});
          }
  }
  double err = 0;
  for (int z = 0; z < H; ++z)
    err =
        std::max(err, std::abs(viaLinks.fields().ux[std::size_t(viaLinks.extent().index(1, 1, z))] -
                               V * (z + 0.5) / H) /
                          V);
  std::printf("\n# links vs built-in walls: %dx%dx%d, tau %.2f, %lld steps, %.3f s: max field "
              "difference %.3e, profile error %.3e\n",
              nx, ny, H, tau, static_cast<long long>(steps), now_s() - t0, max_diff, err);
  CHECK(max_diff <= 1e-15);
  CHECK(err < 1e-10);
  // Solid cells read rho0 and zero velocity.
  const auto l = std::size_t(viaLinks.extent().index(0, 0, H));
  CHECK(viaLinks.fields().rho[l] == 1.0);
  CHECK(viaLinks.fields().ux[l] == 0.0);
  // Top links: the fluid holds the wall back with the Couette stress mu V / H per unit area
  // (mu = rho0 nu), i.e. the momentum given to the top solid per step is -mu V/H per cell.
  double fx_top = 0;
  for (std::size_t i = 0; i < links.size(); ++i)
    if (links.ux[i] != 0.0) fx_top += links.px[i];
  const double mu = (tau - 0.5) / 3.0;
  std::printf("# top-wall stress from links %.10e, mu V/H = %.10e\n", -fx_top / (nx * ny),
              mu * V / H);
  CHECK(std::abs(fx_top / (nx * ny) + mu * V / H) < 1e-9 * mu * V / H);
}

TEST_CASE("BoundaryLinks momentum ledger: fluid change + given to solid = body-force impulse",
          "[lbm][validation][links]") {
  const int nx = 3, ny = 2, H = 12;
  const Vec3 F{2e-6, -1e-6, 5e-7};
  BoundaryLinks links;
  LbmD3Q19 f = make_link_channel(nx, ny, H, 0.7, F, links, 2e-3);
  const double nfluid = double(nx * ny * H);
  double m0, px0, py0, pz0;
  f.totals(m0, px0, py0, pz0);
  double worst = 0, worst_mass = 0;
  StepInfo s;
  for (int n = 0; n < 3000; ++n) {
    s.step = n;
    double m, px, py, pz;
    f.totals(m, px, py, pz);
    f.apply_boundaries(s, &links);
    f.collide_stream(s);
    double m1, px1, py1, pz1;
    f.totals(m1, px1, py1, pz1);
    double gx = 0, gy = 0, gz = 0;
    for (std::size_t i = 0; i < links.size(); ++i) {
      gx += links.px[i];
      gy += links.py[i];
      gz += links.pz[i];
    }
    worst = std::max({worst, std::abs(px1 - px + gx - nfluid * F[0]),
                      std::abs(py1 - py + gy - nfluid * F[1]),
                      std::abs(pz1 - pz + gz - nfluid * F[2])});
    worst_mass = std::max(worst_mass, std::abs(m1 - m));
  }
  std::printf("\n# momentum ledger, %dx%dx%d + solid layer, F = (%.1e, %.1e, %.1e), 3000 steps: "
              "worst per-step imbalance %.3e (impulse per step %.3e), worst mass change %.3e\n",
              nx, ny, H, F[0], F[1], F[2], worst, nfluid * F[0], worst_mass);
  // Both identities are exact in exact arithmetic; the bounds are round-off of sums over the
  // 72 x 19 populations (mass ~ 72: 1e-13 relative is ~450 ulp).
  CHECK(worst < 1e-13);
  CHECK(worst_mass < 1e-13 * m0);
}
