// capsim/solid/integrator.hpp -- time integrators for lattice-spring solids (header-only).
//
// Newton's equations for the nodes of an ElasticBody,
//     M dv/dt = F_int(x) + F_ext - gamma v - gamma_int (v - v_rigid),   dx/dt = v,
// integrated over one fluid step h = StepInfo::dt, optionally sub-cycled n times (step h/n).
// F_int is the spring force, re-evaluated at every stage through a force functor
//     force(const double* x, const double* y, const double* z, double* fx, double* fy, double* fz)
// that OVERWRITES f with the internal force at the given positions. F_ext (the NodeSet's
// accumulator: hydrodynamic, adhesion) is held fixed over the fluid step. Fixed nodes keep
// their position and have zero velocity.
//
// Internal damping gamma_int acts on the velocity relative to the body's rigid motion,
// v_rigid,i = V + Omega x (x_i - X) (centre of mass X, its velocity V, Omega = I^-1 L from
// the free nodes at the start of each sub-step): it damps deformation but exerts no net force
// or torque on the rigid motion of that state, so it does not drag a translating or rolling
// body (unlike gamma). v_rigid is held over the sub-step.
//
//  - RK4 (classical 4-stage Runge-Kutta, the paper's choice, sec. 2.3): 4 force evaluations per
//    sub-step, 4th order, stable for omega*h < 2*sqrt(2) = 2.83 on a harmonic oscillator; its
//    amplification factor is slightly below one, so the energy of a free vibration drifts down
//    as O((omega h)^6) per period.
//  - Velocity Verlet (kick-drift-kick): 1 force evaluation per sub-step (the end-of-step force
//    is cached for the next call), 2nd order, symplectic (bounded energy error), stable for
//    omega*h < 2. With damping the second half-kick treats -gamma v implicitly.
//
// Stability: omega_max of the network is estimated matrix-free by Lanczos on the
// stiffness operator K u = -(F(x + eps u) - F(x - eps u)) / (2 eps) (fixed nodes clamped) and
// bounded above by Gershgorin, omega_max^2 <= max_i sum_j 2 k_ij / M (proof: u^T K u =
// sum_b k_b ((u_i - u_j).n)^2 <= sum_b 2 k_b (|u_i|^2 + |u_j|^2)).
//
// rk4_step_team is the same RK4 step for a force kernel that runs inside the step's one
// parallel region (see TeamForce below): the stage update of a node range runs as soon as the
// kernel has finished that range (while it is in cache), it also saves the start state (first
// stage) and zeroes the range's force for the next evaluation, so a step makes one pass over
// the state per stage instead of three. Every node is updated by the same formulas as in
// rk4_step, and the kernel's per-node order of additions does not depend on the team size, so
// the positions are bit-identical for any thread count.
//
// No allocation happens in step(): the Workspace is sized once by resize().
// References: Hairer, Lubich & Wanner, Geometric Numerical Integration (2006), ch. I and VIII.
#pragma once

#include <capsim/core/error.hpp>
#include <capsim/interfaces/elastic_body.hpp>

#include <Eigen/Dense>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace capsim::solid {

enum class Method { RK4, Verlet };

inline Method parse_method(std::string_view s) {
  return s == "verlet" ? Method::Verlet : Method::RK4;
}
inline const char* to_string(Method m) {
  return m == Method::Verlet ? "verlet" : "rk4";
}

/// Harmonic-oscillator stability limit of omega*h: RK4 2*sqrt(2), Verlet 2.
inline double stability_limit(Method m) {
  return m == Method::Verlet ? 2.0 : 2.0 * std::sqrt(2.0);
}
/// Fraction of the limit a body may use: the omega_max estimate has a few per cent of error
/// and damping shifts the limit slightly.
inline constexpr double kSafety = 0.9;

/// Settings of one body's integrator.
struct Settings {
  Method method = Method::RK4;
  int substeps = 1;              ///< sub-steps per fluid step
  double mass = 1.0;             ///< node mass M
  double damping = 0.0;          ///< gamma [M/dt]
  double internal_damping = 0.0; ///< gamma_int [M/dt]: on the velocity relative to rigid motion
  int threads = 1;               ///< OpenMP threads for the update loops
};

