// Contract tests over every registered elastic body (capsim::ElasticBody), each built with
// its small instance from contract::suite():
//  1. schema: every key documented, defaults valid, bad values rejected with the key path;
//  2. geometry: surfaces and adhesive nodes index existing nodes; node mass positive;
//  3. the undeformed body is stress-free, and a rigid translation + rotation of it stays so;
//     a rigid motion of a deformed body leaves its energy unchanged and rotates its forces;
//  4. internal force = -dU/dx (central finite differences of elastic_energy()) on every
//     coordinate of a deformed body;
//  5. Newton's third law: the internal forces sum to zero, and so do their torques;
//  6. the stability guard refuses a time step, naming a parameter, and the largest time step
//     it accepts is stable (300 steps of a deformed body keep the energy bounded);
//  7. save_state/load_state at step 37: the restored body continues bit for bit (nodes,
//     energies, observables); a truncated archive is refused with CheckpointError;
//  8. NaN in a node is found by find_non_finite; observables, report, memory.
// Rigid bodies (motion() not deformable) have no internal forces and no springs: cases 3, 4
// and 6 check instead that advance() keeps the surface rigid (pairwise node distances of the
// built body), that a free body's momentum and angular momentum change by the impulse of the
// external node forces (M dV = dt sum f_i, dL = dt sum r_i x f_i) and a fixed or prescribed
// one's motion does not depend on them, that the kinetic energy is (1/2) M V^2 +
// (1/2) Omega.I.Omega with the node velocities V + Omega x r, and that no time step is refused.
// The internal force is read through the interface: one advance() of length h from rest with
// no external force gives v = h F/M up to O((h omega)^2) (h = 1e-5: ~1e-12 relative); the
// body's state is saved before and restored after, through save_state/load_state. Every
// node is freed (fixed = 0) for the force checks, so that the probe sees all of them.
#include "contract.hpp"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace capsim;

