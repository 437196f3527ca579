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

// --- The mass-drift case: a prescribed sphere oscillating in a periodic box ------------------
/// R 5 sphere at (15.3, 9.7, 9.4) in a 32x20x20 fully periodic box, started; the caller sets
/// its velocity (the long test: amplitude 0.02, period 2000 steps).
struct OscillatingSphere {
  std::unique_ptr<Sim> sim; // a Sim holds its scheduler by reference: keep it in place
  RigidSphere* sphere = nullptr;
};
inline OscillatingSphere oscillating_sphere(coupling::BounceBackParams cp = {}) {
  LbmD3Q19Params fp;
  fp.nx = 32;
  fp.ny = fp.nz = 20;
  fp.bottom_wall = fp.top_wall = false;
  OscillatingSphere o{std::make_unique<Sim>(fp, cp), nullptr};
  o.sphere = o.sim->add(
      std::make_unique<RigidSphere>("sphere", std::array<double, 3>{15.3, 9.7, 9.4}, 5.0, 3));
  o.sphere->mode = RigidSphere::Mode::prescribed;
  o.sim->start();
  return o;
}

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
  double a, c, K, K_theory, U, F, tau, seconds;
  double offset;         ///< centre - nearest lattice node, along each axis [dx]
  std::size_t solid = 0; ///< solid cells of the sphere
  double imbalance = 0;  ///< (g N_fluid - F_sphere)/(g N_fluid) at the end: distance from steady
  std::int64_t steps;
};
/// Fully periodic box L^3 (both walls off), pinned sphere radius a (icosphere level 3 or 4),
/// body force g along x on the fluid. The centre sits at `offset` (each axis) from a lattice
/// node, the same node-relative position for every L: the solid cells of the sphere, and with
/// them its hydrodynamic radius, depend on where the centre lies in the lattice cell (a = 3.5:
/// 179 solid cells at offset 0.013, 160 at 0.513; docs/validation/coupling.md sec. 4), so a
/// radius fitted in one box only carries over to the others at the same offset. Runs until the
/// superficial velocity changes by less than tol per 100 steps. K = g L^3 / (6 pi mu a U).
inline DragResult run_drag(int L, double a, double offset = 0.013, double tau = 1.0,
                           double g = 1e-6, double tol = 1e-6, std::int64_t max_steps = 40000) {
  const auto t0 = std::chrono::steady_clock::now();
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = L;
  fp.tau = tau;
  fp.bottom_wall = fp.top_wall = false;
  fp.body_force = {g, 0, 0};
  Sim s(fp);
  // (L - 1)/2: for even L the lower of the two middle nodes (offset > 1 moves the sphere by
  // whole nodes, e.g. across the periodic seams: the same drag, test_coupling_lbm).
  const double o = double((L - 1) / 2) + offset;
  s.add(std::make_unique<RigidSphere>("sphere", std::array<double, 3>{o, o, o}, a,
                                      a > 8 ? 5 : (a > 4 ? 4 : 3)));
  s.start();
  std::size_t nf = 0;
  auto superficial = [&] {
    const auto f = s.fluid->fields();
    double sum = 0;
    nf = 0;
    for (std::size_t i = 0; i < f.ux.size(); ++i)
      if (f.flags[i] == cell_fluid) {
        sum += f.rho[i] * f.ux[i];
        ++nf;
      }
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
  r.offset = offset;
  r.tau = tau;
  r.c = 4.0 * std::numbers::pi * a * a * a / (3.0 * L * L * L);
  r.K = F / (6 * std::numbers::pi * mu * a * U);
  r.K_theory = drag_theory(r.c);
  r.U = U;
  r.F = F;
  r.solid = std::size_t(L) * L * L - nf;
  r.imbalance = (g * double(nf) - s.cpl->body_force(0)[0]) / (g * double(nf));
  r.steps = steps;
  r.seconds = seconds_since(t0);
  return r;
}
/// Hydrodynamic radius: the a_h for which F/(6 pi mu a_h U) = K_theory(4 pi a_h^3/(3 L^3)).
inline double fit_radius(const DragResult& r) {
  const double mu = (r.tau - 0.5) / 3.0;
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
inline double drag_error_with(const DragResult& r, double ah) {
  const double mu = (r.tau - 0.5) / 3.0;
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
  double omega_ratio, slip, seconds, body_ratio, body_limit;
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
  // A rigid body's nodes move together: the guard judges its rigid motion (motion() free).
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
  r.body_ratio = s.cpl->stability(0).alpha_body / vol;
  r.body_limit = s.cpl->stability_limit();
  r.slip = (vx / double(m) - u_c) / u_c;
  r.steps = steps;
  r.seconds = seconds_since(t0);
  return r;
}

} // namespace capsim::cbtest

// --- Live lsm_shell capsule --------------------------------------------------------------
#if __has_include(<capsim/body/lsm_shell.hpp>)
#include <capsim/body/lsm_shell.hpp>
namespace capsim::cbtest {
struct CapsuleResult {
  double omega_ratio = 0, slip = 0, vz = 0, rdev = 0, ratio = 0, limit = 0, min_mass = 0;
  double mass = 0, seconds = 0;
  std::int64_t steps = 0;
};
/// Neutrally buoyant mass per node of a shell: fluid density (1) x shell volume / all nodes.
inline double shell_neutral_mass(double R, int layers, double spacing, int subdivisions) {
  const double Ri = R - (layers - 1) * spacing;
  const double nodes = double(layers) * (10.0 * std::pow(4.0, subdivisions) + 2.0);
  return 4.0 / 3.0 * std::numbers::pi * (R * R * R - Ri * Ri * Ri) / nodes;
}
/// lsm_shell capsule (3 layers, spacing 1.5) centred in an n^3 Couette cell (bottom wall at
/// rest, top wall at V); fluid inside and outside started in the linear profile, the shell at
/// rest. Mean over the second half of `steps` of Omega_y/(gamma/2), (V_x - u(z_c))/u(z_c), and
/// the largest |r - R0|/R0 of the outer layer seen. mass <= 0: the neutrally buoyant mass.
inline CapsuleResult run_capsule_shear(int n, double R, int subdivisions, double k, double mass,
                                       double V = 0.02, std::int64_t steps = 3000,
                                       bool average = true, int substeps = 1, bool guard = true) {
  const auto t0 = std::chrono::steady_clock::now();
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = n;
  fp.top_wall_velocity = V;
  Sim s(fp, coupling::BounceBackParams{.average_two_steps = average, .check_stability = guard});
  const double zc = 0.5 * (n - 1);
  body::ShellParams sp;
  sp.center = {0.5 * (n - 1) + 0.013, 0.5 * (n - 1) - 0.021, zc};
  sp.radius = R;
  sp.subdivisions = subdivisions;
  sp.k = k;
  sp.integrator.mass = mass > 0 ? mass : shell_neutral_mass(R, 3, 1.5, subdivisions);
  sp.integrator.substeps = substeps;
  auto* sh = s.add(std::make_unique<body::LsmShell>("capsule", sp, "bodies[0]"));
  const double gamma = V / n;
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
  CapsuleResult r;
  r.mass = sp.integrator.mass;
  r.steps = steps;
  s.start(); // throws ConfigError bodies[0].mass when too light
  const auto& st = s.cpl->stability(0);
  r.ratio = st.ratio;
  r.limit = st.limit;
  r.min_mass = st.min_mass;
  const auto& nd = sh->nodes();
  const std::size_t np = sh->nodes_per_layer(), N = nd.size();
  auto measure = [&](double& om, double& vx, double& vz, double& rdev) {
    double c[3] = {0, 0, 0}, v[3] = {0, 0, 0};
    for (std::size_t i = 0; i < N; ++i) {
      c[0] += nd.x[i], c[1] += nd.y[i], c[2] += nd.z[i];
      v[0] += nd.vx[i], v[1] += nd.vy[i], v[2] += nd.vz[i];
    }
    for (double& a : c)
      a /= double(N);
    for (double& a : v)
      a /= double(N);
    double L = 0, I = 0;
    for (std::size_t i = 0; i < N; ++i) {
      const double x = nd.x[i] - c[0], z = nd.z[i] - c[2];
      L += z * (nd.vx[i] - v[0]) - x * (nd.vz[i] - v[2]);
      I += x * x + z * z;
    }
    om = L / I;
    vx = v[0];
    vz = v[2];
    for (std::size_t i = 0; i < np; ++i) {
      const double d = std::hypot(nd.x[i] - c[0], nd.y[i] - c[1], nd.z[i] - c[2]);
      rdev = std::max(rdev, std::abs(d - R) / R);
    }
  };
  s.run(steps / 2);
  double om = 0, vx = 0, vz = 0;
  const std::int64_t m = steps - steps / 2;
  for (std::int64_t i = 0; i < m; i += 10) {
    s.run(10);
    double o, a, b;
    measure(o, a, b, r.rdev);
    om += o;
    vx += a;
    vz += b;
  }
  const double cnt = double((m + 9) / 10);
  const double u_c = gamma * (zc + 0.5);
  r.omega_ratio = om / cnt / (0.5 * gamma);
  r.slip = (vx / cnt - u_c) / u_c;
  r.vz = vz / cnt;
  r.seconds = seconds_since(t0);
  return r;
}
} // namespace capsim::cbtest
#endif

// --- Couette flow over a real lsm_substrate held in place ------------------------------------
#if __has_include(<capsim/body/lsm_substrate.hpp>)
#include <capsim/body/lsm_substrate.hpp>
namespace capsim::cbtest {
/// As run_couette, with the plate replaced by an lsm_substrate (nz_s layers, spacing 1, origin
/// z0 so the top surface is at z0 + nz_s - 1) whose nodes are all held in place (fixed).
inline CouetteResult run_couette_substrate(double z0, int nz_s = 4, int nz = 20, double V = 0.01,
                                           std::int64_t steps = 12000) {
  const auto t0 = std::chrono::steady_clock::now();
  LbmD3Q19Params fp;
  fp.nx = 6;
  fp.ny = 5;
  fp.nz = nz;
  fp.top_wall_velocity = V;
  Sim s(fp);
  body::SubstrateParams sp;
  sp.nx = fp.nx + 2; // nodes -0.5 .. nx + 0.5: the top surface spans the periodic box
  sp.ny = fp.ny + 2;
  sp.nz = nz_s;
  sp.origin = {-0.5, -0.5, z0};
  auto* sub = s.add(std::make_unique<body::LsmSubstrate>("substrate", sp, "bodies[0]"));
  std::fill(sub->nodes().fixed.begin(), sub->nodes().fixed.end(), std::uint8_t(1));
  s.start();
  s.run(steps);
  const auto f = s.fluid->fields();
  const double top = nz - 0.5;
  const auto e = s.fluid->extent();
  const double u1 = f.ux[std::size_t(e.index(2, 2, nz - 1))];
  const double u2 = f.ux[std::size_t(e.index(2, 2, nz - 2))];
  CouetteResult r;
  r.height = z0 + (nz_s - 1);
  r.wall_fit = top - V / (u1 - u2);
  r.wall_expected = std::ceil(r.height) - 0.5;
  r.max_dev = 0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < fp.ny; ++y)
      for (int x = 0; x < fp.nx; ++x) {
        const auto c = std::size_t(e.index(x, y, z));
        if (f.flags[c] != cell_fluid) continue;
        const double ex = V * (z - r.wall_fit) / (top - r.wall_fit);
        r.max_dev = std::max(r.max_dev, std::abs(f.ux[c] - ex) / V);
      }
  r.seconds = seconds_since(t0);
  return r;
}
} // namespace capsim::cbtest
#endif