/// Scratch arrays of one body (3 components each), sized once.
struct Workspace {
  std::vector<double> x0, y0, z0, vx0, vy0, vz0; ///< state at the start of the sub-step
  std::vector<double> ax, ay, az, bx, by, bz;    ///< RK4 accumulators (positions, velocities)
  std::vector<double> fx, fy, fz;                ///< internal force of the current stage
  std::vector<double> rx, ry, rz;  ///< gamma_int v_rigid (allocated only with internal damping)
  bool verlet_force_valid = false; ///< fx..fz hold F_int at positions x0..z0
  bool forces_zero = true;         ///< fx..fz are all zero (as rk4_step_team leaves them)

  void resize(std::size_t n, bool internal_damping = false) {
    for (auto* v : {&x0, &y0, &z0, &vx0, &vy0, &vz0, &ax, &ay, &az, &bx, &by, &bz, &fx, &fy, &fz})
      v->assign(n, 0.0);
    for (auto* v : {&rx, &ry, &rz})
      v->assign(internal_damping ? n : 0, 0.0);
    verlet_force_valid = false;
    forces_zero = true;
  }
  std::size_t memory_bytes() const { return (15 * x0.size() + 3 * rx.size()) * sizeof(double); }
};

namespace detail {

// One RK4 stage update: k_x = v, k_v = (F_int + F_ext - gamma v)/M at the current stage state
// (nodes.x, nodes.v); accumulate with weight w; move the stage state to x0 + c*h*k.
// last: final combination x = x0 + h/6 (sum), v = v0 + h/6 (sum).
// Kept as a plain loop over __restrict pointers so that it vectorises.
// save: first stage only, also do what save_state does (fixed nodes' velocity to zero, start
// state to x0..vz0) from the current state. zero: set the stage force to zero once used.
template <bool first, bool last, bool rigid, bool save = false, bool zero = false>
void rk4_stage_range(NodeSet& n, Workspace& w, double h, double c, double weight, const Settings& s,
                     std::ptrdiff_t begin, std::ptrdiff_t end) {
  static_assert(first || !save, "the start state is saved in the first stage");
  const double inv_m = 1.0 / s.mass, g = s.damping + s.internal_damping;
  double* __restrict x = n.x.data();
  double* __restrict y = n.y.data();
  double* __restrict z = n.z.data();
  double* __restrict vx = n.vx.data();
  double* __restrict vy = n.vy.data();
  double* __restrict vz = n.vz.data();
  const double* __restrict ex = n.fx.data();
  const double* __restrict ey = n.fy.data();
  const double* __restrict ez = n.fz.data();
  const std::uint8_t* __restrict fixed = n.fixed.data();
  double* __restrict ax = w.ax.data();
  double* __restrict ay = w.ay.data();
  double* __restrict az = w.az.data();
  double* __restrict bx = w.bx.data();
  double* __restrict by = w.by.data();
  double* __restrict bz = w.bz.data();
  double* __restrict fx = w.fx.data();
  double* __restrict fy = w.fy.data();
  double* __restrict fz = w.fz.data();
  const double* __restrict rx = w.rx.data();
  const double* __restrict ry = w.ry.data();
  const double* __restrict rz = w.rz.data();
  double* __restrict x0 = w.x0.data();
  double* __restrict y0 = w.y0.data();
  double* __restrict z0 = w.z0.data();
  double* __restrict vx0 = w.vx0.data();
  double* __restrict vy0 = w.vy0.data();
  double* __restrict vz0 = w.vz0.data();
  const double ch = c * h, h6 = h / 6.0;
#pragma omp simd
  for (std::ptrdiff_t i = begin; i < end; ++i) {
    const double free = fixed[i] ? 0.0 : inv_m;
    double kxv = vx[i], kyv = vy[i], kzv = vz[i];
    if constexpr (save) {
      if (fixed[i]) kxv = kyv = kzv = 0.0;
      x0[i] = x[i];
      y0[i] = y[i];
      z0[i] = z[i];
      vx0[i] = kxv;
      vy0[i] = kyv;
      vz0[i] = kzv;
    }
    double ux = fx[i] + ex[i], uy = fy[i] + ey[i], uz = fz[i] + ez[i];
    if constexpr (zero) fx[i] = fy[i] = fz[i] = 0.0;
    if constexpr (rigid) {
      ux += rx[i];
      uy += ry[i];
      uz += rz[i];
    }
    const double kax = free * (ux - g * kxv);
    const double kay = free * (uy - g * kyv);
    const double kaz = free * (uz - g * kzv);
    double sx = weight * kxv, sy = weight * kyv, sz = weight * kzv;
    double tx = weight * kax, ty = weight * kay, tz = weight * kaz;
    if constexpr (!first) {
      sx += ax[i];
      sy += ay[i];
      sz += az[i];
      tx += bx[i];
      ty += by[i];
      tz += bz[i];
    }
    if constexpr (last) {
      x[i] = x0[i] + h6 * sx;
      y[i] = y0[i] + h6 * sy;
      z[i] = z0[i] + h6 * sz;
      vx[i] = vx0[i] + h6 * tx;
      vy[i] = vy0[i] + h6 * ty;
      vz[i] = vz0[i] + h6 * tz;
    } else {
      ax[i] = sx;
      ay[i] = sy;
      az[i] = sz;
      bx[i] = tx;
      by[i] = ty;
      bz[i] = tz;
      x[i] = x0[i] + ch * kxv;
      y[i] = y0[i] + ch * kyv;
      z[i] = z0[i] + ch * kzv;
      vx[i] = vx0[i] + ch * kax;
      vy[i] = vy0[i] + ch * kay;
      vz[i] = vz0[i] + ch * kaz;
    }
  }
}

template <bool first, bool last, bool rigid>
void rk4_stage_threads(NodeSet& n, Workspace& w, double h, double c, double weight,
                       const Settings& s) {
  const std::ptrdiff_t N = static_cast<std::ptrdiff_t>(n.size());
  if (s.threads > 1 && N > 4096) {
#pragma omp parallel num_threads(s.threads)
    {
      const std::ptrdiff_t t = omp_get_thread_num(), nt = omp_get_num_threads();
      rk4_stage_range<first, last, rigid>(n, w, h, c, weight, s, N * t / nt, N * (t + 1) / nt);
    }
  } else {
    rk4_stage_range<first, last, rigid>(n, w, h, c, weight, s, 0, N);
  }
}

template <bool first, bool last>
void rk4_stage(NodeSet& n, Workspace& w, double h, double c, double weight, const Settings& s) {
  if (s.internal_damping > 0)
    rk4_stage_threads<first, last, true>(n, w, h, c, weight, s);
  else
    rk4_stage_threads<first, last, false>(n, w, h, c, weight, s);
}

inline void save_state(NodeSet& n, Workspace& w, int threads) {
  const std::ptrdiff_t N = static_cast<std::ptrdiff_t>(n.size());
#pragma omp parallel for simd num_threads(threads) if (threads > 1 && N > 4096) schedule(static)
  for (std::ptrdiff_t i = 0; i < N; ++i) {
    if (n.fixed[i]) n.vx[i] = n.vy[i] = n.vz[i] = 0.0;
    w.x0[i] = n.x[i];
    w.y0[i] = n.y[i];
    w.z0[i] = n.z[i];
    w.vx0[i] = n.vx[i];
    w.vy0[i] = n.vy[i];
    w.vz0[i] = n.vz[i];
  }
}

} // namespace detail