namespace {

std::vector<std::string> bodies() {
  return contract::modules_of(ModuleKind::Body);
}

ElasticBody& body_of(System& s) {
  REQUIRE(s.bodies.size() == 1);
  return *s.bodies[0];
}

/// Re-reads the body's own state, so that caches of the old positions are dropped.
void reload(ElasticBody& b) {
  StateWriter w;
  b.save_state(w);
  StateReader r(w.bytes(), b.name());
  b.load_state(r);
}

struct Forces {
  std::vector<double> x, y, z;
  double max_abs() const {
    double m = 0;
    for (const auto* v : {&x, &y, &z})
      for (double f : *v)
        m = std::max(m, std::abs(f));
    return m;
  }
};

/// The internal force on every node at the current positions (see the header comment).
Forces internal_forces(ElasticBody& b) {
  constexpr double h = 1e-5;
  StateWriter saved;
  b.save_state(saved);
  NodeSet& n = b.nodes();
  for (auto* v : {&n.vx, &n.vy, &n.vz, &n.fx, &n.fy, &n.fz})
    std::fill(v->begin(), v->end(), 0.0);
  reload(b);
  b.advance(StepInfo{0, h, 1});
  const double m = b.node_mass();
  Forces f;
  for (std::size_t i = 0; i < n.size(); ++i) {
    f.x.push_back(m * n.vx[i] / h);
    f.y.push_back(m * n.vy[i] / h);
    f.z.push_back(m * n.vz[i] / h);
  }
  StateReader r(saved.bytes(), b.name());
  b.load_state(r);
  return f;
}

/// Displaces each node by up to 0.05 dx (a non-rigid deformation); frees every node first
/// unless `keep_fixed`.
void free_and_deform(ElasticBody& b, bool keep_fixed = false) {
  NodeSet& n = b.nodes();
  if (!keep_fixed) std::fill(n.fixed.begin(), n.fixed.end(), 0);
  const CounterRng rng(9, streams::user);
  for (std::size_t i = 0; i < n.size(); ++i) {
    n.x[i] += 0.05 * rng.uniform(0, i) - 0.025;
    n.y[i] += 0.05 * rng.uniform(1, i) - 0.025;
    n.z[i] += 0.05 * rng.uniform(2, i) - 0.025;
  }
  reload(b);
}

/// x -> R x + t for a rotation R about an oblique axis by 0.7 rad.
struct RigidMotion {
  double r[3][3];
  double t[3] = {1.25, -0.5, 0.75};
  RigidMotion() {
    const double ax[3] = {1 / std::sqrt(3.0), 1 / std::sqrt(3.0), 1 / std::sqrt(3.0)};
    const double c = std::cos(0.7), s = std::sin(0.7);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        r[i][j] = (i == j ? c : 0.0) + (1 - c) * ax[i] * ax[j];
    r[0][1] -= s * ax[2], r[0][2] += s * ax[1], r[1][0] += s * ax[2];
    r[1][2] -= s * ax[0], r[2][0] -= s * ax[1], r[2][1] += s * ax[0];
  }
  void apply(ElasticBody& b) const {
    NodeSet& n = b.nodes();
    for (std::size_t i = 0; i < n.size(); ++i) {
      const double p[3] = {n.x[i], n.y[i], n.z[i]};
      n.x[i] = r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + t[0];
      n.y[i] = r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + t[1];
      n.z[i] = r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + t[2];
    }
    reload(b);
  }
};

double total_energy(const ElasticBody& b) {
  return b.elastic_energy() + b.kinetic_energy();
}

/// Largest change of a pairwise node distance (node 0 and every k-th node against all).
double rigidity_error(const NodeSet& a, const NodeSet& b) {
  double worst = 0;
  const std::size_t step = std::max<std::size_t>(1, a.size() / 16);
  for (std::size_t i = 0; i < a.size(); i += step)
    for (std::size_t j = 0; j < a.size(); ++j) {
      const double da = std::hypot(a.x[i] - a.x[j], a.y[i] - a.y[j], a.z[i] - a.z[j]);
      const double db = std::hypot(b.x[i] - b.x[j], b.y[i] - b.y[j], b.z[i] - b.z[j]);
      worst = std::max(worst, std::abs(da - db));
    }
  return worst;
}

/// Velocity V and angular velocity Omega of rigid node velocities v_i = V + Omega x (x_i - X)
/// about the rigid_inertia() centre X, by least squares over the nodes; `residual`: the largest
/// deviation of a node velocity from that rigid field.
void rigid_fit(const ElasticBody& b, double V[3], double W[3], double& residual) {
  const NodeSet& n = b.nodes();
  const RigidInertia in = b.rigid_inertia();
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> r = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double x = n.x[i] - in.centre[0], y = n.y[i] - in.centre[1], z = n.z[i] - in.centre[2];
    Eigen::Matrix<double, 3, 6> J;
    J << 1, 0, 0, 0, z, -y, 0, 1, 0, -z, 0, x, 0, 0, 1, y, -x, 0;
    A += J.transpose() * J;
    r += J.transpose() * Eigen::Vector3d(n.vx[i], n.vy[i], n.vz[i]);
  }
  const Eigen::Matrix<double, 6, 1> q = A.ldlt().solve(r);
  residual = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double x = n.x[i] - in.centre[0], y = n.y[i] - in.centre[1], z = n.z[i] - in.centre[2];
    const double u[3] = {q[0] + q[4] * z - q[5] * y, q[1] + q[5] * x - q[3] * z,
                         q[2] + q[3] * y - q[4] * x};
    residual = std::max(
        {residual, std::abs(u[0] - n.vx[i]), std::abs(u[1] - n.vy[i]), std::abs(u[2] - n.vz[i])});
  }
  for (int a = 0; a < 3; ++a)
    V[a] = q[a], W[a] = q[3 + a];
}

} // namespace

