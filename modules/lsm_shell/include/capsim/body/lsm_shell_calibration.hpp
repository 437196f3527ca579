// capsim/body/lsm_shell_calibration.hpp -- measured elastic moduli of an lsm_shell.
//
// What it measures: the thin-shell moduli of a built shell (any layers, radius, subdivisions,
// spring constant) from static loads on its own spring network, no fluid: the area
// (dilatation) modulus K_s, the surface shear modulus G_s, the bending stiffness k_b, and from
// them nu_s = (K_s - G_s)/(K_s + G_s), E_s h = 2 G_s (1 + nu_s) = 4 K_s G_s/(K_s + G_s) and, for
// a shell of thickness h = (layers - 1) * layer_spacing, the 3-D Young's modulus E = E_s h / h.
//
// Loads: axisymmetric normal loads whose angular shape is one spherical harmonic Y_l0 (axis z
// through the centre): node i of each of the L layers gets the force P w_i Y_l0(e_i) e_i / L
// (e_i its direction from the centre, w_i its share of the solid angle, sum w_i = 4 pi), the net
// force is removed (it is zero by symmetry for even l). The network is relaxed to static
// equilibrium with Newton's method on its full nonlinear spring energy (sparse LDL^T of the
// Hessian; six degrees of freedom pinned against rigid motion, their reaction reported)
// until the largest residual nodal force is below `force_tolerance` times the largest load.
// The work-conjugate displacement q = g . u (g the unit load pattern) gives the mode stiffness
// S_l = P / q (force/length), with 2 U = P q exactly (Clapeyron), whatever the mesh. Two loads,
// P and 2P, give the linearity check |S(2P) - S(P)|/S(P) and the linear limit 2 S(P) - S(2P).
//
// Thin-shell relations (sphere of mid-surface radius R, linear isotropic shell, derived from
// the membrane strain of w = W Y_l and v = V grad Y_l minimised over V, lambda = l (l + 1)):
//   membrane:  M_l = 4 K_s G_s (lambda - 2) / (lambda K_s + (lambda - 2) G_s)
//              (l = 0: M_0 = 4 K_s, the uniform tension p R/2 = K_s * 2 dR/R;
//               l = 2: M_2 = 8 K_s G_s/(3 K_s + 2 G_s); independent of R)
//   bending:   B_l = k_b (lambda - 2)(lambda - 1 - nu_s) / R^2 (Koiter change of curvature
//              -(grad grad w + w g/R^2) of the normal displacement)
//   S_l = M_l + B_l.
// The linear S_0, S_2 and S_4 are solved for K_s, G_s and k_b (three equations, three unknowns);
// S_3 is the check of the model (its prediction is reported beside the measurement). A second
// check separates G_s from everything else: the l = 2 torsion, the tangential load
// P w_i (e_i x grad Y_20)/sqrt(6) / L, is resisted by shear alone, S = G_s (lambda - 2) = 4 G_s
// (the toroidal strain is trace-free and, for a thin shell, changes no curvature).
//
// References (to compare with): E_2D = 2k/sqrt(3), nu = 1/3 of one triangular layer
// (K = sqrt(3) k/2, G = sqrt(3) k/4); the cubic-lattice E_cap = 5k/(2 l_cap) the module reports
// (with nu = 1/4: K = E_cap h/(2 (1 - nu)), G = E_cap h/(2 (1 + nu))); the thin-plate
// k_b = E h^3/(12 (1 - nu^2)) with the measured E and nu_s.
//
// The driver's verb `capsim calibrate shell SCENE.yaml [--body NAME] [--json]` prints this;
// docs/validation/shell_moduli.md has the numbers for the paper's shell.
#pragma once

#include <capsim/body/lsm_shell.hpp>

#include <array>
#include <string>
#include <vector>

namespace capsim {
class Registry;
struct Scene;
} // namespace capsim

