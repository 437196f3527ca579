// `capsim calibrate shell`: loads the scene, measures the shell's moduli, prints them.
#include "calibrate_command.hpp"

#include <capsim/body/lsm_shell_calibration.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/scene.hpp>

#include <fmt/format.h>

#include <cmath>
#include <iostream>

namespace {

/// A JSON number (null where the quantity is not defined, e.g. E of a single layer).
std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{:.10g}", v) : "null";
}

void print_json(const std::string& body, const capsim::body::ShellModuli& m, std::ostream& out) {
  const bool thick = m.thickness > 0;
  out << "{\n";
  out << fmt::format("  \"body\": \"{}\",\n  \"layers\": {},\n  \"nodes_per_layer\": {},\n"
                     "  \"springs\": {},\n  \"k\": {},\n  \"radius\": {},\n  \"mid_radius\": {},\n"
                     "  \"thickness\": {},\n  \"l_cap\": {},\n",
                     body, m.layers, m.nodes_per_layer, m.springs, num(m.k), num(m.radius),
                     num(m.mid_radius), num(m.thickness), num(m.l_cap));
  out << fmt::format("  \"amplitude\": {},\n  \"force_tolerance\": {},\n",
                     num(m.settings.amplitude), num(m.settings.force_tolerance));
  out << fmt::format(
      "  \"K_s\": {},\n  \"G_s\": {},\n  \"nu_s\": {},\n  \"E_s_h\": {},\n  \"E\": {},\n"
      "  \"k_b\": {},\n  \"k_b_thin\": {},\n  \"G_torsion\": {},\n  \"model_misfit\": {},\n",
      num(m.K_s), num(m.G_s), num(m.nu_s), num(m.E_s_h), thick ? num(m.E) : "null", num(m.k_b),
      thick ? num(m.k_b_thin) : "null", num(m.G_torsion), num(m.model_misfit));
  out << fmt::format("  \"K_layer\": {},\n  \"G_layer\": {},\n  \"E_cap\": {},\n  \"K_cap\": {},\n"
                     "  \"G_cap\": {},\n  \"k_b_cap\": {},\n  \"l2_over_layer_membrane\": {},\n",
                     num(m.K_layer), num(m.G_layer), num(m.E_cap), num(m.K_cap), num(m.G_cap),
                     num(m.k_b_cap), num(m.l2_over_layer_membrane));
  out << "  \"modes\": [\n";
  for (std::size_t i = 0; i < m.modes.size(); ++i) {
    const auto& q = m.modes[i];
    out << fmt::format(
        "    {{\"l\": {}, \"torsion\": {}, \"load\": [{}, {}], \"response\": [{}, {}], "
        "\"stiffness\": [{}, {}], \"linear\": {}, \"nonlinearity\": {}, "
        "\"residual\": {}, \"reaction\": {}, \"newton_iterations\": {}, "
        "\"model\": {}}}{}\n",
        q.degree, q.torsion ? "true" : "false", num(q.load[0]), num(q.load[1]), num(q.response[0]),
        num(q.response[1]), num(q.stiffness[0]), num(q.stiffness[1]), num(q.linear),
        num(q.nonlinearity), num(q.residual), num(q.reaction), q.newton_iterations, num(q.model),
        i + 1 < m.modes.size() ? "," : "");
  }
  out << fmt::format("  ],\n  \"seconds\": {}\n}}\n", num(m.seconds));
}