// --- Breathing oscillation of a fluid-filled lsm_shell capsule ----------------------------
#if __has_include(<capsim/body/lsm_shell.hpp>)
namespace capsim::cbtest {
struct BreathingResult {
  double omega = 0, decrement = 0; // angular frequency [1/dt], log decrement per period
  double amp0 = 0, total_mass = 0, Ri = 0;
  int periods = 0;
  double seconds = 0;
};
/// Mean distance of the outer layer (the first np nodes) from the centre of mass of all nodes.
inline double outer_mean_radius(const NodeSet& nd, std::size_t np) {
  const std::size_t N = nd.size();
  double c[3] = {0, 0, 0};
  for (std::size_t i = 0; i < N; ++i)
    c[0] += nd.x[i], c[1] += nd.y[i], c[2] += nd.z[i];
  for (double& a : c)
    a /= double(N);
  double rm = 0;
  for (std::size_t i = 0; i < np; ++i)
    rm += std::hypot(nd.x[i] - c[0], nd.y[i] - c[1], nd.z[i] - c[2]);
  return rm / double(np);
}
/// The fit of run_breathing: frequency from the mean spacing of the upward crossings of
/// r - mean(r) (mean over the last 3/4, close to the equilibrium), log decrement per period
/// from the first and last maxima.
inline BreathingResult breathing_fit(const std::vector<double>& r) {
  BreathingResult b;
  double mean = 0;
  const std::size_t h = r.size() / 4;
  for (std::size_t i = h; i < r.size(); ++i)
    mean += r[i];
  mean /= double(r.size() - h);
  std::vector<double> up, peaks;
  for (std::size_t i = 1; i < r.size(); ++i) {
    const double a = r[i - 1] - mean, bb = r[i] - mean;
    if (a < 0 && bb >= 0) up.push_back(double(i - 1) + a / (a - bb));
    if (i + 1 < r.size() && r[i] > r[i - 1] && r[i] >= r[i + 1] && !up.empty())
      peaks.push_back(r[i] - mean);
  }
  b.periods = int(up.size()) - 1;
  if (up.size() >= 2) b.omega = 2 * std::numbers::pi * (up.size() - 1) / (up.back() - up.front());
  if (peaks.size() >= 2 && peaks.front() > 0 && peaks.back() > 0)
    b.decrement = std::log(peaks.front() / peaks.back()) / double(peaks.size() - 1);
  return b;
}

/// The fitted result of a breathing run's radius trace r(t), with the run's description.
inline BreathingResult breathing_result(const std::vector<double>& r, std::vector<double>* trace,
                                        double eps, double R, std::size_t N, double mass,
                                        std::chrono::steady_clock::time_point t0) {
  if (trace) *trace = r;
  BreathingResult b = breathing_fit(r);
  b.amp0 = eps * R;
  b.total_mass = double(N) * mass;
  b.Ri = R - 3.0;
  b.seconds = seconds_since(t0);
  return b;
}
/// Damped-sinusoid fit of the first `window` samples of r(t) (the ring-down right after the
/// release): r = c0 + e^(-gamma t) (a cos omega t + b sin omega t), least squares; (c0, a, b)
/// linear for given (omega, gamma), which are found on a grid refined three times around the
/// best point. Returns omega and the log decrement per period 2 pi gamma / omega.
struct Ringdown {
  double omega = 0, gamma = 0, decrement = 0, rms = 0; ///< rms: residual / initial amplitude
};
inline Ringdown ringdown_fit(const std::vector<double>& r, std::size_t window) {
  const std::size_t n = std::min(window, r.size());
  auto residual = [&](double om, double ga, double* rms_out) {
    double A[3][3] = {}, y[3] = {}, yy = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = double(i + 1), e = std::exp(-ga * t);
      const double phi[3] = {1.0, e * std::cos(om * t), e * std::sin(om * t)};
      for (int p = 0; p < 3; ++p) {
        y[p] += phi[p] * r[i];
        for (int q = 0; q < 3; ++q)
          A[p][q] += phi[p] * phi[q];
      }
      yy += r[i] * r[i];
    }
    // Cramer's rule (3x3, well conditioned for om > 0)
    auto det3 = [](const double m[3][3]) {
      return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
             m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
             m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const double d = det3(A);
    double x[3];
    for (int c = 0; c < 3; ++c) {
      double M[3][3];
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q)
          M[p][q] = q == c ? y[p] : A[p][q];
      x[c] = det3(M) / d;
    }
    const double res = yy - (x[0] * y[0] + x[1] * y[1] + x[2] * y[2]); // normal equations
    if (rms_out) *rms_out = std::sqrt(std::max(res, 0.0) / double(n)) / std::hypot(x[1], x[2]);
    return res;
  };
  double om0 = 0.05, om1 = 0.8, ga0 = 0.0, ga1 = 0.2, best_om = 0, best_ga = 0;
  for (int level = 0; level < 4; ++level) {
    double best = 1e300;
    const int m = 40;
    for (int i = 0; i <= m; ++i)
      for (int j = 0; j <= m; ++j) {
        const double om = om0 + (om1 - om0) * i / m, ga = ga0 + (ga1 - ga0) * j / m;
        const double e = residual(om, ga, nullptr);
        if (e < best) best = e, best_om = om, best_ga = ga;
      }
    const double dom = 2 * (om1 - om0) / m, dga = 2 * (ga1 - ga0) / m;
    om0 = std::max(1e-3, best_om - dom), om1 = best_om + dom;
    ga0 = std::max(0.0, best_ga - dga), ga1 = best_ga + dga;
  }
  Ringdown f;
  f.omega = best_om;
  f.gamma = best_ga;
  f.decrement = 2 * std::numbers::pi * best_ga / best_om;
  residual(best_om, best_ga, &f.rms);
  return f;
}
/// Largest |a(t) - b(t)| over the first `window` samples, relative to `scale` (the two runs
/// start from the same shell, so r(t) is compared directly, no mean removed).
inline double trace_deviation(const std::vector<double>& a, const std::vector<double>& b,
                              std::size_t window, double scale) {
  double d = 0;
  for (std::size_t i = 0; i < std::min({window, a.size(), b.size()}); ++i)
    d = std::max(d, std::abs(a[i] - b[i]));
  return d / scale;
}
/// The breathing runs' shell: centred in an n^3 box, slightly off the lattice's symmetry.
inline body::ShellParams breathing_shell(int n, double R, int sub, double k, double mass) {
  body::ShellParams sp;
  sp.center = {0.5 * (n - 1) + 0.013, 0.5 * (n - 1) - 0.021, 0.5 * (n - 1) + 0.007};
  sp.radius = R;
  sp.subdivisions = sub;
  sp.k = k;
  sp.integrator.mass = mass;
  return sp;
}
/// Shell (3 layers, spacing 1.5) expanded radially by eps (all nodes scaled about the centre),
/// released at rest; r(t) = mean distance of the outer layer from the centre of mass. fluid:
/// in a fully periodic n^3 D3Q19 box (fluid inside and outside, initially at rest), else in
/// vacuum. Frequency from the mean spacing of the upward crossings of r - mean(r), log decrement
/// from successive maxima.
inline BreathingResult run_breathing(bool fluid, int n, double R, int sub, double k, double mass,
                                     double eps, std::int64_t steps,
                                     std::vector<double>* trace = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  const body::ShellParams sp = breathing_shell(n, R, sub, k, mass);
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = n;
  fp.bottom_wall = fp.top_wall = false;
  Sim s(fp);
  auto own = std::make_unique<body::LsmShell>("capsule", sp, "bodies[0]");
  body::LsmShell* sh = own.get();
  if (fluid) s.add(std::move(own));
  NodeSet& nd = sh->nodes();
  const std::size_t N = nd.size(), np = sh->nodes_per_layer();
  for (std::size_t i = 0; i < N; ++i) {
    nd.x[i] = sp.center[0] + (1 + eps) * (nd.x[i] - sp.center[0]);
    nd.y[i] = sp.center[1] + (1 + eps) * (nd.y[i] - sp.center[1]);
    nd.z[i] = sp.center[2] + (1 + eps) * (nd.z[i] - sp.center[2]);
  }
  if (fluid) s.start();
  std::vector<double> r;
  r.reserve(std::size_t(steps));
  for (std::int64_t t = 0; t < steps; ++t) {
    if (fluid)
      s.run(1);
    else {
      std::fill(nd.fx.begin(), nd.fx.end(), 0.0);
      std::fill(nd.fy.begin(), nd.fy.end(), 0.0);
      std::fill(nd.fz.begin(), nd.fz.end(), 0.0);
      sh->advance(StepInfo{t, 1.0, 1});
    }
    r.push_back(outer_mean_radius(nd, np));
  }
  return breathing_result(r, trace, eps, R, N, mass, t0);
}
/// What the fluid adds to the real shell in run_breathing_model, one term at a time.
struct BreathingModelTerms {
  /// Enclosed fluid: isothermal mass-conserving gas, p_in = c_s^2 (M_in / V_f - rho0), c_s^2 =
  /// 1/3, V_f = V_0 + (V_in(t) - V_in(0)), V_in the volume enclosed by the inner surface.
  bool inner_pressure = false;
  /// V_0 = the lattice cells whose centres lie inside the inner surface at t = 0 (the enclosed
  /// fluid as the coupling sees it), else V_0 = V_in(0), the inner polyhedron's volume.
  bool cell_volume = false;
  /// Kinetic energy of the enclosed fluid in uniform compression u = U r / R_f (added mass
  /// 4 pi rho R_f^3 / 5 on the inner surface's volume mode, R_f = (3 V_0 / 4 pi)^(1/3)).
  bool inner_added_mass = false;
  /// Outer fluid: pulsating sphere in an unbounded compressible fluid, radiation impedance
  /// Z = rho c (ikR)/(1 + ikR) per area on the outer surface (mean normal velocity).
  bool outer_radiation = false;
  /// Viscous normal stresses: bulk viscosity zeta = 2 rho nu / 3 (D3Q19 BGK) of the uniform
  /// compression inside (-zeta dV_f/dt / V_f), shear 4 mu U / R of the flow U R^2/r^2 outside.
  bool viscous = false;
  /// The coupling's timing instead of forces at every RK4 stage: the force of step n from the
  /// positions x_n and the wall velocity (v_n + v_{n-1})/2, averaged with that of step n - 1
  /// and held fixed over the step (bounce_back with average_two_steps).
  bool explicit_coupling = false;
  double tau = 1.0; ///< BGK relaxation time: nu = (tau - 1/2)/3
};

