// initial_flow.cpp -- the initial state of the fluid from the scene (initial_flow).
//
// rest and uniform are the equilibrium at rho0 and the velocity. couette and poiseuille are
// plane-parallel flows u(z) between the walls; they start from the populations of the
// lattice's own steady solution, so that nothing has to spin up. For a steady flow that
// depends on z alone, the pull update f_q(z) = f*_q(z - c_qz), f* = f - (f - feq)/tau + S_q
// (S_q Guo's source) has, with E g(z) = g(z - c_qz) and D = 1 - E, the solution
//     f_q = E (1 + (tau - 1) D)^-1 G_q = G_q - tau sum_{n >= 1} (1 - tau)^(n - 1) D^n G_q,
//     G_q(z) = feq_q(rho0, u(z)) + tau S_q(u(z)),
// a finite sum for polynomial profiles: G is of degree 2 in z for Couette flow (u linear, feq
// quadratic in u) and 4 for Poiseuille flow, so n <= 4 is exact. Its moments are rho0 and
// rho0 u - F/2 exactly (the D and D^2 terms give -rho0 nu u'' = F, the momentum balance), and
// its D term is the Chapman-Enskog non-equilibrium part -3 w_q tau c_qx c_qz u'(z) (plus terms
// of order u u' and u''): the shear stress is the steady one from step 0. The post-collision
// populations the next update pulls are f*_q(z) = f_q(z + c_qz). With the profiles below
// (the lattice's exact steady profiles, halfway bounce-back slip included:
// docs/validation/fluid.md secs. 1-2), the walls' bounce-back closes the same solution, and the
// state is steady to round-off.
#include "initial_flow.hpp"

#include "d3q19_kernel.hpp"

#include <capsim/core/error.hpp>

#include <fmt/format.h>

#include <cmath>
#include <string>

