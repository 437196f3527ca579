// The prescribed load (capsim/solid/applied_load.hpp) on lsm_shell: the node forces it adds
// sum to F and have the moment T about the centre of mass, for a randomly deformed shell; the
// shell in vacuum (no fluid) accelerates its centre of mass at F/M_total and gains angular
// momentum T t; the ramp and hold profile; the scene keys.
#include <capsim/body/lsm_shell.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/solid/applied_load.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace capsim;
using body::LsmShell;
using body::ShellParams;

namespace {

ShellParams shell(double k = 1e-3) {
  ShellParams p;
  p.center = {3.0, -2.0, 5.0};
  p.radius = 6.0;
  p.layers = 2;
  p.layer_spacing = 1.5;
  p.subdivisions = 2;
  p.k = k;
  return p;
}

struct Totals {
  double f[3] = {0, 0, 0}, t[3] = {0, 0, 0}, c[3] = {0, 0, 0};
};
/// Sum of the node forces and their moment about the centre of the nodes.
Totals totals(const NodeSet& n) {
  Totals r;
  const double N = double(n.size());
  for (std::size_t i = 0; i < n.size(); ++i)
    r.c[0] += n.x[i] / N, r.c[1] += n.y[i] / N, r.c[2] += n.z[i] / N;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double x = n.x[i] - r.c[0], y = n.y[i] - r.c[1], z = n.z[i] - r.c[2];
    r.f[0] += n.fx[i], r.f[1] += n.fy[i], r.f[2] += n.fz[i];
    r.t[0] += y * n.fz[i] - z * n.fy[i];
    r.t[1] += z * n.fx[i] - x * n.fz[i];
    r.t[2] += x * n.fy[i] - y * n.fx[i];
  }
  return r;
}

} // namespace

TEST_CASE("applied load: the node forces sum to F and have the moment T (random shell)",
          "[lsm_shell][load]") {
  LsmShell s("capsule", shell());
  NodeSet& n = s.nodes();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (std::size_t i = 0; i < n.size(); ++i)
    n.x[i] += u(rng), n.y[i] += u(rng), n.z[i] += u(rng);
  const Vec3 F{1.5e-3, -2.0e-3, 0.7e-3}, T{-4e-3, 1e-3, 2.5e-3};
  n.clear_forces();
  solid::distribute_load(n, F, T);
  const Totals t = totals(n);
  for (int a = 0; a < 3; ++a) {
    CHECK(t.f[a] == Approx(F[std::size_t(a)]).epsilon(1e-12));
    CHECK(t.t[a] == Approx(T[std::size_t(a)]).epsilon(1e-12));
  }
  // The torque part alone has no net force; the force part alone no moment.
  n.clear_forces();
  solid::distribute_load(n, {0, 0, 0}, T);
  const Totals tt = totals(n);
  n.clear_forces();
  solid::distribute_load(n, F, {0, 0, 0});
  const Totals tf = totals(n);
  for (int a = 0; a < 3; ++a) {
    CHECK(std::abs(tt.f[a]) < 1e-15);
    CHECK(std::abs(tf.t[a]) < 1e-14);
  }
  // Minimum norm: any other set with the same sum and moment is larger; adding a
  // self-equilibrated pair (equal and opposite along the line of two nodes) changes neither.
  n.clear_forces();
  solid::distribute_load(n, F, T);
  double norm0 = 0;
  for (std::size_t i = 0; i < n.size(); ++i)
    norm0 += n.fx[i] * n.fx[i] + n.fy[i] * n.fy[i] + n.fz[i] * n.fz[i];
  const double dx = n.x[1] - n.x[0], dy = n.y[1] - n.y[0], dz = n.z[1] - n.z[0];
  for (double e : {1e-5, -1e-5}) {
    double norm = 0;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const double sgn = i == 0 ? -e : (i == 1 ? e : 0.0);
      const double gx = n.fx[i] + sgn * dx, gy = n.fy[i] + sgn * dy, gz = n.fz[i] + sgn * dz;
      norm += gx * gx + gy * gy + gz * gz;
    }
    CHECK(norm > norm0);
  }
}