/// Volume of a closed triangulated surface on its fluid-side orientation, S = (1/6) sum
/// a.(b x c) (coordinates relative to o; for a surface facing away from its enclosed fluid, as a
/// capsule's outer one, S = + the enclosed volume, for the inner one S = - the enclosed
/// volume), its gradient g = dS/dx_i (overwrites g) and the surface area.
inline double surface_volume(const Surface& s, const Vec3& o, const double* x, const double* y,
                             const double* z, double* gx, double* gy, double* gz, double& area) {
  double S = 0;
  area = 0;
  const std::size_t nf = s.face_count();
  for (std::size_t f = 0; f < nf; ++f)
    for (int v = 0; v < 3; ++v) {
      const std::size_t i = std::size_t(s.faces[3 * f + std::size_t(v)]);
      gx[i] = gy[i] = gz[i] = 0;
    }
  for (std::size_t f = 0; f < nf; ++f) {
    const std::size_t ia = std::size_t(s.faces[3 * f]), ib = std::size_t(s.faces[3 * f + 1]),
                      ic = std::size_t(s.faces[3 * f + 2]);
    const double a[3] = {x[ia] - o[0], y[ia] - o[1], z[ia] - o[2]};
    const double b[3] = {x[ib] - o[0], y[ib] - o[1], z[ib] - o[2]};
    const double c[3] = {x[ic] - o[0], y[ic] - o[1], z[ic] - o[2]};
    auto cross = [](const double* p, const double* q, double* r) {
      r[0] = p[1] * q[2] - p[2] * q[1];
      r[1] = p[2] * q[0] - p[0] * q[2];
      r[2] = p[0] * q[1] - p[1] * q[0];
    };
    double bc[3], ca[3], ab[3];
    cross(b, c, bc);
    cross(c, a, ca);
    cross(a, b, ab);
    S += (a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]) / 6.0;
    gx[ia] += bc[0] / 6.0, gy[ia] += bc[1] / 6.0, gz[ia] += bc[2] / 6.0;
    gx[ib] += ca[0] / 6.0, gy[ib] += ca[1] / 6.0, gz[ib] += ca[2] / 6.0;
    gx[ic] += ab[0] / 6.0, gy[ic] += ab[1] / 6.0, gz[ic] += ab[2] / 6.0;
    const double n[3] = {bc[0] + ca[0] + ab[0], bc[1] + ca[1] + ab[1], bc[2] + ca[2] + ab[2]};
    area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return S;
}