/// Rigid motion of a node set's free nodes: centre of mass X, its velocity V and the angular
/// velocity Omega = I^-1 L about X (equal node masses, so all are sums over nodes). A
/// degenerate inertia tensor (fewer than 3 free nodes off a line) gives Omega = 0; no free
/// node gives `free_nodes` = 0 and zeros.
struct RigidMotion {
  double X[3] = {0, 0, 0}, V[3] = {0, 0, 0}, Omega[3] = {0, 0, 0};
  std::size_t free_nodes = 0;
};
inline RigidMotion rigid_motion(const NodeSet& n) {
  RigidMotion m;
  const std::size_t N = n.size();
  double cx = 0, cy = 0, cz = 0, vx = 0, vy = 0, vz = 0, cnt = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (n.fixed[i]) continue;
    cx += n.x[i];
    cy += n.y[i];
    cz += n.z[i];
    vx += n.vx[i];
    vy += n.vy[i];
    vz += n.vz[i];
    cnt += 1;
  }
  if (cnt == 0) return m;
  cx /= cnt, cy /= cnt, cz /= cnt, vx /= cnt, vy /= cnt, vz /= cnt;
  // Angular momentum L and inertia tensor I (symmetric: xx, yy, zz, xy, xz, yz) about X.
  double lx = 0, ly = 0, lz = 0, ixx = 0, iyy = 0, izz = 0, ixy = 0, ixz = 0, iyz = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (n.fixed[i]) continue;
    const double rx = n.x[i] - cx, ry = n.y[i] - cy, rz = n.z[i] - cz;
    const double ux = n.vx[i] - vx, uy = n.vy[i] - vy, uz = n.vz[i] - vz;
    lx += ry * uz - rz * uy;
    ly += rz * ux - rx * uz;
    lz += rx * uy - ry * ux;
    ixx += ry * ry + rz * rz;
    iyy += rx * rx + rz * rz;
    izz += rx * rx + ry * ry;
    ixy -= rx * ry;
    ixz -= rx * rz;
    iyz -= ry * rz;
  }
  // Omega = I^-1 L by cofactors.
  const double c00 = iyy * izz - iyz * iyz, c01 = ixz * iyz - ixy * izz,
               c02 = ixy * iyz - ixz * iyy, c11 = ixx * izz - ixz * ixz,
               c12 = ixy * ixz - ixx * iyz, c22 = ixx * iyy - ixy * ixy;
  const double det = ixx * c00 + ixy * c01 + ixz * c02;
  const double tr = (ixx + iyy + izz) / 3.0;
  double ox = 0, oy = 0, oz = 0;
  if (det > 1e-12 * tr * tr * tr) {
    ox = (c00 * lx + c01 * ly + c02 * lz) / det;
    oy = (c01 * lx + c11 * ly + c12 * lz) / det;
    oz = (c02 * lx + c12 * ly + c22 * lz) / det;
  }
  m = {{cx, cy, cz}, {vx, vy, vz}, {ox, oy, oz}, std::size_t(cnt)};
  return m;
}

