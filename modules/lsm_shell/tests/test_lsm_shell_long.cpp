// Long (label `long`) validation of lsm_shell: breathing mode of the paper's shell at the
// paper's spring constant, with both integrators at the fluid time step.
// Reference: shared/guide/validation.md sec. 3 (thin spherical shell in vacuum).
#include "shell_test_util.hpp"

#include <capsim/body/lsm_shell.hpp>

#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>

using namespace capsim;

TEST_CASE("breathing mode at the paper's k_cap = 1e-4, RK4 and Verlet", "[lsm_shell][long]") {
  body::ShellParams p;
  p.center = {0, 0, 0};
  p.k = 1e-4;
  body::LsmShell s("capsule", p);
  const NodeSet eq = s.nodes();
  const std::size_t N = eq.size();
  const test::BreathingMode bm = test::breathing_mode(s);
  const double omega_eigen = std::sqrt(bm.lambda);
  const Eigen::VectorXd mode = bm.vector / bm.vector.cwiseAbs().maxCoeff();
  for (solid::Method m : {solid::Method::RK4, solid::Method::Verlet}) {
    body::LsmShell b("capsule", p);
    solid::Settings st = p.integrator;
    st.method = m;
    b.set_integrator(st);
    NodeSet& n = b.nodes();
    for (std::size_t i = 0; i < N; ++i) {
      n.x[i] += 1e-3 * mode[Eigen::Index(3 * i)];
      n.y[i] += 1e-3 * mode[Eigen::Index(3 * i + 1)];
      n.z[i] += 1e-3 * mode[Eigen::Index(3 * i + 2)];
    }
    const int steps = int(6 * 2 * M_PI / omega_eigen);
    std::vector<double> sig;
    const double e0 = b.elastic_energy();
    double emin = e0, emax = e0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int t = 0; t < steps; ++t) {
      double proj = 0;
      for (std::size_t i = 0; i < N; ++i)
        proj += (n.x[i] - eq.x[i]) * mode[Eigen::Index(3 * i)] +
                (n.y[i] - eq.y[i]) * mode[Eigen::Index(3 * i + 1)] +
                (n.z[i] - eq.z[i]) * mode[Eigen::Index(3 * i + 2)];
      sig.push_back(proj);
      b.advance(StepInfo{t, 1.0, 1});
      const double e = b.elastic_energy() + b.kinetic_energy();
      emin = std::min(emin, e);
      emax = std::max(emax, e);
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double omega_sim = 2 * M_PI / test::period_from_crossings(sig, 1.0);
    std::printf("paper shell k = 1e-4, %s: omega eigen %.6g, simulated %.6g (%.2e rel), "
                "period %.1f steps, energy range %.2e rel, %d steps in %.2f s\n",
                solid::to_string(m), omega_eigen, omega_sim, omega_sim / omega_eigen - 1,
                2 * M_PI / omega_sim, (emax - emin) / e0, steps, wall);
    CHECK(omega_sim == Approx(omega_eigen).epsilon(0.002));
    CHECK((emax - emin) / e0 < 1e-3);
  }
}
