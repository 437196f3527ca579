// lbm_cases.hpp -- validation cases of the D3Q19 fluid, shared by the tests and by
// tools/validation_main.cpp (which writes the CSV behind docs/validation/fluid.md).
//
// Every case is quasi-1-D (nx = ny = 1: x and y are periodic, so a single column is the exact
// plane-parallel problem) and returns its error, the wall time and the steps it took.
// References are given per case; the analytic solutions are re-derived in
// docs/validation/fluid.md.
#pragma once

#include <capsim/fluid/lbm_d3q19.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

namespace capsim::lbm_cases {

struct Result {
  std::string name;
  int resolution = 0; ///< H (channel) or L (wavelength) in dx
  double tau = 1.0;
  double error = 0;   ///< case-specific, documented per case (relative)
  double seconds = 0; ///< wall time of the time loop
  std::int64_t steps = 0;
  double extra = 0; ///< case-specific (measured viscosity, ...)
};

inline double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

inline void run_steps(LbmD3Q19& f, std::int64_t first, std::int64_t n,
                      BoundaryLinks* links = nullptr) {
  StepInfo s;
  for (std::int64_t i = 0; i < n; ++i) {
    s.step = first + i;
    f.apply_boundaries(s, links);
    f.collide_stream(s);
  }
}

/// Steps to settle a channel of height H to round-off: the slowest diffusive mode decays as
/// exp(-pi^2 nu t / H^2); 4 H^2/nu steps take it below 1e-17.
inline std::int64_t settle_steps(int H, double tau) {
  const double nu = (tau - 0.5) / 3.0;
  return std::int64_t(std::ceil(4.0 * H * H / nu)) + 200;
}

/// Plane Couette flow, bottom wall at rest, top wall at V (e.g. Kruger et al., The Lattice
/// Boltzmann Method, Springer 2017, sec. 5.3.3): u_x(z) = V (z + 1/2)/H with walls at
/// z = -1/2 and H - 1/2. Halfway bounce-back with the moving-wall term reproduces it exactly.
/// error = max_z |u - u_exact| / V.
inline Result couette_steady(int H, double tau, double V = 1e-3) {
  LbmD3Q19 f(LbmD3Q19Params{.nx = 1, .ny = 1, .nz = H, .tau = tau, .top_wall_velocity = V});
  Result r{"couette", H, tau};
  r.steps = settle_steps(H, tau);
  const double t0 = now_s();
  run_steps(f, 0, r.steps);
  r.seconds = now_s() - t0;
  const auto u = f.fields().ux;
  for (int z = 0; z < H; ++z)
    r.error = std::max(r.error, std::abs(u[std::size_t(z)] - V * (z + 0.5) / H) / V);
  return r;
}

/// Exact steady solution of BGK + Guo forcing with halfway bounce-back for a body force
/// g = F/rho0 between walls H apart, z' = z + 1/2 from the wall plane (Ginzburg, Verhaeghe &
/// d'Humieres, Commun. Comput. Phys. 3, 427 (2008); capsim guide validation.md sec. 1):
///   u(z') = g z'(H - z')/(2 nu) + g (16 Lambda - 3)/(24 nu),  Lambda = (tau - 1/2)^2.
inline double poiseuille_exact(double zp, double H, double g, double tau) {
  const double nu = (tau - 0.5) / 3.0, lam = (tau - 0.5) * (tau - 0.5);
  return g * zp * (H - zp) / (2.0 * nu) + g * (16.0 * lam - 3.0) / (24.0 * nu);
}

/// Poiseuille flow between resting walls driven by a uniform body force (g chosen for a
/// centre-line velocity of 1e-3). error = max_z |u - u_exact| / u_centre. extra =
/// max_z |u - g z'(H - z')/(2 nu)| / u_centre, the deviation from the continuum no-slip
/// parabola (a discretisation error, second order in dx, that the exact formula accounts for).
inline Result poiseuille_steady(int H, double tau) {
  const double nu = (tau - 0.5) / 3.0;
  const double g = 8.0e-3 * nu / (double(H) * H);
  LbmD3Q19 f(LbmD3Q19Params{.nx = 1, .ny = 1, .nz = H, .tau = tau, .body_force = {g, 0, 0}});
  Result r{"poiseuille", H, tau};
  r.steps = settle_steps(H, tau);
  const double t0 = now_s();
  run_steps(f, 0, r.steps);
  r.seconds = now_s() - t0;
  const auto u = f.fields().ux;
  const double uc = g * H * H / (8.0 * nu);
  for (int z = 0; z < H; ++z)
    r.error =
        std::max(r.error, std::abs(u[std::size_t(z)] - poiseuille_exact(z + 0.5, H, g, tau)) / uc);
  for (int z = 0; z < H; ++z) {
    const double zp = z + 0.5;
    r.extra = std::max(r.extra, std::abs(u[std::size_t(z)] - g * zp * (H - zp) / (2.0 * nu)) / uc);
  }
  return r;
}

/// Decay of a shear wave u_x = U sin(k z), k = 2 pi / L, in a periodic box: the amplitude
/// falls as exp(-nu k^2 t) (e.g. Kruger et al. 2017, sec. 4.5.1; Dellar, Phys. Rev. E 64,
/// 031203 (2001)). The amplitude is projected on sin(k z) at t1 = T/4 and t2 = t1 + T,
/// T = 1/(nu k^2) (skipping the initial kinetic layer of the equilibrium start);
/// nu_measured = ln(A1/A2)/(k^2 (t2 - t1)). error = |nu_measured/nu - 1|, extra = nu_measured.
inline Result shear_wave(int L, double tau, double U = 1e-4) {
  LbmD3Q19 f(LbmD3Q19Params{
      .nx = 1, .ny = 1, .nz = L, .tau = tau, .bottom_wall = false, .top_wall = false});
  const double nu = (tau - 0.5) / 3.0, kw = 2.0 * std::numbers::pi / L;
  const auto n_cells = static_cast<std::size_t>(L);
  std::vector<std::int64_t> cells(n_cells);
  std::vector<double> rho(n_cells, 1.0), ux(n_cells), zero(n_cells, 0.0);
  for (int z = 0; z < L; ++z) {
    cells[std::size_t(z)] = z;
    ux[std::size_t(z)] = U * std::sin(kw * z);
  }
  f.reinitialise(cells, rho, ux, zero, zero);
  auto amplitude = [&] {
    const auto u = f.fields().ux;
    double a = 0;
    for (int z = 0; z < L; ++z)
      a += u[std::size_t(z)] * std::sin(kw * z);
    return 2.0 * a / L;
  };
  const double T = 1.0 / (nu * kw * kw);
  const std::int64_t t1 = std::int64_t(std::llround(0.25 * T)), n = std::int64_t(std::llround(T));
  Result r{"shear_wave", L, tau};
  const double t0 = now_s();
  run_steps(f, 0, t1);
  const double a1 = amplitude();
  run_steps(f, t1, n);
  const double a2 = amplitude();
  r.seconds = now_s() - t0;
  r.steps = t1 + n;
  r.extra = std::log(a1 / a2) / (kw * kw * double(n));
  r.error = std::abs(r.extra / nu - 1.0);
  return r;
}

/// Impulsively started Couette flow (Stokes' first problem between plates; e.g. Pozrikidis,
/// Introduction to Theoretical and Computational Fluid Dynamics, 2nd ed., sec. 6.15):
///   u(z', t) = V z'/H - (2V/pi) sum_n (-1)^(n+1)/n sin(n pi z'/H) exp(-n^2 pi^2 nu t/H^2),
/// top wall started at step s0 = 7 (the fluid must be exactly at rest before it), compared
/// at t = H^2/2 steps after the start with tau = 1 (nu t/H^2 = 1/12 for every H: diffusive
/// scaling). error = relative L2 norm of u - u_exact. Not exact: O(dx^2) expected.
inline Result couette_startup(int H, double V = 1e-3) {
  const double tau = 1.0, nu = 1.0 / 6.0;
  const std::int64_t s0 = 7;
  LbmD3Q19 f(LbmD3Q19Params{
      .nx = 1, .ny = 1, .nz = H, .tau = tau, .top_wall_velocity = V, .top_wall_start_step = s0});
  Result r{"couette_startup", H, tau};
  const std::int64_t n = std::int64_t(H) * H / 2;
  const double t0 = now_s();
  run_steps(f, 0, s0);
  double before = 0;
  for (double v : f.fields().ux)
    before = std::max(before, std::abs(v));
  run_steps(f, s0, n);
  r.seconds = now_s() - t0;
  r.steps = s0 + n;
  const auto u = f.fields().ux;
  const double t = double(n);
  double num = 0, den = 0;
  for (int z = 0; z < H; ++z) {
    const double zp = z + 0.5;
    double ua = V * zp / H;
    for (int m = 1; m < 400; ++m)
      ua -= 2.0 * V / std::numbers::pi * ((m % 2) ? 1.0 : -1.0) / m *
            std::sin(m * std::numbers::pi * zp / H) *
            std::exp(-m * m * std::numbers::pi * std::numbers::pi * nu * t / (double(H) * H));
    num += (u[std::size_t(z)] - ua) * (u[std::size_t(z)] - ua);
    den += ua * ua;
  }
  r.error = std::sqrt(num / den);
  r.extra = before; // max |u| before the wall started: must be exactly 0
  return r;
}

/// Observed order between successive resolutions: log(e1/e2)/log(n2/n1).
inline double order(const Result& a, const Result& b) {
  return std::log(a.error / b.error) / std::log(double(b.resolution) / a.resolution);
}

/// Spin-up of a channel flow (initial_flow): steps until max_z |u - u_steady| / u_scale falls
/// below `tol`, started from rest and from the profile (initial_flow: couette or poiseuille).
/// kind "couette": top wall at V = 1e-3; "poiseuille": body force for a centre-line velocity
/// of 1e-3 (the top wall at rest). u_steady is the lattice's exact steady profile
/// (docs/validation/fluid.md secs. 1-2). error = the deviation from the profile after the
/// run from the profile (same step count as the spin-up from rest), extra = steps from the
/// profile to tol (0 when it starts within tol). Result.steps: steps from rest to tol.
inline Result spin_up(const std::string& kind, int H, double tau, double tol = 1e-3) {
  const double nu = (tau - 0.5) / 3.0;
  const double V = kind == "couette" ? 1e-3 : 0.0;
  const double g = kind == "poiseuille" ? 8.0e-3 * nu / (double(H) * H) : 0.0;
  const double scale = 1e-3;
  auto params = [&](bool from_profile) {
    return LbmD3Q19Params{.nx = 1,
                          .ny = 1,
                          .nz = H,
                          .tau = tau,
                          .top_wall_velocity = V,
                          .body_force = {g, 0, 0},
                          .initial_flow = from_profile ? kind : std::string("rest")};
  };
  const LbmD3Q19 reference(params(true));
  auto deviation = [&](const LbmD3Q19& f) {
    const auto u = f.fields().ux;
    double d = 0;
    for (int z = 0; z < H; ++z)
      d = std::max(d, std::abs(u[std::size_t(z)] - reference.initial_velocity_at(z)[0]) / scale);
    return d;
  };
  Result r{"spinup_" + kind, H, tau};
  const double t0 = now_s();
  LbmD3Q19 rest(params(false));
  const std::int64_t cap = 10 * settle_steps(H, tau);
  while (deviation(rest) >= tol && r.steps < cap) {
    run_steps(rest, r.steps, 1);
    ++r.steps;
  }
  r.seconds = now_s() - t0;
  LbmD3Q19 start(params(true));
  std::int64_t n = 0;
  while (deviation(start) >= tol && n < cap) {
    run_steps(start, n, 1);
    ++n;
  }
  r.extra = double(n);
  run_steps(start, n, r.steps - n);
  r.error = deviation(start);
  return r;
}

} // namespace capsim::lbm_cases
