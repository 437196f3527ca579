// rigid_flow_cases.hpp -- the validation runs of docs/validation/rigid_body.md: a rigid_body
// sphere in a fully periodic L^3 box (simple cubic array, volume fraction c = 4 pi a^3/(3 L^3)),
// lbm_d3q19 (tau 1) with the bounce_back coupling, built with the coupling tests' Sim
// (coupling_cases.hpp, whose Sangani & Acrivos / Hasimoto series drag_theory(c) is the theory
// of the translating cases).
//  - drag:     prescribed velocity U along x, the fluid held by a body force -F/L^3 so that the
//              array frame is at rest on average; K = F L^3/(N_f 6 pi mu a U_rel) against
//              drag_theory(c), F the sphere's mean force (observable force_x), N_f the fluid
//              cells, U_rel = sum_fluid rho (U - u_x) / L^3 (the superficial velocity of the
//              fluid relative to the sphere, as run_drag measures it for a fixed sphere).
//  - rotation: prescribed angular velocity Omega about z; torque T_z against the periodic
//              rotlet result T = 8 pi mu a^3 Omega / (1 - c): the periodic Green's function
//              1/(4 pi r) + r^2/(6 V) + O(r^4) adds to the rotlet of strength Omega_s the rigid
//              rotation -c Omega_s at the sphere, so Omega_s = Omega + c Omega_s (higher orders
//              in a/L neglected).
//  - terminal: free sphere (neutrally buoyant) under load_force F along x, the fluid under -F/N_f;
//              the terminal relative velocity U_rel against U_t = F L^3/(N_f 6 pi mu a K(c)).
// Each returns the error, the steps and the wall time.
#pragma once

#include "coupling_cases.hpp"

#include <capsim/body/rigid_body.hpp>

#include <chrono>
#include <cmath>
#include <numbers>
#include <utility>

namespace capsim::rbtest {

using cbtest::seconds_since;
using cbtest::Sim;

struct FlowResult {
  int L = 0;
  double a = 0, c = 0, measured = 0, theory = 0, error = 0, seconds = 0;
  std::int64_t steps = 0;
};

inline double mu_of(double tau) {
  return (tau - 0.5) / 3.0; // rho ~ 1
}

/// Fluid cells and sum over them of rho u_x.
inline void fluid_sums(const LbmD3Q19& f, double& nf, double& px) {
  const auto F = f.fields();
  nf = 0, px = 0;
  for (std::size_t i = 0; i < F.ux.size(); ++i)
    if (F.flags[i] == cell_fluid) {
      nf += 1;
      px += F.rho[i] * F.ux[i];
    }
}

inline body::RigidBodyParams sphere_at(int L, double a) {
  body::RigidBodyParams p;
  const double o = double((L - 1) / 2) + 0.013;
  p.center = {o, o, o};
  p.radius = a;
  p.subdivisions = a > 8 ? 5 : (a > 4 ? 4 : 3);
  return p;
}

inline LbmD3Q19Params periodic_box(int L, Vec3 g = {0, 0, 0}) {
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = L;
  fp.tau = 1.0;
  fp.bottom_wall = fp.top_wall = false;
  fp.body_force = g;
  return fp;
}

/// Runs `steps`, averaging `sample(sim, body)` over the last third.
template <class Sample>
double run_and_average(Sim& s, std::int64_t steps, Sample&& sample) {
  const std::int64_t first = steps - steps / 3;
  s.run(first);
  double sum = 0;
  for (std::int64_t t = first; t < steps; t += 10) {
    s.run(10);
    sum += sample();
  }
  return sum / double((steps - first + 9) / 10);
}

/// Steps for the flow to settle: `diffusion_times` L^2/nu.
inline std::int64_t settle_steps(int L, double diffusion_times) {
  return std::int64_t(diffusion_times * L * L / mu_of(1.0)) / 30 * 30;
}

inline FlowResult run_prescribed_drag(int L, double a, double U = 0.01,
                                      double diffusion_times = 3.0) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c = 4.0 * std::numbers::pi * a * a * a / (3.0 * L * L * L), mu = mu_of(1.0);
  const double K = cbtest::drag_theory(c);
  const double F_expected = 6 * std::numbers::pi * mu * a * U * K;
  Sim s(periodic_box(L, {-F_expected / (double(L) * L * L), 0, 0}));
  body::RigidBodyParams p = sphere_at(L, a);
  p.motion = BodyMotion::prescribed;
  p.velocity = {U, 0, 0};
  auto* b = s.add(std::make_unique<body::RigidBody>("sphere", p));
  s.start();
  FlowResult r;
  r.L = L, r.a = a, r.c = c, r.steps = settle_steps(L, diffusion_times);
  double Fsum = 0, Usum = 0, n = 0;
  run_and_average(s, r.steps, [&] {
    double nf = 0, px = 0;
    fluid_sums(*s.fluid, nf, px);
    // force on the sphere against the array-frame drag: F L^3 / N_f (run_drag's g L^3)
    Fsum += -b->force()[0] * double(L) * L * L / nf;
    Usum += (U * nf - px) / (double(L) * L * L);
    n += 1;
    return 0.0;
  });
  r.measured = Fsum / (6 * std::numbers::pi * mu * a * Usum);
  r.theory = K;
  r.error = r.measured / r.theory - 1.0;
  r.seconds = seconds_since(t0);
  return r;
}

