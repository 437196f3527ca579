// coupling_cases.hpp -- validation cases of the bounce_back coupling with the lbm_d3q19 fluid,
// shared by the tests (small sizes) and tools/validation_main.cpp (the tables of
// docs/validation/coupling.md). Each returns its error measure and its wall time.
#pragma once

#include "coupling_test_bodies.hpp"

#include <capsim/core/scheduler.hpp>
#include <capsim/coupling/bounce_back.hpp>
#include <capsim/fluid/lbm_d3q19.hpp>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>

namespace capsim::cbtest {

struct Sim {
  System sys{Units::paper()};
  coupling::BounceBack* cpl = nullptr;
  LbmD3Q19* fluid = nullptr;
  std::unique_ptr<Scheduler> sched;
  Sim(const LbmD3Q19Params& fp, coupling::BounceBackParams cp = {}) {
    auto f = std::make_unique<LbmD3Q19>(fp);
    fluid = f.get();
    sys.fluid = std::move(f);
    auto c = std::make_unique<coupling::BounceBack>(cp);
    cpl = c.get();
    sys.coupling = std::move(c);
  }
  template <class B>
  B* add(std::unique_ptr<B> b) {
    B* p = b.get();
    sys.bodies.push_back(std::move(b));
    return p;
  }
  void start() {
    std::vector<ElasticBody*> ptrs;
    for (auto& b : sys.bodies)
      ptrs.push_back(b.get());
    sys.coupling->bind(*sys.fluid, ptrs);
    RunConfig rc;
    rc.threads = 1;
    rc.check_interval = 100;
    sched = std::make_unique<Scheduler>(sys, rc);
    sched->initialise();
  }
  void run(std::int64_t n) { sched->run(n); }
};

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// --- Drag on a simple cubic array of fixed spheres -------------------------------------------
/// Sangani & Acrivos (1982) series for the simple cubic array, chi = c^(1/3):
/// 1/K = 1 - 1.7601 chi + chi^3 - 1.5593 chi^6 + 3.9799 chi^8 - 3.0734 chi^10.
inline double drag_theory(double c) {
  const double x = std::cbrt(c);
  return 1.0 / (1.0 - 1.7601 * x + c - 1.5593 * c * c + 3.9799 * std::pow(x, 8) -
                3.0734 * std::pow(x, 10));
}
struct DragResult {
  int L;
  double a, c, K, K_theory, U, F, seconds;
  std::int64_t steps;
};
/// Fully periodic box L^3 (both walls off), pinned sphere radius a (icosphere level 3 or 4) at
/// the centre, body force g along x on the fluid. Runs until the superficial velocity changes by
/// less than tol per 100 steps. K = g L^3 / (6 pi mu a U).
inline DragResult run_drag(int L, double a, double tau = 1.0, double g = 1e-6, double tol = 1e-6,
                           std::int64_t max_steps = 40000) {
  const auto t0 = std::chrono::steady_clock::now();
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = L;
  fp.tau = tau;
  fp.bottom_wall = fp.top_wall = false;
  fp.body_force = {g, 0, 0};
  Sim s(fp);
  const double o = 0.5 * (L - 1) + 0.013; // off the lattice symmetry planes by a little
  s.add(std::make_unique<RigidSphere>("sphere", std::array<double, 3>{o, o, o}, a,
                                      a > 8 ? 5 : (a > 4 ? 4 : 3)));
  s.start();
  auto superficial = [&] {
    const auto f = s.fluid->fields();
    double sum = 0;
    for (std::size_t i = 0; i < f.ux.size(); ++i)
      if (f.flags[i] == cell_fluid) sum += f.rho[i] * f.ux[i];
    return sum / double(f.ux.size());
  };
  double U = 0, prev = -1;
  std::int64_t steps = 0;
  while (steps < max_steps) {
    s.run(100);
    steps += 100;
    U = superficial();
    if (std::abs(U - prev) < tol * std::abs(U)) break;
    prev = U;
  }
  const double nu = (tau - 0.5) / 3.0, mu = nu; // rho ~ 1
  const double F = g * double(L) * L * L;
  DragResult r;
  r.L = L;
  r.a = a;
  r.c = 4.0 * std::numbers::pi * a * a * a / (3.0 * L * L * L);
  r.K = F / (6 * std::numbers::pi * mu * a * U);
  r.K_theory = drag_theory(r.c);
  r.U = U;
  r.F = F;
  r.steps = steps;
  r.seconds = seconds_since(t0);
  return r;
}
/// Hydrodynamic radius: the a_h for which F/(6 pi mu a_h U) = K_theory(4 pi a_h^3/(3 L^3)).
inline double fit_radius(const DragResult& r, double tau = 1.0) {
  const double mu = (tau - 0.5) / 3.0;
  auto f = [&](double ah) {
    const double c = 4.0 * std::numbers::pi * ah * ah * ah / (3.0 * r.L * r.L * r.L);
    return r.F / (6 * std::numbers::pi * mu * ah * r.U) - drag_theory(c);
  };
  double lo = 0.5 * r.a, hi = 1.5 * r.a;
  for (int i = 0; i < 100; ++i) {
    const double m = 0.5 * (lo + hi);
    (f(lo) > 0) == (f(m) > 0) ? lo = m : hi = m;
  }
  return 0.5 * (lo + hi);
}
/// K predicted for the run with the hydrodynamic radius a_h: the error measure of the table.
inline double drag_error_with(const DragResult& r, double ah, double tau = 1.0) {
  const double mu = (tau - 0.5) / 3.0;
  const double c = 4.0 * std::numbers::pi * ah * ah * ah / (3.0 * r.L * r.L * r.L);
  const double K = r.F / (6 * std::numbers::pi * mu * ah * r.U);
  return K / drag_theory(c) - 1.0;
}

// --- Couette flow over a plate ----------------------------------------------------------------
struct CouetteResult {
  double height, wall_fit, wall_expected, max_dev, seconds;
};
/// Plate (open surface) at height h over the bottom wall, top wall moving at V: fits the linear
/// profile u(z) = V (z - z0)/(nz - 1/2 - z0) and returns the effective wall position z0.
inline CouetteResult run_couette(double h, int nz = 20, double V = 0.01, double tau = 1.0,
                                 std::int64_t steps = 12000) {
  const auto t0 = std::chrono::steady_clock::now();
  LbmD3Q19Params fp;
  fp.nx = 6;
  fp.ny = 5;
  fp.nz = nz;
  fp.tau = tau;
  fp.top_wall_velocity = V;
  Sim s(fp);
  s.add(std::make_unique<Plate>("plate", fp.nx + 1, fp.ny + 1, h));
  s.start();
  s.run(steps);
  const auto f = s.fluid->fields();
  const double top = nz - 0.5;
  // z0 from the two top fluid cells (the profile is linear): u = V (z - z0)/(top - z0)
  const auto e = s.fluid->extent();
  const double u1 = f.ux[std::size_t(e.index(2, 2, nz - 1))];
  const double u2 = f.ux[std::size_t(e.index(2, 2, nz - 2))];
  const double slope = u1 - u2;
  CouetteResult r;
  r.height = h;
  r.wall_fit = top - V / slope;
  // halfway between the last solid cell (z < h) and the first fluid cell (z >= h; a cell centre
  // on the surface is on the fluid side)
  r.wall_expected = std::ceil(h) - 0.5;
  r.max_dev = 0;
  for (int z = 0; z < nz; ++z) {
    const auto c = std::size_t(e.index(2, 2, z));
    if (f.flags[c] != cell_fluid) continue;
    const double ex = V * (z - r.wall_fit) / (top - r.wall_fit);
    r.max_dev = std::max(r.max_dev, std::abs(f.ux[c] - ex) / V);
  }
  r.seconds = seconds_since(t0);
  return r;
}

// --- Free sphere in simple shear ----------------------------------------------------------
struct ShearResult {
  double omega_ratio, slip, seconds;
  std::int64_t steps;
};
/// Couette cell (bottom wall at rest, top wall at V); a free neutrally buoyant rigid sphere at
/// mid-height starts at rest in the linear profile (initialised). Measures Omega_y/(gamma/2)
/// and (V_x - u(z_c))/u(z_c) after `steps`.
inline ShearResult run_shear(int n, double a, double V = 0.02, std::int64_t steps = 3000,
                             bool average = true) {
  const auto t0 = std::chrono::steady_clock::now();
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = n;
  fp.top_wall_velocity = V;
  Sim s(fp, coupling::BounceBackParams{.average_two_steps = average});
  const double zc = 0.5 * (n - 1);
  const double c0 = 0.5 * (n - 1) + 0.013;
  auto* sph = s.add(
      std::make_unique<RigidSphere>("sphere", std::array<double, 3>{c0, c0, zc}, a, a > 4 ? 4 : 3));
  const double vol = 4.0 / 3.0 * std::numbers::pi * a * a * a;
  sph->set_mass(vol, 0.4 * vol * a * a);
  sph->mode = RigidSphere::Mode::free;
  const double H = n, gamma = V / H;
  // linear profile u = gamma (z + 1/2)
  {
    const auto e = s.fluid->extent();
    std::vector<std::int64_t> cells;
    std::vector<double> rho, ux, uy, uz;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          cells.push_back(e.index(x, y, z));
          rho.push_back(1.0);
          ux.push_back(gamma * (z + 0.5));
          uy.push_back(0);
          uz.push_back(0);
        }
    s.fluid->reinitialise(cells, rho, ux, uy, uz);
  }
  s.start();
  s.run(steps / 2);
  // mean over the second half (covering/uncovering makes the instantaneous values noisy)
  double om = 0, vx = 0;
  const std::int64_t m = steps - steps / 2;
  for (std::int64_t i = 0; i < m; ++i) {
    s.run(1);
    om += sph->Omega[1];
    vx += sph->V[0];
  }
  ShearResult r;
  const double u_c = gamma * (zc + 0.5);
  // vorticity of u = gamma (z + 1/2) e_x is +gamma e_y: the torque-free sphere spins at +gamma/2
  r.omega_ratio = om / double(m) / (0.5 * gamma);
  r.slip = (vx / double(m) - u_c) / u_c;
  r.steps = steps;
  r.seconds = seconds_since(t0);
  return r;
}

} // namespace capsim::cbtest
