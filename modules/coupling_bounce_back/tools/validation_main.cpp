// capsim_coupling_validation: prints the tables of docs/validation/coupling.md.
//   capsim_coupling_validation drag|couette|shear|all
// Each row: the setup in lattice units, the error measure and the wall time (1 thread).
#include "coupling_cases.hpp"

#include <fstream>
#include <iostream>
#include <string>
#include <vector>

using namespace capsim::cbtest;

namespace {
/// The shell arguments shared by the capsule and breathing commands: "n R subdivisions k mass
/// steps" at argv[2..7].
struct ShellArgs {
  int n, sub, steps;
  double R, k, mass;
};
ShellArgs shell_args(char** argv) {
  return {std::atoi(argv[2]), std::atoi(argv[4]), std::atoi(argv[7]),
          std::atof(argv[3]), std::atof(argv[5]), std::atof(argv[6])};
}
} // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "dragtrace") {
    // dragtrace L a [offset] [tau] [steps] [every]: the drag case's history (superficial U,
    // force on the sphere, force on the fluid, fluid mass), to see how it converges
    const int L = std::atoi(argv[2]);
    const double a = std::atof(argv[3]);
    const double off = argc > 4 ? std::atof(argv[4]) : 0.013;
    const double tau = argc > 5 ? std::atof(argv[5]) : 1.0;
    const int steps = argc > 6 ? std::atoi(argv[6]) : 20000;
    const int every = argc > 7 ? std::atoi(argv[7]) : 500;
    capsim::coupling::BounceBackParams cp;
    cp.verify_links = argc > 8 && std::atoi(argv[8]) != 0;
    const double g = 1e-6;
    capsim::LbmD3Q19Params fp;
    fp.nx = fp.ny = fp.nz = L;
    fp.tau = tau;
    fp.bottom_wall = fp.top_wall = false;
    fp.body_force = {g, 0, 0};
    Sim s(fp, cp);
    const double o = double((L - 1) / 2) + off; // as run_drag
    s.add(std::make_unique<RigidSphere>("sphere", std::array<double, 3>{o, o, o}, a,
                                        a > 8 ? 5 : (a > 4 ? 4 : 3)));
    s.start();
    for (int t = every; t <= steps; t += every) {
      s.run(every);
      const auto f = s.fluid->fields();
      double j = 0, m = 0, ui = 0;
      std::size_t nf = 0;
      for (std::size_t i = 0; i < f.ux.size(); ++i)
        if (f.flags[i] == capsim::cell_fluid) {
          j += f.rho[i] * f.ux[i];
          ui += f.ux[i];
          m += f.rho[i];
          ++nf;
        }
      std::cout << fmt::format("{} U_sup {:.9e} U_int {:.9e} F_sph {:.6e} g*N_f {:.6e} "
                               "g*L^3 {:.6e} M {:.9f} N_f {} links {} fallback {}\n",
                               t, j / double(f.ux.size()), ui / double(nf), s.cpl->body_force(0)[0],
                               g * double(nf), g * double(L) * L * L, m, nf, s.cpl->stats().links,
                               s.cpl->stats().fallback_links);
    }
    return 0;
  }
  if (what == "masstrace") {
    // masstrace [mass_correction_limit] [mass_correction 0|1] [steps] [every]: the massdrift
    // case, one line per `every` steps: solid cells, the ledger's terms, the exact drift
    capsim::coupling::BounceBackParams cp;
    if (argc > 2) cp.mass_correction_limit = std::atof(argv[2]);
    if (argc > 3) cp.mass_correction = std::atoi(argv[3]) != 0;
    const int steps = argc > 4 ? std::atoi(argv[4]) : 4000;
    const int every = argc > 5 ? std::atoi(argv[5]) : 10;
    auto osc = oscillating_sphere(cp);
    Sim& s = *osc.sim;
    RigidSphere* sph = osc.sphere;
    const auto& st = s.cpl->stats();
    std::cout << fmt::format("# M0 {:.6f} rho_ref {:.9f} solid {}\n", st.mass_initial, st.rho_ref,
                             st.solid_cells);
    std::cout << "# step x_c V solid covered uncovered M_cov M_unc M_wall dM (exact) rho_mean\n";
    for (int i = 0; i < steps; i += every) {
      if (i % 50 == 0) sph->V = {0.02 * std::cos(2 * std::numbers::pi * i / 2000.0), 0, 0};
      s.run(every);
      double M, px, py, pz;
      s.fluid->totals(M, px, py, pz);
      const double nf = double(s.fluid->extent().cells()) - double(st.solid_cells);
      std::cout << fmt::format("{} {:.4f} {:+.5f} {} {} {} {:.6f} {:.6f} {:+.6f} {:+.6f} {:.8f}\n",
                               i + every, sph->centre()[0], sph->V[0], st.solid_cells, st.covered,
                               st.uncovered, st.mass_covered, st.mass_uncovered, st.mass_wall,
                               M - st.mass_initial, M / nf);
    }
    return 0;
  }
  if (what == "massdrift") {
    // massdrift [mass_correction_limit] [mass_correction 0|1]: the long test's oscillating
    // sphere (R 5, 32x20x20 periodic, amplitude 0.02, period 2000, 20000 steps)
    capsim::coupling::BounceBackParams cp;
    if (argc > 2) cp.mass_correction_limit = std::atof(argv[2]);
    if (argc > 3) cp.mass_correction = std::atoi(argv[3]) != 0;
    auto osc = oscillating_sphere(cp);
    Sim& s = *osc.sim;
    RigidSphere* sph = osc.sphere;
    double w1 = 0, w2 = 0;
    for (int i = 0; i < 20000; i += 50) {
      sph->V = {0.02 * std::cos(2 * std::numbers::pi * i / 2000.0), 0, 0};
      s.run(50);
      const double d = std::abs(s.cpl->mass_drift());
      (i < 10000 ? w1 : w2) = std::max(i < 10000 ? w1 : w2, d);
      if (i % 2000 == 0)
        std::cout << fmt::format("step {} drift {:+.3e} ledger/M0 {:+.3e}\n", i + 50,
                                 s.cpl->mass_drift(),
                                 s.cpl->stats().ledger() / s.cpl->stats().mass_initial);
    }
    std::cout << fmt::format("limit {} correction {}: max |dM/M| first half {:.3e}, second half "
                             "{:.3e}\n",
                             cp.mass_correction_limit, cp.mass_correction, w1, w2);
    return 0;
  }