namespace detail {
/// w.r = gamma_int v_rigid at the current state (free nodes; zero where fixed).
inline void rigid_velocity(const NodeSet& n, Workspace& w, double gamma_int) {
  const std::size_t N = n.size();
  CAPSIM_CHECK(w.rx.size() == N, "internal damping: Workspace not sized for it (resize(n, true))");
  const RigidMotion m = rigid_motion(n);
  if (m.free_nodes == 0) return;
  const double cx = m.X[0], cy = m.X[1], cz = m.X[2], vx = m.V[0], vy = m.V[1], vz = m.V[2];
  const double ox = m.Omega[0], oy = m.Omega[1], oz = m.Omega[2];
  for (std::size_t i = 0; i < N; ++i) {
    const double f = n.fixed[i] ? 0.0 : gamma_int;
    const double rx = n.x[i] - cx, ry = n.y[i] - cy, rz = n.z[i] - cz;
    w.rx[i] = f * (vx + oy * rz - oz * ry);
    w.ry[i] = f * (vy + oz * rx - ox * rz);
    w.rz[i] = f * (vz + ox * ry - oy * rx);
  }
}

} // namespace detail

/// One classical RK4 step of size h.
template <class Force>
void rk4_step(NodeSet& n, Workspace& w, double h, const Settings& s, Force&& force) {
  detail::save_state(n, w, s.threads);
  if (s.internal_damping > 0) detail::rigid_velocity(n, w, s.internal_damping);
  auto f = [&]() {
    force(n.x.data(), n.y.data(), n.z.data(), w.fx.data(), w.fy.data(), w.fz.data());
  };
  f();
  detail::rk4_stage<true, false>(n, w, h, 0.5, 1.0, s);
  f();
  detail::rk4_stage<false, false>(n, w, h, 0.5, 2.0, s);
  f();
  detail::rk4_stage<false, false>(n, w, h, 1.0, 2.0, s);
  f();
  detail::rk4_stage<false, true>(n, w, h, 0.0, 1.0, s);
  w.verlet_force_valid = false;
  w.forces_zero = false;
}

/// Callback of a team force kernel: the force on nodes [begin, end) is final.
struct RangeDone {
  void (*fn)(void* ctx, std::ptrdiff_t begin, std::ptrdiff_t end) = nullptr;
  void* ctx = nullptr;
  void operator()(std::ptrdiff_t begin, std::ptrdiff_t end) const { fn(ctx, begin, end); }
};

