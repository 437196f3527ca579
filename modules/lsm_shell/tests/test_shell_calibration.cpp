// Tests of the shell calibration (capsim/body/lsm_shell_calibration.hpp).
// Reference values: shared/guide/validation.md sec. 3: a triangular spring network (spring k)
// has E_2D = 2k/sqrt(3), nu = 1/3, so K_s = E_2D/(2(1 - nu)) = sqrt(3) k/2 and
// G_s = E_2D/(2(1 + nu)) = sqrt(3) k/4. The icosahedron (12 equivalent nodes, 30 equal edges)
// breathes by uniform scaling: its l = 0 stiffness is exactly 30 k l^2/(4 pi R^2).
#include "shell_test_util.hpp"

#include <capsim/body/lsm_shell.hpp>
#include <capsim/body/lsm_shell_calibration.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/core/scene.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>

using namespace capsim;
using body::calibrate_shell;
using body::ShellModuli;
using body::ShellParams;

namespace {

constexpr double kPi = 3.14159265358979323846;

ShellParams shell(int layers, int subdivisions, double radius, double k) {
  ShellParams p;
  p.center = {0, 0, 0};
  p.layers = layers;
  p.subdivisions = subdivisions;
  p.radius = radius;
  p.layer_spacing = 1.5;
  p.k = k;
  return p;
}

const body::ModeMeasurement& mode(const ShellModuli& m, int l) {
  for (const auto& q : m.modes)
    if (q.degree == l && !q.torsion) return q;
  FAIL("no mode " << l);
  return m.modes.front();
}

/// Every relaxation reached its tolerance, and the two loads agree to the strain's order.
void require_converged_and_linear(const ShellModuli& m) {
  for (const auto& q : m.modes) {
    INFO("l = " << q.degree);
    CHECK(q.residual <= m.settings.force_tolerance);
    CHECK(q.nonlinearity < 10 * m.settings.amplitude);
    CHECK(q.reaction < 10 * m.settings.amplitude);
  }
}

} // namespace

TEST_CASE("calibration: the icosahedron's breathing stiffness is exact",
          "[lsm_shell][calibration]") {
  const ShellParams p = shell(1, 0, 12.5, 1.0e-4);
  const ShellModuli m = calibrate_shell(p);
  const body::LsmShell s("ico", p);
  const double l = s.network().rest(0);
  const double exact = 30 * p.k * l * l / (4 * kPi * p.radius * p.radius);
  std::printf("icosahedron: S_0 = %.12g (linear limit), exact 30 k l^2/(4 pi R^2) = %.12g; loads "
              "P, 2P: %.12g, %.12g\n",
              mode(m, 0).linear, exact, mode(m, 0).stiffness[0], mode(m, 0).stiffness[1]);
  require_converged_and_linear(m);
  CHECK(mode(m, 0).linear == Approx(exact).epsilon(1e-7));
  // The single loads differ from it by the first-order nonlinearity, which the two-load
  // extrapolation removes.
  CHECK(std::abs(mode(m, 0).stiffness[0] / exact - 1) >
        10 * std::abs(mode(m, 0).linear / exact - 1));
}