#if __has_include(<capsim/body/lsm_shell.hpp>)
  if (what == "capsule") {
    // capsule n R subdivisions k mass steps [average 0|1] [guard 0|1]: one live lsm_shell
    // capsule in shear (mass <= 0: neutrally buoyant); guard 0 runs past the stability check.
    if (argc < 8) {
      std::cout << "usage: capsule n R subdivisions k mass steps [average] [guard]\n";
      return 2;
    }
    const auto [n, sub, steps, R, k, mass] = shell_args(argv);
    const bool avg = argc > 8 ? std::atoi(argv[8]) != 0 : true;
    const bool guard = argc > 9 ? std::atoi(argv[9]) != 0 : true;
    try {
      const auto r = run_capsule_shear(n, R, sub, k, mass, 0.02, steps, avg, 1, guard);
      std::cout << fmt::format("n {} R {} sub {} k {} avg {}: mass {:.4f} alpha dt/m {:.4f} "
                               "(limit {:.3f}, min mass {:.4f}): Omega/(gamma/2) {:.4f} slip "
                               "{:+.3e} vz {:+.2e} max |r-R|/R {:.3e} {} steps {:.1f} s\n",
                               n, R, sub, k, avg, r.mass, r.ratio, r.limit, r.min_mass,
                               r.omega_ratio, r.slip, r.vz, r.rdev, r.steps, r.seconds);
    } catch (const std::exception& e) {
      std::cout << "stopped: " << e.what() << "\n";
      return 1;
    }
    return 0;
  }
  if (what == "breathing") {
    // breathing n R subdivisions k mass steps [trace]: trace writes "step r_vacuum r_fluid"
    if (argc < 8) {
      std::cout << "usage: breathing n R subdivisions k mass steps [trace file]\n";
      return 2;
    }
    const auto [n, sub, steps, R, k, mass] = shell_args(argv);
    std::vector<double> tr[2];
    for (bool fl : {false, true}) {
      const auto b = run_breathing(fl, n, R, sub, k, mass, 0.01, steps, &tr[fl]);
      std::cout << fmt::format("{}: omega {:.5f} (period {:.1f}), log decrement/period {:.4f}, "
                               "{} periods, {:.1f} s\n",
                               fl ? "in fluid" : "vacuum  ", b.omega,
                               2 * std::numbers::pi / b.omega, b.decrement, b.periods, b.seconds);
    }
    if (argc > 8) {
      std::ofstream out(argv[8]);
      for (std::size_t i = 0; i < tr[0].size(); ++i)
        out << fmt::format("{} {:.9f} {:.9f}\n", i + 1, tr[0][i], tr[1][i]);
    }
    return 0;
  }
  if (what == "breathing_model") {
    // breathing_model n R subdivisions k mass steps [lbm_n] [window]: the lumped-fluid model of
    // the breathing case on the real shell (run_breathing_model), its terms added one at a
    // time. Each row: the crossing fit of run_breathing over `steps`, the ring-down fit over the
    // first `window` steps (default 120); lbm_n > 0 also runs the LBM case in an lbm_n^3 box
    // (window + 40 steps) and gives each row's largest |r_model - r_LBM| over the window,
    // relative to the initial displacement eps R.
    if (argc < 8) {
      std::cout << "usage: breathing_model n R subdivisions k mass steps [lbm_n] [window]\n";
      return 2;
    }
    const auto [n, sub, steps, R, k, mass] = shell_args(argv);
    const int lbm_n = argc > 8 ? std::atoi(argv[8]) : 0;
    const std::size_t window = argc > 9 ? std::size_t(std::atoi(argv[9])) : 120;
    const double eps = 0.01;
    std::vector<double> lbm_trace;
    BreathingResult ref;
    Ringdown ref_rd;
    if (lbm_n > 0) {
      ref = run_breathing(true, lbm_n, R, sub, k, mass, eps, std::int64_t(window) + 40, &lbm_trace);
      ref_rd = ringdown_fit(lbm_trace, window);
      // the enclosed fluid as the coupling sees it (V_0 of the "cells" rows): fluid cells
      // inside the middle layer after the first geometry update, same shell, same expansion
      capsim::LbmD3Q19Params fp;
      fp.nx = fp.ny = fp.nz = lbm_n;
      fp.bottom_wall = fp.top_wall = false;
      Sim s(fp);
      capsim::body::ShellParams sp;
      sp.center = {0.5 * (lbm_n - 1) + 0.013, 0.5 * (lbm_n - 1) - 0.021, 0.5 * (lbm_n - 1) + 0.007};
      sp.radius = R;
      sp.subdivisions = sub;
      sp.k = k;
      sp.integrator.mass = mass;
      auto* sh = s.add(std::make_unique<capsim::body::LsmShell>("capsule", sp, "bodies[0]"));
      auto& nd = sh->nodes();
      for (std::size_t i = 0; i < nd.size(); ++i) {
        nd.x[i] = sp.center[0] + (1 + eps) * (nd.x[i] - sp.center[0]);
        nd.y[i] = sp.center[1] + (1 + eps) * (nd.y[i] - sp.center[1]);
        nd.z[i] = sp.center[2] + (1 + eps) * (nd.z[i] - sp.center[2]);
      }
      s.start();
      const auto f = s.fluid->fields();
      const auto e = s.fluid->extent();
      const double rmid = R - sp.layer_spacing * (sp.layers - 1) / 2.0;
      std::size_t inside = 0;
      for (int z = 0; z < lbm_n; ++z)
        for (int y = 0; y < lbm_n; ++y)
          for (int x = 0; x < lbm_n; ++x)
            if (f.flags[std::size_t(e.index(x, y, z))] == capsim::cell_fluid &&
                std::hypot(x - sp.center[0], y - sp.center[1], z - sp.center[2]) < rmid)
              ++inside;
      std::cout << fmt::format("# LBM {}^3: enclosed fluid cells after the first geometry "
                               "update: {}\n",
                               lbm_n, inside);
    }
    std::cout << fmt::format("# breathing model, R {} sub {} k {} M {}; crossing fit over {} "
                             "steps, ring-down fit over the first {}\n",
                             R, sub, k, mass, steps, window);
    std::cout << "| model | V_0 | crossing omega | crossing decrement | ring-down omega | "
                 "ring-down decrement | max dr / (eps R) vs LBM | s |\n"
                 "|---|---|---|---|---|---|---|---|\n";
    struct Row {
      const char* name;
      BreathingModelTerms t;
    };
    const Row rows[] = {
        {"vacuum shell", {}},
        {"+ enclosed gas, V_0 = polyhedron", {.inner_pressure = true}},
        {"+ enclosed gas, V_0 = lattice cells", {.inner_pressure = true, .cell_volume = true}},
        {"gas + enclosed added mass",
         {.inner_pressure = true, .cell_volume = true, .inner_added_mass = true}},
        {"gas + outer radiation",
         {.inner_pressure = true, .cell_volume = true, .outer_radiation = true}},
        {"gas + viscous", {.inner_pressure = true, .cell_volume = true, .viscous = true}},
        {"gas + added mass + radiation",
         {.inner_pressure = true,
          .cell_volume = true,
          .inner_added_mass = true,
          .outer_radiation = true}},
        {"gas + added mass + radiation + viscous",
         {.inner_pressure = true,
          .cell_volume = true,
          .inner_added_mass = true,
          .outer_radiation = true,
          .viscous = true}},
        {"radiation + viscous, no enclosed fluid", {.outer_radiation = true, .viscous = true}},
        {"all terms, coupling's timing",
         {.inner_pressure = true,
          .cell_volume = true,
          .inner_added_mass = true,
          .outer_radiation = true,
          .viscous = true,
          .explicit_coupling = true}},
    };
    for (const Row& row : rows) {
      double v0 = 0;
      std::vector<double> tr;
      const auto b = run_breathing_model(row.t, n, R, sub, k, mass, eps, steps, &v0, &tr);
      const Ringdown rd = ringdown_fit(tr, window);
      std::cout << fmt::format(
          "| {} | {} | {:.4f} | {:.3f} | {:.4f} | {:.2f} | {} | {:.1f} |\n", row.name,
          row.t.inner_pressure ? fmt::format("{:.1f}", v0) : "-", b.omega, b.decrement, rd.omega,
          rd.decrement,
          lbm_n > 0 ? fmt::format("{:.3f}", trace_deviation(tr, lbm_trace, window, eps * R)) : "-",
          b.seconds);
    }
    if (lbm_n > 0)
      std::cout << fmt::format("| LBM, {}^3 periodic, {} steps | - | - | - | {:.4f} | {:.2f} | 0 "
                               "| {:.1f} |\n",
                               lbm_n, window + 40, ref_rd.omega, ref_rd.decrement, ref.seconds);
    return 0;
  }