namespace detail {
template <class F>
RangeDone range_done(F& f) {
  return {[](void* c, std::ptrdiff_t b, std::ptrdiff_t e) { (*static_cast<F*>(c))(b, e); }, &f};
}

template <bool rigid, class TeamForce>
void rk4_team_stages(NodeSet& n, Workspace& w, double h, const Settings& s, int team,
                     TeamForce& force) {
  const std::ptrdiff_t N = static_cast<std::ptrdiff_t>(n.size());
  const bool zero_first = !w.forces_zero;
#pragma omp parallel num_threads(team) if (team > 1)
  {
    if (zero_first) {
#pragma omp for simd schedule(static)
      for (std::ptrdiff_t i = 0; i < N; ++i)
        w.fx[i] = w.fy[i] = w.fz[i] = 0.0;
    }
    auto eval = [&](auto&& update) {
      auto done = range_done(update);
      force(n.x.data(), n.y.data(), n.z.data(), w.fx.data(), w.fy.data(), w.fz.data(), done);
    };
    auto s1 = [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      rk4_stage_range<true, false, rigid, true, true>(n, w, h, 0.5, 1.0, s, b, e);
    };
    auto s2 = [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      rk4_stage_range<false, false, rigid, false, true>(n, w, h, 0.5, 2.0, s, b, e);
    };
    auto s3 = [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      rk4_stage_range<false, false, rigid, false, true>(n, w, h, 1.0, 2.0, s, b, e);
    };
    auto s4 = [&](std::ptrdiff_t b, std::ptrdiff_t e) {
      rk4_stage_range<false, true, rigid, false, true>(n, w, h, 0.0, 1.0, s, b, e);
    };
    eval(s1);
#pragma omp barrier
    eval(s2);
#pragma omp barrier
    eval(s3);
#pragma omp barrier
    eval(s4);
  }
}
} // namespace detail

/// A team force kernel for rk4_step_team:
///     force(x, y, z, fx, fy, fz, RangeDone done)
/// is called by every thread of the step's parallel region (a team of one when serial) and may
/// use orphaned worksharing constructs and barriers of that team. On entry f is zero; it ADDS
/// the internal force at (x, y, z) to f, and calls done(begin, end) for node ranges that
/// partition [0, N), each exactly once, from any thread, as soon as the force on the range is
/// final and no thread reads the positions of the range again in this evaluation (done moves
/// them to the next stage and zeroes their force). The integrator places a barrier after each
/// evaluation. The per-node order of additions must not depend on the team size.
///
/// One classical RK4 step of size h with such a kernel, in one parallel region of `team`
/// threads; same arithmetic as rk4_step.
template <class TeamForce>
void rk4_step_team(NodeSet& n, Workspace& w, double h, const Settings& s, int team,
                   TeamForce&& force) {
  if (s.internal_damping > 0) {
    // rigid_velocity reads the velocities as save_state leaves them (fixed nodes at rest).
    for (std::size_t i = 0; i < n.size(); ++i)
      if (n.fixed[i]) n.vx[i] = n.vy[i] = n.vz[i] = 0.0;
    detail::rigid_velocity(n, w, s.internal_damping);
    detail::rk4_team_stages<true>(n, w, h, s, team, force);
  } else {
    detail::rk4_team_stages<false>(n, w, h, s, team, force);
  }
  w.forces_zero = true;
  w.verlet_force_valid = false;
}

/// One velocity-Verlet (kick-drift-kick) step of size h. Reuses the internal force of the
/// previous call when the positions are bit-identical to where that call left them.
template <class Force>
void verlet_step(NodeSet& n, Workspace& w, double h, const Settings& s, Force&& force) {
  const std::size_t N = n.size();
  const std::size_t bytes = N * sizeof(double);
  const bool cached = w.verlet_force_valid && std::memcmp(w.x0.data(), n.x.data(), bytes) == 0 &&
                      std::memcmp(w.y0.data(), n.y.data(), bytes) == 0 &&
                      std::memcmp(w.z0.data(), n.z.data(), bytes) == 0;
  w.forces_zero = false;
  if (!cached) force(n.x.data(), n.y.data(), n.z.data(), w.fx.data(), w.fy.data(), w.fz.data());
  if (s.internal_damping > 0) detail::rigid_velocity(n, w, s.internal_damping);
  const double inv_m = 1.0 / s.mass, g = s.damping + s.internal_damping, hh = 0.5 * h;
  const bool rig = s.internal_damping > 0;
  const std::ptrdiff_t M = static_cast<std::ptrdiff_t>(N);
  const std::uint8_t* const fixed = n.fixed.data();
  // Kick (explicit damping) and drift.
#pragma omp parallel for simd num_threads(s.threads) if (s.threads > 1 && M > 4096) schedule(static)
  for (std::ptrdiff_t i = 0; i < M; ++i) {
    const double free = fixed[i] ? 0.0 : 1.0;
    const double ux = w.fx[i] + n.fx[i] + (rig ? w.rx[i] : 0.0);
    const double uy = w.fy[i] + n.fy[i] + (rig ? w.ry[i] : 0.0);
    const double uz = w.fz[i] + n.fz[i] + (rig ? w.rz[i] : 0.0);
    const double vx = free * (n.vx[i] + hh * (ux - g * n.vx[i]) * inv_m);
    const double vy = free * (n.vy[i] + hh * (uy - g * n.vy[i]) * inv_m);
    const double vz = free * (n.vz[i] + hh * (uz - g * n.vz[i]) * inv_m);
    n.vx[i] = vx;
    n.vy[i] = vy;
    n.vz[i] = vz;
    n.x[i] += h * vx;
    n.y[i] += h * vy;
    n.z[i] += h * vz;
  }
  force(n.x.data(), n.y.data(), n.z.data(), w.fx.data(), w.fy.data(), w.fz.data());
  // Second kick, damping implicit: v = (v_half + hh (F + gamma_int v_rigid)/M) / (1 + hh gamma/M)
  // (gamma = both dampings).
  const double den = 1.0 / (1.0 + hh * g * inv_m);
#pragma omp parallel for simd num_threads(s.threads) if (s.threads > 1 && M > 4096) schedule(static)
  for (std::ptrdiff_t i = 0; i < M; ++i) {
    const double free = fixed[i] ? 0.0 : 1.0;
    const double ux = w.fx[i] + n.fx[i] + (rig ? w.rx[i] : 0.0);
    const double uy = w.fy[i] + n.fy[i] + (rig ? w.ry[i] : 0.0);
    const double uz = w.fz[i] + n.fz[i] + (rig ? w.rz[i] : 0.0);
    n.vx[i] = free * den * (n.vx[i] + hh * ux * inv_m);
    n.vy[i] = free * den * (n.vy[i] + hh * uy * inv_m);
    n.vz[i] = free * den * (n.vz[i] + hh * uz * inv_m);
    w.x0[i] = n.x[i];
    w.y0[i] = n.y[i];
    w.z0[i] = n.z[i];
  }
  w.verlet_force_valid = true;
}