namespace capsim::body {

struct CalibrationSettings {
  /// Strain scale of the first load (its mode amplitude q is about amplitude * R); the second
  /// load is twice as large (the linearity check).
  double amplitude = 1.0e-4;
  /// Relaxation stops when max_i |F_i| (residual nodal force) <= force_tolerance * max_i |f_i|.
  double force_tolerance = 1.0e-10;
  int max_newton = 12; ///< Newton iterations per load before the relaxation is a failure
};

/// The response to one mode's load at the two amplitudes.
struct ModeMeasurement {
  int degree = 0;                    ///< l of the load Y_l0
  bool torsion = false;              ///< the tangential (toroidal) load of degree l
  std::array<double, 2> load{};      ///< P [force]
  std::array<double, 2> response{};  ///< q = g . u [dx]
  std::array<double, 2> stiffness{}; ///< S_l = P/q [m/dt^2]
  double linear = 0;       ///< 2 S(P) - S(2P): the small-load limit (first-order term removed)
  double nonlinearity = 0; ///< |S(2P) - S(P)| / S(P)
  double residual = 0;     ///< max residual nodal force / max load force (worst of the two)
  /// Max force at the pinned degrees of freedom / sum of the load forces: the torque of the
  /// dead load in the deformed state (second order in the amplitude) that they carry.
  double reaction = 0;
  int newton_iterations = 0; ///< the larger of the two relaxations
  double model =
      0; ///< S_l of the fitted moduli (the three fitted modes reproduce it; torsion: 4 G_s)
};

struct ShellModuli {
  // The shell.
  int layers = 0;
  std::size_t nodes_per_layer = 0;
  std::size_t springs = 0;
  double k = 0;          ///< spring constant [m/dt^2]
  double radius = 0;     ///< outer radius [dx]
  double mid_radius = 0; ///< mean radius of the layers, the R of the shell relations [dx]
  double thickness = 0;  ///< h = (layers - 1) * layer_spacing [dx] (0 for one layer)
  double l_cap = 0;      ///< mean equilibrium spring length [dx]

  // Measured (m/dt^2 for the surface moduli, m dx^2/dt^2 for k_b).
  double K_s = 0;      ///< area (dilatation) modulus
  double G_s = 0;      ///< surface shear modulus
  double nu_s = 0;     ///< (K_s - G_s)/(K_s + G_s)
  double E_s_h = 0;    ///< 2-D Young's modulus 2 G_s (1 + nu_s)
  double E = 0;        ///< 3-D Young's modulus E_s_h / h [m/(dx dt^2)]; 0 for one layer
  double k_b = 0;      ///< bending stiffness
  double k_b_thin = 0; ///< E h^3/(12 (1 - nu_s^2)) with the measured E, nu_s; 0 for one layer
  /// G_s from the l = 2 torsion alone (S = 4 G_s: no area change, no normal displacement, so
  /// neither K_s nor bending enters): the check of the fitted G_s.
  double G_torsion = 0;
  /// max(|S_3 model/measured - 1|, |G_torsion/G_s - 1|): how well the thin-shell model
  /// describes the network. Above a few per cent (thick shells, h/R >~ 0.3, or levels below 2)
  /// the fitted moduli are not those of a thin shell; G_torsion remains the shear modulus.
  double model_misfit = 0;

  // References.
  double K_layer = 0, G_layer = 0; ///< one triangular layer: sqrt(3) k/2, sqrt(3) k/4
  double E_cap = 0;                ///< 5 k/(2 l_cap) [m/(dx dt^2)]
  double K_cap = 0, G_cap = 0;     ///< E_cap h/(2 (1 -/+ 1/4)) [m/dt^2]
  double k_b_cap = 0;              ///< E_cap h^3/(12 (1 - 1/16))
  /// S_2 measured / S_2 of a membrane with the layers' in-plane moduli (L K_layer, L G_layer):
  /// how much stiffer the shell's small-deformation (l = 2) response is than that membrane.
  double l2_over_layer_membrane = 0;

  std::vector<ModeMeasurement> modes; ///< normal l = 0, 2, 3, 4, then the l = 2 torsion
  CalibrationSettings settings;
  double seconds = 0; ///< wall time of the measurement
};

/// Measures a shell built from `p` (at rest, whatever the state of any other instance).
ShellModuli calibrate_shell(const ShellParams& p, const CalibrationSettings& s = {});

/// The lsm_shell body of a scene to calibrate: the one named `name`, or, with an empty name,
/// the only lsm_shell body. Throws ConfigError naming `bodies` (no lsm_shell in the scene, or
/// several and no name) or `--body` (no such body, or not an lsm_shell).
ShellParams scene_shell_params(const Scene& scene, const Registry& registry,
                               const std::string& name = "");

} // namespace capsim::body