#endif
  if (what == "drag" || what == "all") {
    // drag [offset] [a ...]: per radius a_h from c ~ 0.004, then c ~ 0.02, 0.08, 0.2; the
    // sphere's centre at `offset` from a lattice node (each axis) in every box
    const double off = what == "drag" && argc > 2 ? std::atof(argv[2]) : 0.013;
    std::vector<double> radii;
    for (int i = 3; what == "drag" && i < argc; ++i)
      radii.push_back(std::atof(argv[i]));
    if (radii.empty()) radii = {2.5, 3.5, 4.5};
    std::cout << fmt::format("# drag, simple cubic array, tau = 1, fully periodic, body force "
                             "1e-6, centre offset {} from a node\n",
                             off);
    std::cout << "| a | L | c | solid cells | K | K_SA(c) | a_h (from c=0.004) | error with a_h | "
                 "steps | imbalance | s |\n";
    std::cout << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (double a : radii) {
      const int Ld = int(std::lround(a * std::cbrt(4.0 * std::numbers::pi / (3.0 * 0.004))));
      const auto d = run_drag(Ld, a, off);
      const double ah = fit_radius(d);
      std::cout << fmt::format(
          "| {} | {} | {:.4f} | {} | {:.4f} | {:.4f} | {:.4f} | (fit) | {} | {:.1e} | {:.1f} |\n",
          a, Ld, d.c, d.solid, d.K, d.K_theory, ah, d.steps, d.imbalance, d.seconds);
      for (double c : {0.02, 0.08, 0.2}) {
        const int L = int(std::lround(a * std::cbrt(4.0 * std::numbers::pi / (3.0 * c))));
        const auto r = run_drag(L, a, off);
        std::cout << fmt::format(
            "| {} | {} | {:.4f} | {} | {:.4f} | {:.4f} | {:.4f} | {:+.4f} | {} | {:.1e} | {:.1f} "
            "|\n",
            a, L, r.c, r.solid, r.K, r.K_theory, ah, drag_error_with(r, ah), r.steps, r.imbalance,
            r.seconds);
      }
    }
  }
  if (what == "dragtau") {
    // dragtau L a offset tau...: hydrodynamic radius of one box against tau (g scaled with
    // nu so that U stays the same)
    const int L = std::atoi(argv[2]);
    const double a = std::atof(argv[3]), off = std::atof(argv[4]);
    std::cout << "| tau | L | a | offset | solid cells | a_h | a_h - a | steps | imbalance | s |\n";
    std::cout << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (int i = 5; i < argc; ++i) {
      const double tau = std::atof(argv[i]);
      const auto r = run_drag(L, a, off, tau, 1e-6 * (tau - 0.5) * 2.0, 1e-6, 200000);
      const double ah = fit_radius(r);
      std::cout << fmt::format("| {} | {} | {} | {} | {} | {:.4f} | {:+.4f} | {} | {:.1e} | {:.1f} "
                               "|\n",
                               tau, L, a, off, r.solid, ah, ah - a, r.steps, r.imbalance,
                               r.seconds);
    }
  }
  if (what == "couette" || what == "all") {
    std::cout << "\n# Couette over a plate, nz = 20, V = 0.01, tau = 1\n";
    std::cout << "| plate height h | fitted wall | expected (ceil(h) - 1/2) | h - wall | max |u - "
                 "linear|/V | s |\n";
    std::cout << "|---|---|---|---|---|---|\n";
    for (double h : {2.5, 2.75, 3.0, 3.25}) {
      const auto r = run_couette(h);
      std::cout << fmt::format("| {} | {:.6f} | {:.2f} | {:+.3f} | {:.1e} | {:.2f} |\n", h,
                               r.wall_fit, r.wall_expected, h - r.wall_fit, r.max_dev, r.seconds);
    }
  }
  if (what == "shear" || what == "all") {
    std::cout << "\n# free rigid sphere in simple shear, V = 0.02, mean over the 2nd half\n";
    std::cout << "| n | a | average_two_steps | Omega/(gamma/2) | slip | steps | s |\n";
    std::cout << "|---|---|---|---|---|---|---|\n";
    for (auto [n, a] : {std::pair{24, 3.0}, std::pair{32, 4.0}})
      for (bool avg : {false, true}) {
        const auto r = run_shear(n, a, 0.02, 4000, avg);
        std::cout << fmt::format("| {} | {} | {} | {:.4f} | {:+.2e} | {} | {:.1f} |\n", n, a, avg,
                                 r.omega_ratio, r.slip, r.steps, r.seconds);
      }
  }
  return 0;
}