TEST_CASE("body contract: schema documented, defaults valid, bad parameters rejected") {
  // A build may leave every elastic body module out; the cases then check nothing, and say so.
  if (bodies().empty())
    WARN("no elastic body registered: the elastic body contract checks nothing");
  for (const auto& name : bodies()) {
    INFO("body " << name);
    const auto& info = contract::suite().registry.body(name);
    contract::check_info(info, "bodies[0]");
    auto sys = contract::build_body(name);
    CHECK(body_of(*sys).model() == name);
  }
}

// The schema convention gives every number a unit ("1" for a pure number).
TEST_CASE("body contract: every number in the schema has a unit") {
  for (const auto& name : bodies()) {
    INFO("body " << name);
    contract::check_units(contract::suite().registry.body(name).schema);
  }
}

TEST_CASE("body contract: surfaces and adhesive nodes index the body's nodes") {
  for (const auto& name : bodies()) {
    INFO("body " << name);
    auto sys = contract::build_body(name);
    const ElasticBody& b = body_of(*sys);
    const auto n = std::int64_t(b.nodes().size());
    REQUIRE(n > 0);
    CHECK(b.node_mass() > 0);
    for (const auto* v : {&b.nodes().y, &b.nodes().z, &b.nodes().vx, &b.nodes().fz})
      CHECK(std::int64_t(v->size()) == n);
    CHECK(std::int64_t(b.nodes().fixed.size()) == n);
    for (const auto& s : b.surfaces()) {
      INFO("surface " << s.name);
      CHECK((s.vertices_per_face == 3 || s.vertices_per_face == 4));
      CHECK(s.faces.size() % std::size_t(s.vertices_per_face) == 0);
      CHECK(std::all_of(s.faces.begin(), s.faces.end(), [n](auto i) { return i >= 0 && i < n; }));
    }
    for (auto i : b.adhesive_nodes())
      CHECK((i >= 0 && i < n));
  }
}

TEST_CASE("body contract: rigid motions give no internal force and keep the energy") {
  for (const auto& name : bodies()) {
    INFO("body " << name);
    auto sys = contract::build_body(name);
    ElasticBody& b = body_of(*sys);
    if (b.rigid()) {
      // No internal energy; advance() puts every node back on the rigid surface.
      CHECK(b.elastic_energy() == 0.0);
      const NodeSet built = b.nodes();
      free_and_deform(b);
      CHECK(rigidity_error(built, b.nodes()) > 1e-3);
      b.nodes().clear_forces();
      b.advance(StepInfo{0, 1.0, 1});
      CHECK(rigidity_error(built, b.nodes()) <= 1e-12);
      continue;
    }
    std::fill(b.nodes().fixed.begin(), b.nodes().fixed.end(), 0);
    reload(b);
    const RigidMotion rm;
    // The force scale: a deformed copy of the same body.
    auto dsys = contract::build_body(name);
    ElasticBody& d = body_of(*dsys);
    free_and_deform(d);
    const Forces fd = internal_forces(d);
    const double scale = fd.max_abs(), ud = d.elastic_energy();
    REQUIRE(scale > 0);
    REQUIRE(ud > 0);
    // Undeformed, then rigidly moved: stress-free.
    for (int moved = 0; moved < 2; ++moved) {
      INFO((moved ? "rigidly moved" : "as built"));
      CHECK(std::abs(b.elastic_energy()) <= 1e-12 * ud);
      CHECK(internal_forces(b).max_abs() <= 1e-9 * scale);
      rm.apply(b);
    }
    // Deformed, then rigidly moved: the same energy, the forces rotated with it.
    rm.apply(d);
    CHECK(d.elastic_energy() == Approx(ud).epsilon(1e-10));
    const Forces fm = internal_forces(d);
    double worst = 0;
    for (std::size_t i = 0; i < fd.x.size(); ++i) {
      const double f[3] = {fd.x[i], fd.y[i], fd.z[i]}, g[3] = {fm.x[i], fm.y[i], fm.z[i]};
      for (int a = 0; a < 3; ++a)
        worst = std::max(
            worst, std::abs(g[a] - (rm.r[a][0] * f[0] + rm.r[a][1] * f[1] + rm.r[a][2] * f[2])));
    }
    CHECK(worst <= 1e-9 * scale);
  }
}

