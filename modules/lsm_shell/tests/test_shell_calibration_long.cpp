// Long calibration studies (label `long`): the tables of docs/validation/shell_moduli.md.
// 1. One triangular layer, R = 12.5, icosphere levels 0..5: K_s, G_s against the uniform
//    network's sqrt(3) k/2, sqrt(3) k/4 (shared/guide/validation.md sec. 3), with wall time.
// 2. The paper's shell (3 layers 1.5 apart, R = 12.5, level 3, k = 0.8e-4): the measured moduli
//    against the load amplitude and the relaxation's force tolerance, with wall time.
#include <capsim/body/lsm_shell_calibration.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

using namespace capsim;
using body::calibrate_shell;
using body::ShellModuli;
using body::ShellParams;

namespace {
ShellParams shell(int layers, int subdivisions, double k) {
  ShellParams p;
  p.center = {0, 0, 0};
  p.layers = layers;
  p.subdivisions = subdivisions;
  p.radius = 12.5;
  p.layer_spacing = 1.5;
  p.k = k;
  return p;
}
} // namespace

TEST_CASE("calibration study: one layer against the uniform network, levels 0..5",
          "[lsm_shell][calibration][long]") {
  const double k = 1.0e-4, K = std::sqrt(3.0) * k / 2, G = std::sqrt(3.0) * k / 4;
  std::printf("| level | nodes | K_s/(sqrt(3)k/2) - 1 | G_s/(sqrt(3)k/4) - 1 | nu_s | "
              "k_b/(G_s R^2) | G_torsion/G_s - 1 | max residual | wall [s] |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  double eK[6] = {}, eG[6] = {};
  for (int s = 0; s <= 5; ++s) {
    const ShellModuli m = calibrate_shell(shell(1, s, k));
    double res = 0;
    for (const auto& q : m.modes)
      res = std::max(res, q.residual);
    eK[s] = m.K_s / K - 1;
    eG[s] = m.G_s / G - 1;
    std::printf("| %d | %zu | %+.4f | %+.4f | %.4f | %+.1e | %+.4f | %.1e | %.2f |\n", s,
                m.nodes_per_layer, eK[s], eG[s], m.nu_s, m.k_b / (m.G_s * m.radius * m.radius),
                m.G_torsion / m.G_s - 1, res, m.seconds);
    CHECK(res <= m.settings.force_tolerance);
    if (s >= 3) CHECK(m.G_torsion == Approx(m.G_s).epsilon(0.01));
  }
  for (int s = 3; s <= 5; ++s) {
    CHECK(std::abs(eK[s]) < 0.04);
    CHECK(std::abs(eG[s]) < 0.02);
  }
  CHECK(std::abs(eK[5] - eK[4]) < 0.005);
  CHECK(std::abs(eG[5] - eG[4]) < 0.005);
}

TEST_CASE("calibration study: the paper's shell against amplitude and force tolerance",
          "[lsm_shell][calibration][long]") {
  std::printf("| amplitude | tolerance | K_s | G_s | nu_s | k_b | max nonlinearity | max "
              "residual | wall [s] |\n|---|---|---|---|---|---|---|---|---|\n");
  ShellModuli ref;
  bool first = true;
  for (const double a : {1e-3, 1e-4, 1e-5})
    for (const double t : {1e-4, 1e-7, 1e-10}) {
      body::CalibrationSettings s;
      s.amplitude = a;
      s.force_tolerance = t;
      const ShellModuli m = calibrate_shell(shell(3, 3, 0.8e-4), s);
      double res = 0, nl = 0;
      for (const auto& q : m.modes) {
        res = std::max(res, q.residual);
        nl = std::max(nl, q.nonlinearity);
      }
      std::printf("| %.0e | %.0e | %.9g | %.9g | %.7f | %.9g | %.1e | %.1e | %.2f |\n", a, t, m.K_s,
                  m.G_s, m.nu_s, m.k_b, nl, res, m.seconds);
      CHECK(res <= t);
      if (first) ref = m;
      first = false;
      // The linear limit 2 S(P) - S(2P) leaves an error of second order in the amplitude.
      CHECK(m.K_s == Approx(ref.K_s).epsilon(1e-5));
      CHECK(m.G_s == Approx(ref.G_s).epsilon(1e-5));
      CHECK(m.k_b == Approx(ref.k_b).epsilon(1e-5));
    }
}