/// Integrates one fluid step of length dt with s.substeps sub-steps.
template <class Force>
void advance(NodeSet& n, Workspace& w, double dt, const Settings& s, Force&& force) {
  const double h = dt / s.substeps;
  for (int k = 0; k < s.substeps; ++k) {
    if (s.method == Method::RK4)
      rk4_step(n, w, h, s, force);
    else
      verlet_step(n, w, h, s, force);
  }
}

/// The same with a team force kernel for RK4 (rk4_step_team, `team` threads) and an
/// overwriting one for Verlet.
template <class TeamForce, class Force>
void advance(NodeSet& n, Workspace& w, double dt, const Settings& s, int team,
             TeamForce&& team_force, Force&& force) {
  const double h = dt / s.substeps;
  for (int k = 0; k < s.substeps; ++k) {
    if (s.method == Method::RK4)
      rk4_step_team(n, w, h, s, team, team_force);
    else
      verlet_step(n, w, h, s, force);
  }
}

/// omega_max of the network at the current positions: the largest Ritz value of a Lanczos
/// run on the finite-difference stiffness operator K u = -(F(x + eps u) - F(x - eps u))/(2 eps)
/// (fixed nodes clamped, deterministic start vector). Ritz values approach lambda_max from
/// below, fast for the extremal one; callers combine the result with a margin.
template <class Force>
double estimate_omega_max(const NodeSet& n, double mass, Force&& force, int iterations = 50) {
  const std::size_t N = n.size();
  if (N == 0) return 0.0;
  std::vector<double> q(3 * N), qprev(3 * N, 0.0), w(3 * N), xp(3 * N), fp(3 * N), fm(3 * N);
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto rnd = [&state]() {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
  };
  double nn = 0;
  for (std::size_t i = 0; i < N; ++i)
    for (int c = 0; c < 3; ++c) {
      const double r = n.fixed[i] ? 0.0 : rnd();
      q[c * N + i] = r;
      nn += r * r;
    }
  if (nn == 0) return 0.0;
  for (double& v : q)
    v /= std::sqrt(nn);
  double scale = 1.0;
  for (std::size_t i = 0; i < N; ++i)
    scale = std::max({scale, std::abs(n.x[i]), std::abs(n.y[i]), std::abs(n.z[i])});
  const double eps = 1e-6 * scale; // relative perturbation: truncation O(eps^2), round-off O(1e-10)
  auto apply = [&]() {             // w = K q
    for (int sign = -1; sign <= 1; sign += 2) {
      for (std::size_t i = 0; i < N; ++i) {
        xp[i] = n.x[i] + sign * eps * q[i];
        xp[N + i] = n.y[i] + sign * eps * q[N + i];
        xp[2 * N + i] = n.z[i] + sign * eps * q[2 * N + i];
      }
      std::vector<double>& f = sign > 0 ? fp : fm;
      force(xp.data(), xp.data() + N, xp.data() + 2 * N, f.data(), f.data() + N, f.data() + 2 * N);
    }
    for (std::size_t c = 0; c < 3; ++c)
      for (std::size_t i = 0; i < N; ++i)
        w[c * N + i] = n.fixed[i] ? 0.0 : -(fp[c * N + i] - fm[c * N + i]) / (2 * eps);
  };
  std::vector<double> alpha, beta;
  double b = 0;
  const int m = static_cast<int>(std::min<std::size_t>(iterations, 3 * N));
  for (int j = 0; j < m; ++j) {
    apply();
    double a = 0;
    for (std::size_t i = 0; i < 3 * N; ++i)
      a += w[i] * q[i];
    double bb = 0;
    for (std::size_t i = 0; i < 3 * N; ++i) {
      w[i] -= a * q[i] + b * qprev[i];
      bb += w[i] * w[i];
    }
    alpha.push_back(a);
    b = std::sqrt(bb);
    if (j + 1 == m || b <= 1e-12 * std::abs(a)) break;
    beta.push_back(b);
    for (std::size_t i = 0; i < 3 * N; ++i) {
      qprev[i] = q[i];
      q[i] = w[i] / b;
    }
  }
  const Eigen::Index k = static_cast<Eigen::Index>(alpha.size());
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index i = 0; i < k; ++i) {
    t(i, i) = alpha[std::size_t(i)];
    if (i + 1 < k) t(i, i + 1) = t(i + 1, i) = beta[std::size_t(i)];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(t, Eigen::EigenvaluesOnly);
  const double lambda = es.eigenvalues().maxCoeff();
  return std::sqrt(std::max(lambda, 0.0) / mass);
}