TEST_CASE("body contract: internal force = -dU/dx, and it has no net force or torque") {
  for (const auto& name : bodies()) {
    INFO("body " << name);
    auto sys = contract::build_body(name);
    ElasticBody& b = body_of(*sys);
    if (b.rigid()) {
      // Newton's laws for the whole body: the impulse of the node forces over one step.
      NodeSet& n = b.nodes();
      const RigidInertia in0 = b.rigid_inertia();
      double V0[3], W0[3], res = 0;
      rigid_fit(b, V0, W0, res);
      CHECK(res <= 1e-12);
      CHECK(b.kinetic_energy() > 0); // the suite's instance moves
      double I0[3][3] = {{in0.inertia[0], in0.inertia[3], in0.inertia[4]},
                         {in0.inertia[3], in0.inertia[1], in0.inertia[5]},
                         {in0.inertia[4], in0.inertia[5], in0.inertia[2]}};
      double ke = 0.5 * in0.mass * (V0[0] * V0[0] + V0[1] * V0[1] + V0[2] * V0[2]);
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          ke += 0.5 * W0[i] * I0[i][j] * W0[j];
      CHECK(b.kinetic_energy() == Approx(ke).epsilon(1e-10));
      double F[3] = {0, 0, 0}, T[3] = {0, 0, 0}, L0[3] = {0, 0, 0};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          L0[i] += I0[i][j] * W0[j];
      n.clear_forces();
      for (std::size_t i = 0; i < n.size(); ++i) {
        n.fx[i] = 1e-4 * double(i % 3) - 1e-4, n.fy[i] = 2e-5, n.fz[i] = -3e-5 * double(i % 2);
        const double r[3] = {n.x[i] - in0.centre[0], n.y[i] - in0.centre[1],
                             n.z[i] - in0.centre[2]};
        F[0] += n.fx[i], F[1] += n.fy[i], F[2] += n.fz[i];
        T[0] += r[1] * n.fz[i] - r[2] * n.fy[i];
        T[1] += r[2] * n.fx[i] - r[0] * n.fz[i];
        T[2] += r[0] * n.fy[i] - r[1] * n.fx[i];
      }
      const double h = 0.5;
      b.advance(StepInfo{0, h, 1});
      double V1[3], W1[3];
      rigid_fit(b, V1, W1, res);
      CHECK(res <= 1e-12);
      const RigidInertia in1 = b.rigid_inertia();
      CHECK(in1.mass == in0.mass);
      const double I1[3][3] = {{in1.inertia[0], in1.inertia[3], in1.inertia[4]},
                               {in1.inertia[3], in1.inertia[1], in1.inertia[5]},
                               {in1.inertia[4], in1.inertia[5], in1.inertia[2]}};
      for (int a = 0; a < 3; ++a) {
        double L1 = 0;
        for (int j = 0; j < 3; ++j)
          L1 += I1[a][j] * W1[j];
        if (b.motion() == BodyMotion::free) {
          CHECK(in0.mass * (V1[a] - V0[a]) == Approx(h * F[a]).epsilon(1e-9).margin(1e-15));
          CHECK(L1 - L0[a] == Approx(h * T[a]).epsilon(1e-8).margin(1e-14));
        }
      }
      if (b.motion() != BodyMotion::free) {
        // The same step without the forces: the same motion.
        auto other = contract::build_body(name);
        ElasticBody& o = body_of(*other);
        o.nodes().clear_forces();
        o.advance(StepInfo{0, h, 1});
        CHECK(contract::same_bits(o.nodes().vx, b.nodes().vx, "vx with and without forces"));
        CHECK(contract::same_bits(o.nodes().x, b.nodes().x, "x with and without forces"));
      }
      continue;
    }
    free_and_deform(b);
    const Forces f = internal_forces(b);
    const double scale = f.max_abs();
    REQUIRE(scale > 0);
    // Newton's third law: sum F = 0 and sum x cross F = 0 (about the centroid).
    const NodeSet& n = b.nodes();
    double c[3] = {0, 0, 0}, net[3] = {0, 0, 0}, torque[3] = {0, 0, 0};
    for (std::size_t i = 0; i < n.size(); ++i)
      c[0] += n.x[i] / double(n.size()), c[1] += n.y[i] / double(n.size()),
          c[2] += n.z[i] / double(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) {
      const double r[3] = {n.x[i] - c[0], n.y[i] - c[1], n.z[i] - c[2]};
      net[0] += f.x[i], net[1] += f.y[i], net[2] += f.z[i];
      torque[0] += r[1] * f.z[i] - r[2] * f.y[i];
      torque[1] += r[2] * f.x[i] - r[0] * f.z[i];
      torque[2] += r[0] * f.y[i] - r[1] * f.x[i];
    }
    for (int a = 0; a < 3; ++a) {
      CHECK(std::abs(net[a]) <= 1e-9 * scale);
      CHECK(std::abs(torque[a]) <= 1e-9 * scale);
    }
    if (b.elastic_energy() == 0.0) {
      WARN(name << " reports no elastic energy: force = -dU/dx not checked");
      continue;
    }
    const double h = 1e-5;
    NodeSet& nm = b.nodes();
    for (std::size_t i = 0; i < nm.size(); ++i)
      for (int d = 0; d < 3; ++d) {
        std::vector<double>& x = d == 0 ? nm.x : d == 1 ? nm.y : nm.z;
        const double x0 = x[i];
        x[i] = x0 + h;
        reload(b);
        const double ep = b.elastic_energy();
        x[i] = x0 - h;
        reload(b);
        const double em = b.elastic_energy();
        x[i] = x0;
        reload(b);
        const double an = d == 0 ? f.x[i] : d == 1 ? f.y[i] : f.z[i];
        INFO("node " << i << " axis " << d);
        CHECK(an == Approx(-(ep - em) / (2 * h)).margin(1e-6 * scale));
      }
  }
}

