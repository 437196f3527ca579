// stability.cpp -- the first geometry update's stability analysis of the explicit coupling
// (header: "Stability of the explicit coupling"): per free node the 3x3 tensor
// A_i = sum_links lambda_i 6 w_q rho_ref c_q c_q^T, its largest eigenvalue alpha_i against the
// node mass; for a free rigid body the 6x6 wall response of its rigid motion against its mass
// and inertia tensor.
#include "state.hpp"

#include <capsim/core/error.hpp>

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace capsim::coupling::detail {

namespace {

/// Largest eigenvalue of the symmetric 3x3 matrix (xx, yy, zz, xy, xz, yz) (trigonometric
/// form).
double max_eigenvalue(const double* a) {
  const double p1 = a[3] * a[3] + a[4] * a[4] + a[5] * a[5];
  const double tr = a[0] + a[1] + a[2];
  if (p1 <= 1e-300) return std::max({a[0], a[1], a[2]});
  const double q = tr / 3.0;
  const double p2 =
      (a[0] - q) * (a[0] - q) + (a[1] - q) * (a[1] - q) + (a[2] - q) * (a[2] - q) + 2.0 * p1;
  const double p = std::sqrt(p2 / 6.0);
  const double b0 = (a[0] - q) / p, b1 = (a[1] - q) / p, b2 = (a[2] - q) / p;
  const double b3 = a[3] / p, b4 = a[4] / p, b5 = a[5] / p;
  const double det = b0 * (b1 * b2 - b5 * b5) - b3 * (b3 * b2 - b5 * b4) + b4 * (b3 * b5 - b1 * b4);
  const double r = std::clamp(det / 2.0, -1.0, 1.0);
  return q + 2.0 * p * std::cos(std::acos(r) / 3.0);
}

/// A_i of every node of body bi (6 entries per node, xx yy zz xy xz yz) into `tensor`.
void wall_tensors(const BounceBackState& state, const BoundaryLinks& links, std::size_t bi,
                  double rho_ref, std::vector<double>& tensor) {
  tensor.assign(6 * state.bodies[bi].node_count, 0.0);
  for (const auto& run : state.runs) {
    if (run.body != bi) continue;
    const std::int32_t* ids = state.run_nodes(run);
    const double* lws = state.run_weights(run);
    for (std::size_t l = run.l0; l < run.l1; ++l) {
      const int q = links.q[l];
      const double cq = 6.0 * state.w[q] * rho_ref;
      const double c0 = state.c[q][0], c1 = state.c[q][1], c2 = state.c[q][2];
      for (std::size_t k = 0; k < 3; ++k) {
        const double g = cq * lws[3 * (l - run.l0) + k];
        double* a = &tensor[6 * std::size_t(ids[3 * (l - run.l0) + k])];
        a[0] += g * c0 * c0;
        a[1] += g * c1 * c1;
        a[2] += g * c2 * c2;
        a[3] += g * c0 * c1;
        a[4] += g * c0 * c2;
        a[5] += g * c1 * c2;
      }
    }
  }
}

/// The estimate of one body from its nodes' tensors.
CouplingStability estimate(const BodyState& body, const std::vector<double>& tensor, double dt,
                           double limit) {
  const NodeSet& nodes = body.elastic->nodes();
  CouplingStability st;
  double total[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < body.node_count; ++i) {
    if (nodes.fixed[i]) continue;
    for (int k = 0; k < 6; ++k)
      total[k] += tensor[6 * i + std::size_t(k)];
    const double lam = max_eigenvalue(&tensor[6 * i]);
    if (lam > st.alpha_max) {
      st.alpha_max = lam;
      st.node = std::int64_t(i);
    }
  }
  st.alpha_body = max_eigenvalue(total);
  st.mass = body.elastic->node_mass();
  st.ratio = st.mass > 0 ? st.alpha_max * dt / st.mass : std::numeric_limits<double>::infinity();
  st.limit = limit;
  st.min_mass = st.alpha_max * dt / limit;
  return st;
}

/// A free rigid body: node velocities u_i = V + Omega x r_i = J_i (V, Omega) (r_i from the
/// centre of mass) receive F_i = -A_i u_i, so the rigid motion q = (V, Omega) follows
/// M_r dq/dt = -C q with C = sum_i J_i^T A_i J_i and M_r = diag(M, M, M, I): the per-step
/// factor is the largest generalised eigenvalue of (C, M_r) times dt (a rigid body with
/// M_r -> 0 has no stable step, like a node with m -> 0). Locked degrees of freedom are not
/// removed (conservative).
void estimate_rigid(const BodyState& body, const std::vector<double>& tensor, double dt,
                    double limit, CouplingStability& st) {
  const ElasticBody& b = *body.elastic;
  const NodeSet& nodes = b.nodes();
  const RigidInertia in = b.rigid_inertia();
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t i = 0; i < body.node_count; ++i) {
    const double* t = &tensor[6 * i];
    if (t[0] == 0 && t[1] == 0 && t[2] == 0) continue;
    Eigen::Matrix3d A;
    A << t[0], t[3], t[4], t[3], t[1], t[5], t[4], t[5], t[2];
    const double rx = nodes.x[i] - in.centre[0], ry = nodes.y[i] - in.centre[1],
                 rz = nodes.z[i] - in.centre[2];
    Eigen::Matrix<double, 3, 6> J;
    // Omega x r = -[r]x Omega
    J << 1, 0, 0, 0, rz, -ry, //
        0, 1, 0, -rz, 0, rx,  //
        0, 0, 1, ry, -rx, 0;
    C.noalias() += J.transpose() * A * J;
  }
  Eigen::Matrix<double, 6, 6> Mr = Eigen::Matrix<double, 6, 6>::Zero();
  Mr(0, 0) = Mr(1, 1) = Mr(2, 2) = in.mass;
  const double* I = in.inertia;
  Mr.block<3, 3>(3, 3) << I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2];
  st.mass = in.mass;
  st.limit = limit;
  double lambda = std::numeric_limits<double>::infinity();
  if (in.mass > 0 && Mr.block<3, 3>(3, 3).determinant() > 0) {
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(
        C, Mr, Eigen::EigenvaluesOnly);
    if (es.info() == Eigen::Success) lambda = es.eigenvalues().maxCoeff();
  }
  st.ratio = lambda * dt;
  // mass and inertia scale together with the density: M_min = M ratio / limit
  st.min_mass = std::isfinite(st.ratio) ? in.mass * st.ratio / limit : st.ratio;
}

} // namespace