/// Result of a stability check.
struct Stability {
  double omega_max = 0;    ///< estimate used [1/dt]
  double omega_bound = 0;  ///< Gershgorin upper bound [1/dt]
  double omega_h = 0;      ///< omega_max * dt / substeps
  double limit = 0;        ///< kSafety * stability_limit(method)
  int substeps_needed = 1; ///< smallest sub-cycling that is stable
  double k_max = 0;        ///< largest stable spring constant at the current sub-cycling
  bool ok() const { return omega_h <= limit; }
};

/// Combines the Lanczos estimate (times 1.05 for its bias from below, capped by the
/// Gershgorin bound) with the integrator's limit. omega scales as sqrt(k).
inline Stability assess(double omega_lanczos, double omega_gershgorin, double dt, const Settings& s,
                        double k) {
  Stability r;
  r.omega_bound = omega_gershgorin;
  r.omega_max = std::min(1.05 * omega_lanczos, omega_gershgorin);
  r.limit = kSafety * stability_limit(s.method);
  r.omega_h = r.omega_max * dt / s.substeps;
  r.substeps_needed = std::max(1, static_cast<int>(std::ceil(r.omega_max * dt / r.limit)));
  const double ratio = r.limit / std::max(r.omega_h, 1e-300);
  r.k_max = k * ratio * ratio;
  return r;
}

/// Throws ConfigError naming `key_path` (e.g. "bodies[0].k") when `st` is not stable.
inline void require_stable(const Stability& st, const std::string& body,
                           const std::string& key_path, double k, const Settings& s) {
  if (st.ok()) return;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "body '%s': omega_max*dt = %.4g (omega_max = %.4g 1/dt, %d substep(s)) exceeds "
                "%.0f%% of the %s limit %.3f; largest stable k = %.4g, or keep k and set "
                "substeps >= %d",
                body.c_str(), st.omega_h, st.omega_max, s.substeps, 100 * kSafety,
                to_string(s.method), stability_limit(s.method), st.k_max, st.substeps_needed);
  char range[64];
  std::snprintf(range, sizeof range, "(0, %.4g] at substeps = %d", st.k_max, s.substeps);
  char val[32];
  std::snprintf(val, sizeof val, "%.6g", k);
  throw ConfigError(key_path, val, range, "m*dt^-2", buf);
}