inline FlowResult run_prescribed_rotation(int L, double a, double omega = 2e-3,
                                          double diffusion_times = 2.0) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c = 4.0 * std::numbers::pi * a * a * a / (3.0 * L * L * L), mu = mu_of(1.0);
  Sim s(periodic_box(L));
  body::RigidBodyParams p = sphere_at(L, a);
  p.motion = BodyMotion::prescribed;
  p.angular_velocity = {0, 0, omega};
  auto* b = s.add(std::make_unique<body::RigidBody>("sphere", p));
  s.start();
  FlowResult r;
  r.L = L, r.a = a, r.c = c, r.steps = settle_steps(L, diffusion_times);
  const double T = run_and_average(s, r.steps, [&] { return -b->torque()[2]; });
  r.theory = 8 * std::numbers::pi * mu * a * a * a * omega / (1.0 - c);
  r.measured = T;
  r.error = T / r.theory - 1.0;
  r.seconds = seconds_since(t0);
  return r;
}

inline FlowResult run_terminal_velocity(int L, double a, double F = 1e-3,
                                        double diffusion_times = 3.0) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c = 4.0 * std::numbers::pi * a * a * a / (3.0 * L * L * L), mu = mu_of(1.0);
  const double nf0 = double(L) * L * L * (1.0 - c);
  Sim s(periodic_box(L, {-F / nf0, 0, 0}));
  body::RigidBodyParams p = sphere_at(L, a);
  p.motion = BodyMotion::free;
  p.load.force = {F, 0, 0};
  auto* b = s.add(std::make_unique<body::RigidBody>("sphere", p));
  s.start();
  FlowResult r;
  r.L = L, r.a = a, r.c = c, r.steps = settle_steps(L, diffusion_times);
  double nfs = 0, n = 0;
  const double U = run_and_average(s, r.steps, [&] {
    double nf = 0, px = 0;
    fluid_sums(*s.fluid, nf, px);
    nfs += nf, n += 1;
    return (b->velocity()[0] * nf - px) / (double(L) * L * L);
  });
  const double nf = nfs / n;
  r.theory = F * double(L) * L * L / (nf * 6 * std::numbers::pi * mu * a * cbtest::drag_theory(c));
  r.measured = U;
  r.error = U / r.theory - 1.0;
  r.seconds = seconds_since(t0);
  return r;
}

/// A free sphere in a channel's Couette flow: a rigid_body sphere (neutrally buoyant, free) at the
/// midplane of an L^3 box with walls at z = -1/2 (at rest) and z = L - 1/2 (moving at V along x),
/// x and y periodic, the fluid started from the Couette profile (initial_flow couette). By the
/// flow's antisymmetry about the midplane the sphere translates at the midplane's fluid velocity
/// V/2 exactly; in Stokes flow it rotates at half the vorticity, omega_y = gamma_dot/2
/// (gamma_dot = V/L). The walls (a/h = 2a/L from the centre) and the periodic images slow the
/// rotation by a little; those corrections are part of the reported error. first: the
/// translation, second: the rotation; both averaged over the last third of `diffusion_times`
/// L^2/nu steps.
inline std::pair<FlowResult, FlowResult> run_couette_free(int L, double a, double V = 0.02,
                                                          double diffusion_times = 1.0) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c = 4.0 * std::numbers::pi * a * a * a / (3.0 * L * L * L);
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = L;
  fp.tau = 1.0;
  fp.top_wall_velocity = V;
  fp.initial_flow = "couette";
  Sim s(fp);
  body::RigidBodyParams p = sphere_at(L, a);
  p.center[2] = 0.5 * double(L - 1); // the midplane
  p.motion = BodyMotion::free;
  auto* b = s.add(std::make_unique<body::RigidBody>("sphere", p));
  s.start();
  FlowResult u, w;
  u.L = w.L = L, u.a = w.a = a, u.c = w.c = c;
  u.steps = w.steps = settle_steps(L, diffusion_times);
  double wsum = 0, n = 0;
  u.measured = run_and_average(s, u.steps, [&] {
    wsum += b->angular_velocity()[1];
    n += 1;
    return b->velocity()[0];
  });
  w.measured = wsum / n;
  u.theory = 0.5 * V;
  w.theory = 0.5 * V / double(L);
  u.error = u.measured / u.theory - 1.0;
  w.error = w.measured / w.theory - 1.0;
  u.seconds = w.seconds = seconds_since(t0);
  return {u, w};
}

} // namespace capsim::rbtest