namespace capsim {

namespace lbm {

namespace {
namespace k = d3q19;

std::string key(const LbmD3Q19Params& p, const char* name) {
  return p.key_path.empty() ? std::string(name) : p.key_path + "." + name;
}

std::string vec_text(const Vec3& v) {
  return fmt::format("[{}, {}, {}]", v[0], v[1], v[2]);
}

} // namespace

void validate_initial_flow(const LbmD3Q19Params& p) {
  const std::string& kind = p.initial_flow;
  const Vec3& u0 = p.initial_velocity;
  const bool walls = p.bottom_wall && p.top_wall;
  if (kind != "uniform" && (u0[0] != 0.0 || u0[1] != 0.0 || u0[2] != 0.0))
    throw ConfigError(key(p, "initial_velocity"), vec_text(u0), "[0, 0, 0]", "dx/dt",
                      fmt::format("initial_velocity is the velocity of initial_flow: uniform; "
                                  "initial_flow is {}",
                                  kind));
  if (kind == "uniform") {
    const double u = std::sqrt(u0[0] * u0[0] + u0[1] * u0[1] + u0[2] * u0[2]);
    if (!(u < p.velocity_limit))
      throw ConfigError(key(p, "initial_velocity"), vec_text(u0),
                        fmt::format("|u| < velocity_limit = {}", p.velocity_limit), "dx/dt",
                        "the lattice cannot carry this velocity");
    if (walls && u0[2] != 0.0)
      throw ConfigError(key(p, "initial_velocity"), vec_text(u0), "a z component of 0", "dx/dt",
                        "a uniform flow through the flat walls at z = -1/2 and nz - 1/2; turn "
                        "both walls off (z periodic) or set the z component to 0");
    return;
  }
  if (kind != "couette" && kind != "poiseuille") return; // rest
  if (!walls)
    throw ConfigError(key(p, "initial_flow"), kind, "rest or uniform without walls", "",
                      fmt::format("a {} profile lives between the two flat walls, and both "
                                  "walls are off (z periodic); turn bottom_wall and top_wall on",
                                  kind == "couette" ? "Couette" : "Poiseuille"));
  if (p.top_wall_velocity != 0.0 && p.top_wall_start_step > 0)
    throw ConfigError(key(p, "top_wall_start_step"), fmt::format("{}", p.top_wall_start_step),
                      "0 with initial_flow: " + kind, "steps",
                      fmt::format("the {} profile is the flow of the top wall moving at "
                                  "top_wall_velocity, which here starts only at step {}; start "
                                  "it at step 0 or start from rest",
                                  kind, p.top_wall_start_step));
  const Vec3& F = p.body_force;
  if (F[2] != 0.0)
    throw ConfigError(key(p, "body_force"), vec_text(F),
                      "a z component of 0 with initial_flow: " + kind, "m*dx/dt^2",
                      "the initial profiles have a uniform density; a body force towards a wall "
                      "needs a hydrostatic density gradient they do not impose: start from rest");
  if (kind == "couette" && (F[0] != 0.0 || F[1] != 0.0))
    throw ConfigError(key(p, "initial_flow"), kind, "poiseuille with a body force", "",
                      fmt::format("with body_force {} the steady flow is not the linear Couette "
                                  "profile: initial_flow: poiseuille is the steady flow of the "
                                  "body force and the moving wall together",
                                  vec_text(F)));
}

Vec3 initial_velocity(const LbmD3Q19Params& p, double z) {
  const std::string& kind = p.initial_flow;
  if (kind == "uniform") return p.initial_velocity;
  if (kind != "couette" && kind != "poiseuille") return {0.0, 0.0, 0.0};
  const double H = p.nz, zp = z + 0.5; // distance from the bottom wall plane
  const double V = p.top_wall_velocity;
  Vec3 u{V * zp / H, 0.0, 0.0};
  if (kind == "poiseuille") {
    // docs/validation/fluid.md sec. 2: exact for BGK + Guo forcing with halfway bounce-back
    const double nu = (p.tau - 0.5) / 3.0, lam = (p.tau - 0.5) * (p.tau - 0.5);
    const double shape = zp * (H - zp) / (2.0 * nu) + (16.0 * lam - 3.0) / (24.0 * nu);
    u[0] += p.body_force[0] / p.rho0 * shape;
    u[1] += p.body_force[1] / p.rho0 * shape;
  }
  return u;
}

} // namespace lbm

namespace {
namespace k = lbm::d3q19;

/// G_q(z) = feq_q(rho0, u(z)) + tau S_q(u(z)) for all q.
void steady_source(const LbmD3Q19Params& p, double z, double* G) {
  const Vec3 u = lbm::initial_velocity(p, z);
  k::equilibrium(p.rho0, u[0], u[1], u[2], G);
  const Vec3& F = p.body_force;
  if (F[0] == 0.0 && F[1] == 0.0 && F[2] == 0.0) return;
  const double a = p.tau - 0.5; // tau (1 - 1/(2 tau))
  for (int q = 0; q < k::Q; ++q) {
    const double cu = k::C[q][0] * u[0] + k::C[q][1] * u[1] + k::C[q][2] * u[2];
    double s = 0;
    for (int d = 0; d < 3; ++d)
      s += (3.0 * (k::C[q][d] - u[std::size_t(d)]) + 9.0 * cu * k::C[q][d]) * F[std::size_t(d)];
    G[q] += a * k::W[q] * s;
  }
}

/// Post-collision populations f*_q(z) of the steady plane-parallel solution (file comment).
void steady_populations(const LbmD3Q19Params& p, double z, double* out) {
  constexpr int kTerms = 4; // exact for G of degree <= 4 in z
  // G at z + c - m c for m = 0..kTerms, per direction sign c in {-1, 0, 1}
  double G[3][kTerms + 1][k::Q];
  for (int c = -1; c <= 1; ++c)
    for (int m = 0; m <= kTerms; ++m)
      steady_source(p, z + c - m * c, G[c + 1][m]);
  const double tau = p.tau;
  for (int q = 0; q < k::Q; ++q) {
    const int c = k::C[q][2];
    const auto& g = G[c + 1];
    double f = g[0][q];
    if (c != 0) {
      // D^n g(z') = sum_m (-1)^m C(n, m) g(z' - m c), z' = z + c
      double weight = tau; // tau (1 - tau)^(n - 1)
      for (int n = 1; n <= kTerms; ++n) {
        double dn = 0, binom = 1;
        for (int m = 0; m <= n; ++m) {
          dn += ((m & 1) ? -binom : binom) * g[m][q];
          binom = binom * (n - m) / (m + 1);
        }
        f -= weight * dn;
        weight *= 1.0 - tau;
      }
    }
    out[q] = f;
  }
}

} // namespace

Vec3 LbmD3Q19::initial_velocity_at(double z) const {
  return lbm::initial_velocity(params_, z);
}

void LbmD3Q19::set_initial_flow() {
  // The flows depend on z alone: one set of populations per layer, copied over the whole padded
  // layer (the x and y ghost images included) of both lattices. The z ghost layers are the
  // walls' (apply_boundaries) or the periodic images (uniform, no walls).
  double f[Q];
  for (int z = -1; z <= nz_; ++z) {
    const int zc = z < 0 ? 0 : (z >= nz_ ? nz_ - 1 : z);
    if (params_.initial_flow == "uniform") // no gradient: the equilibrium
      k::equilibrium(params_.rho0, params_.initial_velocity[0], params_.initial_velocity[1],
                     params_.initial_velocity[2], f);
    else
      steady_populations(params_, double(zc), f);
    for (auto& lattice : f_)
      for (int q = 0; q < Q; ++q) {
        double* layer = lattice.data() + std::size_t(q) * block_ + pad_index(-1, -1, z);
        std::fill(layer, layer + std::size_t(px_) * std::size_t(py_), f[q]);
      }
  }
  // The fields the first update will compute: rho0 and the profile at the cell centres.
  for (int z = 0; z < nz_; ++z) {
    const Vec3 u = initial_velocity_at(double(z));
    const std::size_t l0 = std::size_t(nx_) * std::size_t(ny_) * std::size_t(z);
    const std::size_t l1 = l0 + std::size_t(nx_) * std::size_t(ny_);
    std::fill(rho_.begin() + std::ptrdiff_t(l0), rho_.begin() + std::ptrdiff_t(l1), params_.rho0);
    std::fill(ux_.begin() + std::ptrdiff_t(l0), ux_.begin() + std::ptrdiff_t(l1), u[0]);
    std::fill(uy_.begin() + std::ptrdiff_t(l0), uy_.begin() + std::ptrdiff_t(l1), u[1]);
    std::fill(uz_.begin() + std::ptrdiff_t(l0), uz_.begin() + std::ptrdiff_t(l1), u[2]);
  }
  fields_stale_ = false;
}

} // namespace capsim