/// Spectral radius of one sub-step of size h of the integrator on a damped mode
/// x'' = -omega^2 x - rate x' (rate = gamma / M). RK4: the 4th-order Taylor polynomial of h A;
/// Verlet: explicit first half-kick, drift, implicit second half-kick (as verlet_step).
inline double amplification_radius(Method m, double h, double omega, double rate) {
  double a11, a12, a21, a22; // the amplification matrix acting on (x, v)
  if (m == Method::RK4) {
    // A = [[0, 1], [-w2, -r]] times h; P = I + A + A^2/2 + A^3/6 + A^4/24 (Horner).
    const double w2 = omega * omega * h * h, r = rate * h;
    const double b11 = 0, b12 = 1, b21 = -w2, b22 = -r;
    double p11 = 1, p12 = 0, p21 = 0, p22 = 1;
    for (int k = 4; k >= 1; --k) { // P := I + (A P) / k
      const double q11 = (b11 * p11 + b12 * p21) / k, q12 = (b11 * p12 + b12 * p22) / k;
      const double q21 = (b21 * p11 + b22 * p21) / k, q22 = (b21 * p12 + b22 * p22) / k;
      p11 = 1 + q11, p12 = q12, p21 = q21, p22 = 1 + q22;
    }
    a11 = p11, a12 = p12, a21 = p21, a22 = p22;
  } else {
    const double hh = 0.5 * h, w2 = omega * omega, a = hh * rate, den = 1.0 / (1.0 + a);
    // v_half = (1 - a) v - hh w2 x; x1 = x + h v_half; v1 = (v_half - hh w2 x1) / (1 + a)
    const double vh_x = -hh * w2, vh_v = 1 - a;
    const double x1_x = 1 + h * vh_x, x1_v = h * vh_v;
    a11 = x1_x, a12 = x1_v;
    a21 = den * (vh_x - hh * w2 * x1_x), a22 = den * (vh_v - hh * w2 * x1_v);
  }
  const double tr = a11 + a22, det = a11 * a22 - a12 * a21, disc = 0.25 * tr * tr - det;
  if (disc >= 0) {
    const double s = std::sqrt(disc);
    return std::max(std::abs(0.5 * tr + s), std::abs(0.5 * tr - s));
  }
  return std::sqrt(std::max(det, 0.0));
}

/// True if every mode with omega in [0, omega_max] is stable under the damping `gamma` (both
/// dampings together [M/dt]) with the margin kSafety: gamma / M is scaled by 1 / kSafety before
/// the test (omega_max has its own margin in assess()).
inline bool damping_stable(const Settings& s, double dt, double omega_max, double gamma) {
  const double h = dt / s.substeps, rate = gamma / s.mass / kSafety, w = omega_max;
  if (!std::isfinite(rate) || !std::isfinite(w)) return false;
  constexpr int samples = 64;
  for (int j = 0; j <= samples; ++j)
    if (amplification_radius(s.method, h, w * j / samples, rate) > 1.0 + 1e-12) return false;
  return true;
}

/// Throws ConfigError naming `<key_prefix>.damping` (or `.internal_damping`, whichever is the
/// larger share) when the damping of `s` makes the explicit update unstable, with the largest
/// stable value of that key (the other held).
inline void require_stable_damping(const Settings& s, double dt, double omega_max,
                                   const std::string& body, const std::string& key_prefix) {
  const double g = s.damping + s.internal_damping;
  if (g <= 0 || damping_stable(s, dt, omega_max, g)) return;
  const bool internal = s.internal_damping > s.damping;
  const double other = internal ? s.damping : s.internal_damping;
  const double value = internal ? s.internal_damping : s.damping;
  // Largest stable value of the named key: bisection between a stable and an unstable one.
  double lo = 0, hi = value;
  if (!damping_stable(s, dt, omega_max, other)) hi = lo = 0; // (the other alone is unstable)
  for (int i = 0; i < 60 && hi > lo; ++i) {
    const double mid = 0.5 * (lo + hi);
    (damping_stable(s, dt, omega_max, other + mid) ? lo : hi) = mid;
  }
  const std::string key = key_prefix + (internal ? ".internal_damping" : ".damping");
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "body '%s': damping rate gamma/M*dt = %.4g per substep makes the explicit %s "
                "update unstable (%d substep(s), node mass %.4g); largest stable %s = %.4g, or "
                "raise substeps",
                body.c_str(), g / s.mass * dt / s.substeps, to_string(s.method), s.substeps, s.mass,
                key.c_str(), lo);
  char range[64];
  std::snprintf(range, sizeof range, "[0, %.4g] at substeps = %d", lo, s.substeps);
  char val[32];
  std::snprintf(val, sizeof val, "%.6g", value);
  throw ConfigError(key, val, range, "m/dt", buf);
}

} // namespace capsim::solid