TEST_CASE("calibration: one triangular layer gives the network's K_s, G_s, nu_s",
          "[lsm_shell][calibration][validation]") {
  const double k = 1.0e-4;
  const double K = std::sqrt(3.0) * k / 2, G = std::sqrt(3.0) * k / 4;
  double err_K[5] = {}, err_G[5] = {};
  for (int s = 1; s <= 4; ++s) {
    const ShellModuli m = calibrate_shell(shell(1, s, 12.5, k));
    err_K[s] = m.K_s / K - 1;
    err_G[s] = m.G_s / G - 1;
    std::printf("one layer, level %d (%zu nodes): K_s/(sqrt(3)k/2) - 1 = %+.4f, "
                "G_s/(sqrt(3)k/4) - 1 = %+.4f, nu_s = %.4f, k_b/(G_s R^2) = %+.1e, %.2f s\n",
                s, m.nodes_per_layer, err_K[s], err_G[s], m.nu_s, m.k_b / (m.G_s * 156.25),
                m.seconds);
    require_converged_and_linear(m);
    // A single layer has no thickness: no bending stiffness.
    CHECK(std::abs(m.k_b) < 1e-3 * m.G_s * m.radius * m.radius);
    CHECK(m.K_layer == Approx(K));
    CHECK(m.G_layer == Approx(G));
  }
  // The coarse levels' error (the polyhedron's area below the sphere's) falls with refinement
  CHECK(std::abs(err_K[2]) < 0.5 * std::abs(err_K[1]));
  CHECK(std::abs(err_G[2]) < 0.5 * std::abs(err_G[1]));
  CHECK(std::abs(err_G[3]) < std::abs(err_G[2]));
  // ... to what the icosphere's unequal triangles (edges 0.92 .. 1.09 of the mean at every
  // level) leave: about -3 % in K_s and -1.4 % in G_s, the same at levels 3 and 4.
  for (int s = 3; s <= 4; ++s) {
    CHECK(std::abs(err_K[s]) < 0.035);
    CHECK(std::abs(err_G[s]) < 0.015);
  }
  CHECK(std::abs(err_K[4] - err_K[3]) < 0.005);
  CHECK(std::abs(err_G[4] - err_G[3]) < 0.005);
  const ShellModuli m = calibrate_shell(shell(1, 3, 12.5, k));
  CHECK(m.nu_s == Approx(1.0 / 3).margin(0.01));
  // The torsion, resisted by shear alone, gives the fitted G_s to 1 % (0.2 % at level 4).
  CHECK(m.modes.back().torsion);
  CHECK(m.G_torsion == Approx(m.G_s).epsilon(0.01));
  CHECK(m.G_torsion == Approx(G).epsilon(0.03));
  CHECK(m.E_s_h == Approx(2 * k / std::sqrt(3.0)).epsilon(0.03));
}

TEST_CASE("calibration: the moduli are linear in the spring constant", "[lsm_shell][calibration]") {
  const ShellModuli a = calibrate_shell(shell(3, 2, 8.0, 1.0e-4));
  const ShellModuli b = calibrate_shell(shell(3, 2, 8.0, 2.5e-4));
  CHECK(b.K_s / a.K_s == Approx(2.5).epsilon(1e-6));
  CHECK(b.G_s / a.G_s == Approx(2.5).epsilon(1e-6));
  CHECK(b.k_b / a.k_b == Approx(2.5).epsilon(1e-6));
  CHECK(b.nu_s == Approx(a.nu_s).epsilon(1e-6));
  CHECK(b.E / a.E == Approx(2.5).epsilon(1e-6));
  // A hundred times smaller loads (strain 1e-6) still relax to the default tolerance (the
  // stretches are evaluated from displacements, not from differences of positions) and give
  // the same linear moduli.
  body::CalibrationSettings tiny;
  tiny.amplitude = 1.0e-6;
  const ShellModuli c = calibrate_shell(shell(3, 2, 8.0, 1.0e-4), tiny);
  require_converged_and_linear(c);
  CHECK(c.K_s == Approx(a.K_s).epsilon(1e-6));
  CHECK(c.G_s == Approx(a.G_s).epsilon(1e-6));
  CHECK(c.k_b == Approx(a.k_b).epsilon(1e-6));
}