TEST_CASE("applied load: a shell in vacuum accelerates at F/M and spins up at T t",
          "[lsm_shell][load]") {
  ShellParams p = shell(1e-2);
  p.integrator.mass = 0.8;
  p.load.force = {2e-3, 0, -1e-3};
  p.load.torque = {0, 0, 0.05};
  LsmShell s("capsule", p);
  const double M = 0.8 * double(s.nodes().size());
  const int steps = 200;
  for (int t = 0; t < steps; ++t) {
    s.nodes().clear_forces();
    s.advance(StepInfo{t, 1.0, 1});
  }
  const NodeSet& n = s.nodes();
  double v[3] = {0, 0, 0}, c[3] = {0, 0, 0}, L[3] = {0, 0, 0};
  const double N = double(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    v[0] += n.vx[i] / N, v[1] += n.vy[i] / N, v[2] += n.vz[i] / N;
    c[0] += n.x[i] / N, c[1] += n.y[i] / N, c[2] += n.z[i] / N;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double x = n.x[i] - c[0], y = n.y[i] - c[1], z = n.z[i] - c[2];
    L[2] += 0.8 * (x * n.vy[i] - y * n.vx[i]);
    L[0] += 0.8 * (y * n.vz[i] - z * n.vy[i]);
  }
  // centre-of-mass velocity F t / M exactly (the springs sum to zero); its position
  // x0 + F t^2 / (2M) (RK4 integrates a constant force exactly)
  CHECK(v[0] == Approx(2e-3 * steps / M).epsilon(1e-9));
  CHECK(v[2] == Approx(-1e-3 * steps / M).epsilon(1e-9));
  CHECK(std::abs(v[1]) < 1e-15);
  CHECK(c[0] == Approx(3.0 + 2e-3 * steps * steps / (2 * M)).epsilon(1e-9));
  // angular momentum about the centre of mass T t (the springs exert no torque). The node
  // forces are set at the start of each step and held over it while the shell turns by
  // omega dt (here omega ~ 2e-3 / dt at the end), so their moment is T to O(omega dt) within
  // the step: measured 4.2e-6 relative after 200 steps.
  CHECK(L[2] == Approx(0.05 * steps).epsilon(2e-5));
  CHECK(std::abs(L[0]) < 1e-6 * 0.05 * steps);
}

TEST_CASE("applied load: start, linear ramp and hold", "[lsm_shell][load]") {
  solid::AppliedLoad l;
  l.force = {1, 0, 0};
  CHECK(l.active());
  CHECK(l.factor(0) == 1.0);
  CHECK(l.factor(123456) == 1.0);
  l.start = 10;
  l.ramp_steps = 4;
  l.hold_steps = 3;
  const double expected[] = {0, 0, 0.25, 0.5, 0.75, 1, 1, 1, 1, 0, 0};
  for (int k = 0; k < 11; ++k)
    CHECK(l.factor(8 + k) == expected[k]);
  solid::AppliedLoad none;
  CHECK_FALSE(none.active());
  // On the shell: the centre-of-mass momentum after a ramp of R steps then H held steps is
  // F (sum of the factors) = F ((R + 1)/2 + H).
  ShellParams p = shell();
  p.load.force = {0, 3e-3, 0};
  p.load.ramp_steps = 20;
  p.load.hold_steps = 0;
  LsmShell s("capsule", p);
  for (int t = 0; t < 30; ++t) {
    s.nodes().clear_forces();
    s.advance(StepInfo{t, 1.0, 1});
  }
  double P = 0;
  for (double vy : s.nodes().vy)
    P += vy; // node mass 1
  CHECK(P == Approx(3e-3 * ((20 + 1) / 2.0 + 10)).epsilon(1e-10));
}

TEST_CASE("applied load: scene keys of lsm_shell", "[lsm_shell][load]") {
  Registry reg;
  modules::register_lsm_shell(reg);
  const auto& info = reg.body("lsm_shell");
  for (const char* key :
       {"load_force", "load_torque", "load_start", "load_ramp_steps", "load_hold_steps"})
    CHECK(info.schema.find(key) != nullptr);
  const ParamSet ps = ParamSet::from(info.schema,
                                     {{"load_force", Vec3{1e-3, 0, 0}},
                                      {"load_torque", Vec3{0, 2e-3, 0}},
                                      {"load_ramp_steps", std::int64_t(100)},
                                      {"load_start", std::int64_t(5)}},
                                     "bodies[0]");
  const ShellParams sp = body::lsm_shell_params(ps);
  CHECK(sp.load.force[0] == 1e-3);
  CHECK(sp.load.torque[1] == 2e-3);
  CHECK(sp.load.ramp_steps == 100);
  CHECK(sp.load.start == 5);
  CHECK(sp.load.hold_steps == 0);
  CHECK_THROWS_AS(ParamSet::from(info.schema, {{"load_ramp_steps", std::int64_t(-1)}}, "b"),
                  ConfigError);
}