void analyse_stability(BounceBackState& state, const BoundaryLinks& links,
                       const BounceBackParams& params, double rho_ref, double dt, double limit) {
  const bool average = params.average_two_steps;
  std::vector<double> tensor;
  for (std::size_t bi = 0; bi < state.bodies.size(); ++bi) {
    BodyState& body = state.bodies[bi];
    wall_tensors(state, links, bi, rho_ref, tensor);
    CouplingStability st = estimate(body, tensor, dt, limit);
    st.motion = body.elastic->motion();
    if (st.motion == BodyMotion::free) estimate_rigid(body, tensor, dt, limit, st);
    // Fixed and prescribed rigid bodies: the fluid's force does not move them, so there is no
    // explicit feedback loop to bound.
    st.checked =
        st.alpha_max > 0 && (st.motion == BodyMotion::deformable || st.motion == BodyMotion::free);
    body.stability = st;
    if (!params.check_stability || !st.checked) continue;
    if (st.motion == BodyMotion::free) {
      // The two-step average is not required: it guards against the layer-relative mode of
      // lattice-spring shells; a rigid body has only its 6 rigid degrees of freedom.
      if (!(st.ratio <= limit))
        throw ConfigError(
            fmt::format("bodies[{}].density", bi), fmt::format("mass {:.6g}", st.mass),
            fmt::format("mass >= {:.4g}", st.min_mass), "m",
            fmt::format("free rigid body '{}' is too light for the explicit fluid coupling: the "
                        "wall response of its rigid motion (largest generalised eigenvalue of "
                        "sum_i J_i^T A_i J_i against diag(M, I)) gives {:.4g} per step, above "
                        "the stable bound {:.4g} ({} x {:.3g} for {}). Raise its density by a "
                        "factor >= {:.4g}, or coupling.check_stability: false knowingly",
                        body.elastic->name(), st.ratio, limit, BounceBack::kStabilitySafety,
                        average ? 4.0 / 3.0 : 2.0,
                        average ? "average_two_steps: true (4/3)" : "average_two_steps: false (2)",
                        st.ratio / limit));
      continue;
    }
    if (!average)
      throw ConfigError(
          key(params, "average_two_steps"), "false", "true", "",
          fmt::format("body '{}' (bodies[{}]) has free nodes on fluid links: without the "
                      "two-step average the explicit coupling of lattice-spring nodes is "
                      "unstable at every node mass (docs/modules/coupling_bounce_back.md). Use "
                      "average_two_steps: true, or check_stability: false knowingly",
                      body.elastic->name(), bi));
    if (!(st.ratio <= limit))
      throw ConfigError(
          fmt::format("bodies[{}].mass", bi), fmt::format("{}", st.mass),
          fmt::format(">= {:.4g}", st.min_mass), "m",
          fmt::format(
              "body '{}': node mass {} is too light for the explicit fluid coupling. Node {} "
              "carries links whose moving-wall term returns a force -alpha u per step with "
              "alpha = {:.4g} m/dt (largest eigenvalue of sum_links lambda 6 w_q rho c_q "
              "c_q^T); alpha dt/m = {:.4g} exceeds the stable bound {:.4g} ({} x {:.3g} for "
              "{}). Set bodies[{}].mass >= {:.4g} (neutrally buoyant: fluid density x shell "
              "volume / nodes), or coupling.check_stability: false knowingly",
              body.elastic->name(), st.mass, st.node, st.alpha_max, st.ratio, limit,
              BounceBack::kStabilitySafety, average ? 4.0 / 3.0 : 2.0,
              average ? "average_two_steps: true (4/3)" : "average_two_steps: false (2)", bi,
              st.min_mass));
  }
}

} // namespace capsim::coupling::detail