TEST_CASE("body contract: the stability guard refuses a time step, and what it accepts is stable") {
  for (const auto& name : bodies()) {
    INFO("body " << name);
    auto sys = contract::build_body(name);
    ElasticBody& b = body_of(*sys);
    CHECK_NOTHROW(b.check_stability(1.0)); // the suite's small instance runs at dt = 1
    if (b.rigid()) {
      // No springs: no time step to refuse (the coupling's guard judges its rigid motion);
      // large steps keep the body rigid and finite.
      CHECK_NOTHROW(b.check_stability(1e6));
      const NodeSet built = b.nodes();
      for (std::int64_t t = 0; t < 300; ++t) {
        b.nodes().clear_forces();
        b.advance(StepInfo{t, 10.0, 1});
      }
      CHECK(b.find_non_finite() == -1);
      CHECK(rigidity_error(built, b.nodes()) <= 1e-9);
      continue;
    }
    double ok = 1.0, refused = 0;
    for (double dt = 2.0; dt < 1e12 && refused == 0; dt *= 2) {
      try {
        b.check_stability(dt);
        ok = dt;
      } catch (const ConfigError& e) {
        refused = dt;
        CHECK_FALSE(e.key_path().empty()); // names the parameter to change
      }
    }
    REQUIRE(refused > 0);
    for (int it = 0; it < 40; ++it) { // the boundary between accepted and refused
      const double mid = 0.5 * (ok + refused);
      try {
        b.check_stability(mid);
        ok = mid;
      } catch (const ConfigError&) {
        refused = mid;
      }
    }
    INFO("largest accepted dt " << ok);
    free_and_deform(b, /*keep_fixed=*/true); // the body the guard was asked about
    const double e0 = total_energy(b);
    REQUIRE(e0 > 0);
    double emax = e0;
    for (std::int64_t t = 0; t < 300; ++t) {
      b.nodes().clear_forces();
      b.advance(StepInfo{t, ok, 1});
      emax = std::max(emax, total_energy(b));
    }
    CHECK(b.find_non_finite() == -1);
    CHECK(emax <= 1.5 * e0);
  }
}