/// Lattice points (cell centres at integer coordinates) inside a closed triangulated surface:
/// winding number from the solid angles of its faces (Van Oosterom & Strackee 1983).
inline std::size_t cells_inside(const Surface& s, const NodeSet& nd) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (const std::int32_t i : s.faces) {
    const double p[3] = {nd.x[std::size_t(i)], nd.y[std::size_t(i)], nd.z[std::size_t(i)]};
    for (int d = 0; d < 3; ++d)
      lo[d] = std::min(lo[d], p[d]), hi[d] = std::max(hi[d], p[d]);
  }
  std::size_t count = 0;
  for (int cz = int(std::ceil(lo[2])); cz <= int(std::floor(hi[2])); ++cz)
    for (int cy = int(std::ceil(lo[1])); cy <= int(std::floor(hi[1])); ++cy)
      for (int cx = int(std::ceil(lo[0])); cx <= int(std::floor(hi[0])); ++cx) {
        double omega = 0;
        for (std::size_t f = 0; f < s.face_count(); ++f) {
          double v[3][3], len[3];
          for (int k = 0; k < 3; ++k) {
            const std::size_t i = std::size_t(s.faces[3 * f + std::size_t(k)]);
            v[k][0] = nd.x[i] - cx, v[k][1] = nd.y[i] - cy, v[k][2] = nd.z[i] - cz;
            len[k] = std::sqrt(v[k][0] * v[k][0] + v[k][1] * v[k][1] + v[k][2] * v[k][2]);
          }
          const double det = v[0][0] * (v[1][1] * v[2][2] - v[1][2] * v[2][1]) -
                             v[0][1] * (v[1][0] * v[2][2] - v[1][2] * v[2][0]) +
                             v[0][2] * (v[1][0] * v[2][1] - v[1][1] * v[2][0]);
          auto dot = [&](int p, int q) {
            return v[p][0] * v[q][0] + v[p][1] * v[q][1] + v[p][2] * v[q][2];
          };
          const double den = len[0] * len[1] * len[2] + dot(0, 1) * len[2] + dot(1, 2) * len[0] +
                             dot(2, 0) * len[1];
          omega += 2 * std::atan2(det, den);
        }
        if (std::abs(omega) > 2 * std::numbers::pi) ++count;
      }
  return count;
}

