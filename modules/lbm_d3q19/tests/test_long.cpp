// Long validation runs (label `long`, not in the default suite): the paper's 70x40x46 shear
// cell to steady state, and finer resolutions of the default-suite cases.
#include "lbm_cases.hpp"

#include <catch2/catch.hpp>

#include <cstdio>

using namespace capsim;
using namespace capsim::lbm_cases;

TEST_CASE("Paper shear cell 70x40x46: steady Couette profile and wall shear stress",
          "[lbm][validation][long]") {
  // Paper sec. 2.3: tau = 1, V_w = 1e-4 switched on at step 150000 (here at step 0; the
  // start time does not change the steady state). Walls at z = -1/2 and 45.5: H = 46.
  const double V = 1e-4, tau = 1.0;
  LbmD3Q19 f(LbmD3Q19Params{.tau = tau, .top_wall_velocity = V});
  const std::int64_t steps = settle_steps(46, tau);
  StepInfo s;
  s.threads = 2;
  const double t0 = now_s();
  for (std::int64_t n = 0; n < steps; ++n) {
    s.step = n;
    f.apply_boundaries(s, nullptr);
    f.collide_stream(s);
  }
  const double wall = now_s() - t0;
  double err = 0;
  const auto u = f.fields().ux;
  for (int z = 0; z < 46; ++z)
    for (int y = 0; y < 40; y += 13)
      for (int x = 0; x < 70; x += 23)
        err = std::max(
            err, std::abs(u[std::size_t(f.extent().index(x, y, z))] - V * (z + 0.5) / 46) / V);
  const double mu = (tau - 0.5) / 3.0;
  // The momentum the fluid gives the top wall per step is the force on it: the slower fluid
  // drags the wall backwards, -mu V/H per unit area.
  const double fx = f.top_wall_momentum()[0] / (70.0 * 40.0);
  std::printf("# paper box Couette: %lld steps, %.1f s (%.1f MLUPS, 2 threads), profile error "
              "%.3e, force on the top wall per area %.10e vs -mu V/H = %.10e\n",
              static_cast<long long>(steps), wall, 70.0 * 40 * 46 * steps / wall / 1e6, err, fx,
              -mu * V / 46);
  CHECK(err < 1e-10);
  // Round-off in the populations (about 1e-14 absolute after 5e4 steps, against a wall stress
  // of 3.6e-7 per cell) leaves a few 1e-9 of the stress, of either sign (measured +2.8e-9 at
  // V = 1e-4, -4.1e-9 at V = 2e-4).
  CHECK(std::abs(fx + mu * V / 46) < 1e-8 * mu * V / 46);
}

TEST_CASE("Finer resolutions: Couette, Poiseuille, shear wave, start-up", "[lbm][long]") {
  for (double tau : {0.6, 1.0}) {
    const Result c = couette_steady(64, tau), p = poiseuille_steady(64, tau);
    std::printf("# H = 64 tau %.2g: couette %.3e (%.1f s), poiseuille %.3e (%.1f s)\n", tau,
                c.error, c.seconds, p.error, p.seconds);
    CHECK(c.error < 1e-10);
    CHECK(p.error < 1e-10);
  }
  const Result a = shear_wave(128, 0.6), b = shear_wave(256, 0.6);
  std::printf("# shear wave tau 0.6: L 128 %.3e, L 256 %.3e, order %.3f\n", a.error, b.error,
              order(a, b));
  CHECK(order(a, b) >= 1.9);
  const Result s1 = couette_startup(128), s2 = couette_startup(256);
  std::printf("# start-up: H 128 %.3e, H 256 %.3e, order %.3f\n", s1.error, s2.error,
              order(s1, s2));
  CHECK(order(s1, s2) >= 1.9);
}