TEST_CASE("body contract: save_state/load_state continue the body bit for bit") {
  constexpr std::int64_t checkpoint = 37, end = 80;
  for (const auto& name : bodies()) {
    INFO("body " << name);
    auto sa = contract::build_body(name), sb = contract::build_body(name);
    ElasticBody &ref = body_of(*sa), &restored = body_of(*sb);
    free_and_deform(ref);
    // Steps with a steady external force, set after clearing as the scheduler and the
    // coupling do.
    auto step = [](ElasticBody& b, std::int64_t t) {
      NodeSet& n = b.nodes();
      n.clear_forces();
      for (std::size_t i = 0; i < n.size(); ++i)
        n.fx[i] = 1e-5 * double(i % 3), n.fz[i] = -2e-5;
      b.advance(StepInfo{t, 1.0, 1});
    };
    for (std::int64_t t = 0; t < checkpoint; ++t)
      step(ref, t);
    StateWriter w;
    ref.save_state(w);
    for (std::int64_t t = 0; t < 5; ++t) // the restored body ran differently before the load
      step(restored, t);
    StateReader r(w.bytes(), name);
    restored.load_state(r);
    CHECK(r.at_end());
    for (std::int64_t t = checkpoint; t < end; ++t) {
      step(ref, t);
      step(restored, t);
    }
    const NodeSet &n1 = ref.nodes(), &n2 = restored.nodes();
    using Field = std::vector<double> NodeSet::*;
    for (Field f : {&NodeSet::x, &NodeSet::y, &NodeSet::z, &NodeSet::vx, &NodeSet::vy, &NodeSet::vz,
                    &NodeSet::fx, &NodeSet::fy, &NodeSet::fz})
      CHECK(contract::same_bits(n1.*f, n2.*f, "node field"));
    CHECK(n1.fixed == n2.fixed);
    CHECK(contract::same_bits({ref.elastic_energy(), ref.kinetic_energy()},
                              {restored.elastic_energy(), restored.kinetic_energy()}, "energies"));
    Observables o1, o2;
    ref.observe(o1);
    restored.observe(o2);
    CHECK(o1.names() == o2.names());
    CHECK(contract::same_bits(o1.values(), o2.values(), "observables"));
    auto sc = contract::build_body(name);
    StateReader bad(std::string_view(w.bytes()).substr(0, w.bytes().size() - 3), name);
    CHECK_THROWS_AS(body_of(*sc).load_state(bad), CheckpointError);
  }
}

TEST_CASE("body contract: invalid nodes found, observables, report, memory") {
  for (const auto& name : bodies()) {
    INFO("body " << name);
    auto sys = contract::build_body(name);
    ElasticBody& b = body_of(*sys);
    CHECK(b.find_non_finite() == -1);
    Observables obs;
    b.observe(obs);
    CHECK_FALSE(obs.names().empty());
    CHECK(obs.names().size() == obs.units().size());
    for (double v : obs.values())
      CHECK(std::isfinite(v));
    GroupReport rep;
    CHECK_NOTHROW(b.report(rep, Units::paper()));
    CHECK(b.memory_bytes() > 0);
    const auto& info = contract::suite().registry.body(name);
    CHECK(info.memory_estimate(ParamSet::from(info.schema, {})) > 0);
    const std::size_t last = b.nodes().size() - 1;
    b.nodes().vy[last] = std::nan("");
    CHECK(b.find_non_finite() == std::int64_t(last));
  }
}