/// The breathing case of run_breathing (same shell, same expansion, same fit) on the real
/// lsm_shell network integrated with its RK4 in vacuum, plus the forces the fluid terms give,
/// evaluated at every RK4 stage (pressure p on a surface: F_i = -p dS/dx_i, the virtual work of
/// the fluid-side volume). n: the box of run_breathing, for the same centre (same lattice
/// cells). cells (out): the V_0 used.
inline BreathingResult run_breathing_model(const BreathingModelTerms& t, int n, double R, int sub,
                                           double k, double mass, double eps, std::int64_t steps,
                                           double* v0_used = nullptr,
                                           std::vector<double>* trace = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  const body::ShellParams sp = breathing_shell(n, R, sub, k, mass);
  body::LsmShell sh("capsule", sp);
  NodeSet& nd = sh.nodes();
  const std::size_t N = nd.size(), np = sh.nodes_per_layer();
  for (std::size_t i = 0; i < N; ++i) {
    nd.x[i] = sp.center[0] + (1 + eps) * (nd.x[i] - sp.center[0]);
    nd.y[i] = sp.center[1] + (1 + eps) * (nd.y[i] - sp.center[1]);
    nd.z[i] = sp.center[2] + (1 + eps) * (nd.z[i] - sp.center[2]);
  }
  const Surface* outer = nullptr;
  const Surface* inner = nullptr;
  for (const Surface& s : sh.surfaces())
    (s.name == "outer" ? outer : inner) = &s;
  const double cs2 = 1.0 / 3.0, c = std::sqrt(cs2), rho0 = 1.0;
  const double nu = (t.tau - 0.5) / 3.0, zeta = 2.0 * rho0 * nu / 3.0;
  std::vector<double> gi(3 * N), go(3 * N);
  double a_in = 0, a_out = 0;
  const double vin0 = -surface_volume(*inner, sp.center, nd.x.data(), nd.y.data(), nd.z.data(),
                                      gi.data(), gi.data() + N, gi.data() + 2 * N, a_in);
  const double vout0 = surface_volume(*outer, sp.center, nd.x.data(), nd.y.data(), nd.z.data(),
                                      go.data(), go.data() + N, go.data() + 2 * N, a_out);
  const double V0 = t.cell_volume ? double(cells_inside(*inner, nd)) : vin0;
  if (v0_used) *v0_used = V0;
  const double M_in = rho0 * V0;
  const double Rf = std::cbrt(3 * V0 / (4 * std::numbers::pi));
  const double mu_v = rho0 / (20 * std::numbers::pi * Rf); // KE = mu_v/2 (dV/dt)^2
  const double Ro = std::cbrt(3 * vout0 / (4 * std::numbers::pi));
  // Radiation: p = rho c (u - m), dm/dt = (c/R)(u - m) (m: the part of the normal velocity
  // that drives the near-field mass); m is integrated with the same RK4 stages as the nodes.
  // fluid(): adds the pressure forces at positions x, velocities v, radiation state ms to f;
  // returns dm/dt.
  auto fluid = [&](const double* x, const double* y, const double* z, const double* vx,
                   const double* vy, const double* vz, double ms, double* fx, double* fy,
                   double* fz) {
    double area = 0;
    const double vin = -surface_volume(*inner, sp.center, x, y, z, gi.data(), gi.data() + N,
                                       gi.data() + 2 * N, area);
    surface_volume(*outer, sp.center, x, y, z, go.data(), go.data() + N, go.data() + 2 * N, area);
    double dvin = 0, dvout = 0;
    for (std::size_t i = 0; i < N; ++i) {
      dvin -= gi[i] * vx[i] + gi[N + i] * vy[i] + gi[2 * N + i] * vz[i];
      dvout += go[i] * vx[i] + go[N + i] * vy[i] + go[2 * N + i] * vz[i];
    }
    const double vf = V0 + (vin - vin0);
    double p_in = 0, p_out = 0;
    if (t.inner_pressure) p_in += cs2 * (M_in / vf - rho0);
    if (t.viscous) p_in -= zeta * dvin / vf;
    const double u = dvout / area; // mean outward normal velocity of the outer surface
    if (t.outer_radiation) p_out += rho0 * c * (u - ms);
    if (t.viscous) p_out += 4 * rho0 * nu * u / Ro;
    for (std::size_t i = 0; i < N; ++i) {
      fx[i] -= p_in * gi[i] + p_out * go[i];
      fy[i] -= p_in * gi[N + i] + p_out * go[N + i];
      fz[i] -= p_in * gi[2 * N + i] + p_out * go[2 * N + i];
    }
    return t.outer_radiation ? (c / Ro) * (u - ms) : 0.0;
  };
  // Lagrangian with KE_f = mu_v/2 (dV/dt)^2, dV/dt = G.v (G = dV_in/dx = -gi, as left by the
  // last fluid() call): the force -mu_v (d^2V/dt^2) G, d^2V/dt^2 = G.(F + f)/m solved for f.
  auto added_mass = [&](const double* ex, const double* ey, const double* ez, double* fx,
                        double* fy, double* fz) {
    double gf = 0, gg = 0;
    for (std::size_t i = 0; i < N; ++i) {
      gf -= gi[i] * (fx[i] + ex[i]) + gi[N + i] * (fy[i] + ey[i]) + gi[2 * N + i] * (fz[i] + ez[i]);
      gg += gi[i] * gi[i] + gi[N + i] * gi[N + i] + gi[2 * N + i] * gi[2 * N + i];
    }
    const double vdd = gf / mass / (1 + mu_v * gg / mass);
    for (std::size_t i = 0; i < N; ++i) {
      fx[i] += mu_v * vdd * gi[i];
      fy[i] += mu_v * vdd * gi[N + i];
      fz[i] += mu_v * vdd * gi[2 * N + i];
    }
  };
  double m0 = 0, km[4] = {0, 0, 0, 0};
  int stage = 0;
  const double cstage[4] = {0.0, 0.5, 0.5, 1.0};
  const double h = 1.0;
  auto force = [&](const double* x, const double* y, const double* z, double* fx, double* fy,
                   double* fz) {
    sh.internal_forces(x, y, z, fx, fy, fz);
    if (!t.explicit_coupling) {
      const double ms = m0 + cstage[stage] * h * (stage > 0 ? km[stage - 1] : 0.0);
      km[stage] = fluid(x, y, z, nd.vx.data(), nd.vy.data(), nd.vz.data(), ms, fx, fy, fz);
      stage = (stage + 1) % 4;
    } else if (t.inner_added_mass) {
      double area = 0; // gi at the stage positions
      surface_volume(*inner, sp.center, x, y, z, gi.data(), gi.data() + N, gi.data() + 2 * N, area);
    }
    if (t.inner_added_mass) added_mass(nd.fx.data(), nd.fy.data(), nd.fz.data(), fx, fy, fz);
  };
  solid::Workspace work;
  work.resize(N);
  nd.clear_forces();
  // explicit_coupling: the coupling's timing (bounce_back.cpp, scheduler phases 2-8): the force
  // of step n from the positions x_n and the wall velocity (v_n + v_{n-1})/2, applied as the
  // average of steps n and n-1, held fixed over the step.
  std::vector<double> vprev(3 * N), vbar(3 * N), fcur(3 * N), fprev(3 * N);
  std::vector<double> r;
  r.reserve(std::size_t(steps));
  for (std::int64_t step = 0; step < steps; ++step) {
    if (t.explicit_coupling) {
      for (std::size_t i = 0; i < N; ++i) {
        const double v[3] = {nd.vx[i], nd.vy[i], nd.vz[i]};
        for (std::size_t a = 0; a < 3; ++a) {
          vbar[a * N + i] = step > 0 ? 0.5 * (v[a] + vprev[a * N + i]) : v[a];
          vprev[a * N + i] = v[a];
        }
      }
      std::fill(fcur.begin(), fcur.end(), 0.0);
      const double rate =
          fluid(nd.x.data(), nd.y.data(), nd.z.data(), vbar.data(), vbar.data() + N,
                vbar.data() + 2 * N, m0, fcur.data(), fcur.data() + N, fcur.data() + 2 * N);
      if (t.outer_radiation) // exact for u held over the step: m -> u + (m - u) e^{-c h/R}
        m0 += (1 - std::exp(-c * h / Ro)) * rate * Ro / c;
      for (std::size_t i = 0; i < N; ++i) {
        const double* src[3] = {fcur.data(), fcur.data() + N, fcur.data() + 2 * N};
        const double* old[3] = {fprev.data(), fprev.data() + N, fprev.data() + 2 * N};
        const double w = step > 0 ? 0.5 : 1.0;
        nd.fx[i] = w * (src[0][i] + (step > 0 ? old[0][i] : 0.0));
        nd.fy[i] = w * (src[1][i] + (step > 0 ? old[1][i] : 0.0));
        nd.fz[i] = w * (src[2][i] + (step > 0 ? old[2][i] : 0.0));
      }
      std::swap(fcur, fprev);
    }
    solid::rk4_step(nd, work, h, sp.integrator, force);
    if (!t.explicit_coupling) m0 += h / 6.0 * (km[0] + 2 * km[1] + 2 * km[2] + km[3]);
    r.push_back(outer_mean_radius(nd, np));
  }
  return breathing_result(r, trace, eps, R, N, mass, t0);
}
} // namespace capsim::cbtest
#endif