TEST_CASE("calibration: the paper's shell, converged, linear, and stiffer than its layers",
          "[lsm_shell][calibration][validation]") {
  const ShellModuli m = calibrate_shell(shell(3, 3, 12.5, 0.8e-4));
  std::printf("paper shell (k = 0.8e-4): K_s = %.5g, G_s = %.5g, nu_s = %.4f, E_s h = %.5g, "
              "E = %.5g, k_b = %.5g (thin shell %.5g), l = 2 response / layers' membrane = %.3f, "
              "l = 3 model/measured = %.4f, G_torsion/G_s = %.4f, %.2f s\n",
              m.K_s, m.G_s, m.nu_s, m.E_s_h, m.E, m.k_b, m.k_b_thin, m.l2_over_layer_membrane,
              mode(m, 3).model / mode(m, 3).linear, m.G_torsion / m.G_s, m.seconds);
  require_converged_and_linear(m);
  CHECK(m.thickness == Approx(3.0));
  CHECK(m.mid_radius == Approx(11.0));
  // The links between the layers stiffen the shell beyond its three layers' in-plane moduli
  // (their diagonals lie partly in the plane), shear most.
  CHECK(m.K_s > 3 * m.K_layer);
  CHECK(m.G_s > 3 * m.G_layer);
  // Its small-deformation (l = 2) response is about twice that of a membrane with the three
  // layers' in-plane moduli.
  CHECK(m.l2_over_layer_membrane > 1.6);
  CHECK(m.l2_over_layer_membrane < 2.2);
  // The thin-shell model of three fitted modes predicts the fourth to a few per cent, and the
  // bending stiffness is that of a thin plate of the measured E, nu_s to within 30 %.
  CHECK(mode(m, 3).model == Approx(mode(m, 3).linear).epsilon(0.05));
  // The torsion alone (shear only) confirms the fitted G_s, 1.7 times the three layers'.
  CHECK(m.G_torsion == Approx(m.G_s).epsilon(0.02));
  CHECK(m.model_misfit < 0.04);
  CHECK(m.k_b == Approx(m.k_b_thin).epsilon(0.3));
}

TEST_CASE("calibration: a shell too thick for thin-shell theory is flagged",
          "[lsm_shell][calibration]") {
  // Six layers 1.5 apart at R = 12.5 (h/R = 0.6): the fitted model mispredicts l = 3 and the
  // torsion by tens of per cent, and says so; the torsion still gives its shear stiffness.
  const ShellModuli thick = calibrate_shell(shell(6, 2, 12.5, 1.0e-4));
  std::printf("6 layers at R = 12.5: model misfit %.3f\n", thick.model_misfit);
  CHECK(thick.model_misfit > 0.2);
  CHECK(thick.G_torsion > 0);
}

TEST_CASE("calibration: the static l = 0 stiffness predicts the breathing eigenfrequency",
          "[lsm_shell][calibration][validation]") {
  // The breathing mode's frequency from the measured S_0 and the shell's mass, omega^2 =
  // 4 pi S_0 / m_total (U = S_0 q^2/2 with q = sqrt(4 pi) times the mean radial displacement),
  // against the mode of the network's stiffness matrix with the largest overlap with a uniform
  // radial field (docs/validation/solids.md sec. 5).
  const ShellParams p = shell(3, 3, 12.5, 1.0e-4);
  const ShellModuli m = calibrate_shell(p);
  const body::LsmShell s("capsule", p);
  const test::BreathingMode bm = test::breathing_mode(s);
  const double overlap = bm.overlap;
  const std::size_t N = s.nodes().size();
  const double omega_eigen = std::sqrt(bm.lambda / s.node_mass());
  const double omega_static = std::sqrt(4 * kPi * mode(m, 0).linear / (double(N) * s.node_mass()));
  std::printf("breathing: omega from S_0 = %.6g, eigenmode = %.6g (overlap %.4f), ratio %.4f\n",
              omega_static, omega_eigen, overlap, omega_static / omega_eigen);
  CHECK(overlap > 0.9);
  CHECK(omega_static == Approx(omega_eigen).epsilon(0.01));
}

TEST_CASE("calibration: a scene without a shell, or a wrong --body, is named in the error",
          "[lsm_shell][calibration]") {
  Registry reg;
  modules::register_lsm_shell(reg);
  const Scene none = load_scene_string("run: {steps: 1}\n", reg);
  try {
    (void)body::scene_shell_params(none, reg);
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies");
    CHECK(std::string(e.what()).find("lsm_shell") != std::string::npos);
  }
  const Scene one = load_scene_string(
      "bodies: [{name: cap, model: lsm_shell, radius: 6, subdivisions: 1, k: 2e-4}]\n", reg);
  try {
    (void)body::scene_shell_params(one, reg, "capsule");
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "--body");
    CHECK(std::string(e.what()).find("cap (lsm_shell)") != std::string::npos);
  }
  const ShellParams p = body::scene_shell_params(one, reg);
  CHECK(p.radius == 6.0);
  CHECK(p.subdivisions == 1);
  CHECK(p.k == 2e-4);
  CHECK(body::scene_shell_params(one, reg, "cap").k == 2e-4);
}