void print_text(const std::string& body, const capsim::body::ShellModuli& m, std::ostream& out) {
  const bool thick = m.thickness > 0;
  out << fmt::format("shell '{}': {} layer{} x {} nodes, {} springs, k = {:g} m/dt^2, R = {:g} dx "
                     "(mid-surface R_m = {:g}), h = {:g} dx, l_cap = {:.4g} dx\n",
                     body, m.layers, m.layers == 1 ? "" : "s", m.nodes_per_layer, m.springs, m.k,
                     m.radius, m.mid_radius, m.thickness, m.l_cap);
  out << fmt::format("static relaxation: Newton on the spring energy to a residual force below "
                     "{:g} of the largest load; loads P and 2P, strain scale {:g}\n\n",
                     m.settings.force_tolerance, m.settings.amplitude);
  out << fmt::format("{:>3} {:>12} {:>12} {:>12} {:>10} {:>9} {:>9} {:>5} {:>12}\n", "l", "S(P)",
                     "S(2P)", "S linear", "nonlinear", "residual", "reaction", "iter", "model S_l");
  for (const auto& q : m.modes)
    out << fmt::format("{:>3} {:>12.6g} {:>12.6g} {:>12.6g} {:>10.2e} {:>9.1e} {:>9.1e} {:>5} "
                       "{:>12.6g}{}\n",
                       fmt::format("{}{}", q.degree, q.torsion ? "t" : ""), q.stiffness[0],
                       q.stiffness[1], q.linear, q.nonlinearity, q.residual, q.reaction,
                       q.newton_iterations, q.model, q.degree == 3 || q.torsion ? "  (check)" : "");
  out << "(S_l = P/q [m/dt^2]: the stiffness of the normal load P Y_l0, 2t: of the l = 2 "
         "torsion; model: the fitted thin shell; l = 0, 2, 4 fitted, l = 3 predicted, 2t = 4 "
         "G_s)\n\n";
  const double L = m.layers;
  out << fmt::format("{:<8} {:>12}   {}\n", "modulus", "measured", "compare");
  out << fmt::format("{:<8} {:>12.5g}   one layer sqrt(3)k/2 = {:.5g} (x {} layers = {:.5g}); "
                     "cubic E_cap h/(2(1-1/4)) = {:.5g}   [m/dt^2]\n",
                     "K_s", m.K_s, m.K_layer, m.layers, L * m.K_layer, m.K_cap);
  out << fmt::format("{:<8} {:>12.5g}   one layer sqrt(3)k/4 = {:.5g} (x {} layers = {:.5g}); "
                     "cubic E_cap h/(2(1+1/4)) = {:.5g}   [m/dt^2]\n",
                     "G_s", m.G_s, m.G_layer, m.layers, L * m.G_layer, m.G_cap);
  out << fmt::format("{:<8} {:>12.5g}   G_s of the torsion alone (S_2t/4), the check of the fit\n",
                     "G_tors", m.G_torsion);
  out << fmt::format("{:<8} {:>12.5g}   one layer 1/3; cubic 1/4\n", "nu_s", m.nu_s);
  out << fmt::format("{:<8} {:>12.5g}   one layer 2k/sqrt(3) = {:.5g}; cubic E_cap h = {:.5g}   "
                     "[m/dt^2]\n",
                     "E_s h", m.E_s_h, 2 * m.k / std::sqrt(3.0), m.E_cap * m.thickness);
  if (thick)
    out << fmt::format("{:<8} {:>12.5g}   cubic E_cap = 5k/(2 l_cap) = {:.5g}   [m/(dx dt^2)]\n",
                       "E", m.E, m.E_cap);
  out << fmt::format("{:<8} {:>12.5g}   ", "k_b", m.k_b);
  if (thick)
    out << fmt::format("thin shell E h^3/(12(1-nu_s^2)) = {:.5g}; cubic E_cap h^3/(12(1-1/16)) "
                       "= {:.5g}   [m dx^2/dt^2]\n",
                       m.k_b_thin, m.k_b_cap);
  else
    out << "one layer: no thickness, no bending stiffness expected   [m dx^2/dt^2]\n";
  out << fmt::format("\nthin-shell model misfit (l = 3 and torsion predicted vs measured): "
                     "{:.2g}\n",
                     m.model_misfit);
  if (m.model_misfit > 0.05)
    out << "  WARNING: above 5 %: this shell is not described by thin-shell theory (too thick "
           "for its radius, or too coarse); K_s, nu_s and k_b are only indicative, G_tors is "
           "its shear modulus\n";
  out << fmt::format("l = 2 (small-deformation) response / membrane of the layers' in-plane "
                     "moduli ({} x one layer): {:.3f}\n",
                     m.layers, m.l2_over_layer_membrane);
  out << fmt::format("capillary number of a shear rate gamma_dot: Ca = mu gamma_dot R / G_s, "
                     "G_s = {:.5g} m/dt^2\n",
                     m.G_s);
  out << fmt::format("measured in {:.2f} s\n", m.seconds);
}

} // namespace

void add_calibrate_command(CLI::App& app, CalibrateOptions& o) {
  auto* c = app.add_subcommand("calibrate", "measure a body's elastic moduli from static loads "
                                            "on its own network (no fluid)");
  c->add_option("WHAT", o.what, "what to calibrate: shell (an lsm_shell body)")
      ->required()
      ->check(CLI::IsMember({"shell"}));
  c->add_option("SCENE", o.scene, "scene file")->required();
  c->add_option("--body", o.body, "the body to calibrate (default: the scene's only lsm_shell)")
      ->type_name("NAME");
  c->add_option("--set", o.sets, "override a scene key, e.g. --set bodies.capsule.k=1e-4")
      ->type_name("KEY.PATH=VALUE")
      ->allow_extra_args(false);
  c->add_option("--amplitude", o.amplitude,
                "strain scale of the first load (the second is twice it)")
      ->check(CLI::Range(1e-9, 0.01));
  c->add_option("--tolerance", o.tolerance,
                "residual nodal force of the relaxation, relative to the largest load force")
      ->check(CLI::Range(1e-14, 0.1));
  c->add_flag("--json", o.json, "print one JSON object instead of the table");
  c->footer("Loads of the shapes Y_00, Y_20, Y_30, Y_40 and an l = 2 torsion on every layer; "
            "the thin-shell model fitted to their stiffnesses gives K_s, G_s, k_b "
            "(docs/validation/shell_moduli.md). Exit codes: 0 ok, 2 bad input, 3 the relaxation "
            "or the fit failed.");
}

int run_calibrate_command(const capsim::Registry& registry, const CalibrateOptions& o) {
  const capsim::Scene scene = capsim::load_scene_file(o.scene, registry, o.sets);
  const capsim::body::ShellParams p = capsim::body::scene_shell_params(scene, registry, o.body);
  std::string name = o.body;
  if (name.empty())
    for (const auto& b : scene.bodies)
      if (b.model == "lsm_shell") name = b.name;
  capsim::body::CalibrationSettings s;
  s.amplitude = o.amplitude;
  s.force_tolerance = o.tolerance;
  capsim::body::ShellModuli m;
  try {
    m = capsim::body::calibrate_shell(p, s);
  } catch (const capsim::NumericalInstability& e) {
    // A relaxation that stalls or a fit without positive moduli; nothing was written.
    std::cerr << "capsim: the calibration failed numerically: " << e.what() << "\n";
    return 3; // the driver's exit code for a numerical failure
  }
  if (o.json)
    print_json(name, m, std::cout);
  else
    print_text(name, m, std::cout);
  return 0;
}
