// Tests of lsm_shell and of the shared integrator (capsim/solid/integrator.hpp).
// Reference values: shared/guide/validation.md sec. 3 (triangular network E_2D = 2k/sqrt(3),
// nu = 1/3; RK4 / Verlet stability limits 2.83 / 2 and orders 4 / 2; paper's shell counts).
#include "shell_test_util.hpp"

#include <capsim/body/lsm_shell.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

using namespace capsim;
using body::LsmShell;
using body::ShellParams;

namespace {

ShellParams small_shell(int subdivisions, double k) {
  ShellParams p;
  p.center = {0, 0, 0};
  p.subdivisions = subdivisions;
  p.k = k;
  p.radius = subdivisions >= 3 ? 12.5 : 6.0;
  p.layer_spacing = subdivisions >= 3 ? 1.5 : 1.5;
  return p;
}

void kick(LsmShell& s, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  NodeSet& n = s.nodes();
  for (std::size_t i = 0; i < n.size(); ++i) {
    n.vx[i] = u(rng);
    n.vy[i] = u(rng);
    n.vz[i] = u(rng);
  }
}

double total_energy(const LsmShell& s) {
  return s.elastic_energy() + s.kinetic_energy();
}

double max_position_difference(const NodeSet& a, const NodeSet& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max(
        {m, std::abs(a.x[i] - b.x[i]), std::abs(a.y[i] - b.y[i]), std::abs(a.z[i] - b.z[i])});
  return m;
}

} // namespace

TEST_CASE("paper shell has 642 nodes per layer and 14,724 springs", "[lsm_shell]") {
  const body::Icosphere ico = body::make_icosphere(3);
  CHECK(ico.vertices.size() == 642);
  CHECK(ico.edges.size() == 1920);
  CHECK(ico.faces.size() == 1280);
  LsmShell s("capsule", ShellParams{});
  CHECK(s.nodes_per_layer() == 642);
  CHECK(s.nodes().size() == 3 * 642);
  CHECK(s.network().spring_count() == 14724);
  CHECK(s.network().spring_count() == 3 * 1920 + 2 * (642 + 2 * 1920));
  CHECK(s.adhesive_nodes().size() == 642);
  // Paper: l_cap ~ 1.94 dx, E_cap = 5 k / (2 l_cap).
  std::printf("paper shell: l_cap = %.4f dx, E_cap = %.5g (k = %.3g), omega_max = %.4g "
              "(Gershgorin %.4g) 1/dt\n",
              s.mean_spring_length(), s.young_modulus(), s.params().k, s.omega_max(),
              s.omega_bound());
  CHECK(s.mean_spring_length() == Approx(1.94).margin(0.02));
  CHECK(s.young_modulus() == Approx(2.5e-4 / s.mean_spring_length()));
  // Rest state: no force, no energy.
  std::vector<double> f(3 * s.nodes().size());
  const std::size_t N = s.nodes().size();
  s.internal_forces(s.nodes().x.data(), s.nodes().y.data(), s.nodes().z.data(), f.data(),
                    f.data() + N, f.data() + 2 * N);
  for (double v : f)
    REQUIRE(std::abs(v) < 1e-15);
  CHECK(s.elastic_energy() == 0.0);
}

TEST_CASE("surfaces: outer normals point out, inner normals into the enclosed fluid",
          "[lsm_shell]") {
  ShellParams p;
  p.center = {3, -2, 5};
  LsmShell s("capsule", p);
  REQUIRE(s.surfaces().size() == 2);
  const NodeSet& n = s.nodes();
  for (const Surface& surf : s.surfaces()) {
    REQUIRE(surf.vertices_per_face == 3);
    REQUIRE(surf.face_count() == 1280);
    const double sign = surf.name == "outer" ? 1.0 : -1.0;
    CHECK((surf.name == "outer" || surf.name == "inner"));
    double rsum = 0;
    for (std::size_t f = 0; f < surf.face_count(); ++f) {
      const auto a = std::size_t(surf.faces[3 * f]), b = std::size_t(surf.faces[3 * f + 1]),
                 c = std::size_t(surf.faces[3 * f + 2]);
      const Eigen::Vector3d A(n.x[a], n.y[a], n.z[a]), B(n.x[b], n.y[b], n.z[b]),
          C(n.x[c], n.y[c], n.z[c]);
      const Eigen::Vector3d nn = (B - A).cross(C - A);
      const Eigen::Vector3d r = (A + B + C) / 3.0 - Eigen::Vector3d(3, -2, 5);
      REQUIRE(sign * nn.dot(r) > 0);
      rsum += r.norm();
    }
    const double expected = surf.name == "outer" ? 12.5 : 9.5;
    CHECK(rsum / double(surf.face_count()) == Approx(expected).epsilon(0.01));
  }
}

TEST_CASE("spring force is minus the energy gradient and conserves momentum", "[lsm_shell]") {
  LsmShell s("c", small_shell(1, 0.3));
  NodeSet& n = s.nodes();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (std::size_t i = 0; i < n.size(); ++i) {
    n.x[i] += u(rng);
    n.y[i] += u(rng);
    n.z[i] += u(rng);
  }
  const std::size_t N = n.size();
  std::vector<double> f(3 * N);
  s.internal_forces(n.x.data(), n.y.data(), n.z.data(), f.data(), f.data() + N, f.data() + 2 * N);
  double sum[3] = {0, 0, 0}, torque[3] = {0, 0, 0};
  for (std::size_t i = 0; i < N; ++i) {
    sum[0] += f[i];
    sum[1] += f[N + i];
    sum[2] += f[2 * N + i];
    torque[0] += n.y[i] * f[2 * N + i] - n.z[i] * f[N + i];
    torque[1] += n.z[i] * f[i] - n.x[i] * f[2 * N + i];
    torque[2] += n.x[i] * f[N + i] - n.y[i] * f[i];
  }
  for (int a = 0; a < 3; ++a) {
    CHECK(std::abs(sum[a]) < 1e-13);
    CHECK(std::abs(torque[a]) < 1e-12);
  }
  const double h = 1e-6;
  for (std::size_t i : {std::size_t(0), std::size_t(17), N - 1}) {
    std::vector<double>* comp[3] = {&n.x, &n.y, &n.z};
    for (int a = 0; a < 3; ++a) {
      const double x0 = (*comp[a])[i];
      (*comp[a])[i] = x0 + h;
      const double ep = s.elastic_energy();
      (*comp[a])[i] = x0 - h;
      const double em = s.elastic_energy();
      (*comp[a])[i] = x0;
      CHECK(f[std::size_t(a) * N + i] == Approx(-(ep - em) / (2 * h)).margin(1e-8));
    }
  }
}

TEST_CASE("triangular layer network: E_2D = 2k/sqrt(3), nu = 1/3", "[lsm_shell][validation]") {
  // Uniaxial stress sigma (force per length) on the zig-zag ends of a flat patch, lateral
  // edges free; static state by damped RK4 dynamics with the shared integrator.
  const double k = 1.0, a = 1.0, sigma = 1e-5;
  test::TriPatch p = test::make_tri_patch(25, 14, a, k);
  const NodeSet ref = p.nodes;
  const double h = a * std::sqrt(3.0) / 2.0;
  const std::size_t rows = p.left.size();
  for (std::size_t j = 0; j < rows; ++j) {
    const double w = (j == 0 || j + 1 == rows) ? 0.5 * h : h;
    p.nodes.fx[std::size_t(p.left[j])] = -sigma * w;
    p.nodes.fx[std::size_t(p.right[j])] = sigma * w;
  }
  solid::Settings s;
  s.method = solid::Method::RK4;
  s.damping = 0.08;
  s.substeps = 1;
  auto force = [&](const double* x, const double* y, const double* z, double* fx, double* fy,
                   double* fz) { p.net.forces(x, y, z, fx, fy, fz, 1); };
  solid::Workspace w;
  w.resize(p.nodes.size());
  double vmax = 1;
  int steps = 0;
  for (; steps < 100000 && vmax > 1e-12; ++steps) {
    solid::advance(p.nodes, w, 1.0, s, force);
    vmax = 0;
    for (std::size_t i = 0; i < p.nodes.size(); ++i)
      vmax = std::max({vmax, std::abs(p.nodes.vx[i]), std::abs(p.nodes.vy[i])});
  }
  const Eigen::Matrix3d G = test::displacement_gradient(ref, p.nodes);
  const double E2 = sigma / G(0, 0), nu = -G(1, 1) / G(0, 0);
  const double E2_theory = 2 * k / std::sqrt(3.0), nu_theory = 1.0 / 3.0;
  std::printf("triangular network (%zu nodes, %d relaxation steps): E_2D = %.6f vs 2k/sqrt(3) = "
              "%.6f (%.2e rel), nu = %.6f vs 1/3 (%.2e rel)\n",
              p.nodes.size(), steps, E2, E2_theory, E2 / E2_theory - 1, nu, nu / nu_theory - 1);
  CHECK(steps < 100000); // converged to a static state
  CHECK(E2 == Approx(E2_theory).epsilon(0.01));
  CHECK(nu == Approx(nu_theory).epsilon(0.01));
}

TEST_CASE("omega_max estimate matches the dense stiffness spectrum", "[lsm_shell][stability]") {
  for (int sub : {0, 1}) {
    LsmShell s("c", small_shell(sub, 0.01));
    const Eigen::MatrixXd K = Eigen::MatrixXd(test::stiffness(s.network(), s.nodes()));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K, Eigen::EigenvaluesOnly);
    const double omega_true = std::sqrt(es.eigenvalues().maxCoeff() / s.node_mass());
    std::printf("subdivisions %d: omega_max dense = %.6g, Lanczos = %.6g, Gershgorin = %.6g\n", sub,
                omega_true, s.omega_max(), s.omega_bound());
    CHECK(s.omega_max() == Approx(omega_true).epsilon(0.01));
    CHECK(s.omega_bound() >= omega_true);
  }
}

TEST_CASE("stability guard refuses a stiff shell and accepts the suggested sub-cycling",
          "[lsm_shell][stability]") {
  for (solid::Method m : {solid::Method::RK4, solid::Method::Verlet}) {
    ShellParams p = small_shell(2, 2.0); // omega_max ~ 9 1/dt
    p.integrator.method = m;
    LsmShell s("capsule", p, "bodies[0]");
    int needed = 0;
    try {
      s.check_stability(1.0);
      FAIL("a stiff shell must be refused");
    } catch (const ConfigError& e) {
      CHECK(e.key_path() == "bodies[0].k");
      const std::string what = e.what();
      CHECK(what.find("capsule") != std::string::npos);
      CHECK(what.find("substeps >=") != std::string::npos);
      CHECK(what.find("largest stable k") != std::string::npos);
      needed = s.stability(1.0).substeps_needed;
      std::printf("%s refused: %s\n", solid::to_string(m), what.c_str());
    }
    REQUIRE(needed > 1);
    // The largest stable k at substeps = 1 is accepted by the same guard.
    ShellParams pk = p;
    pk.k = s.stability(1.0).k_max * 0.999;
    CHECK_NOTHROW(LsmShell("capsule", pk, "bodies[0]").check_stability(1.0));
    // The suggested sub-cycling is accepted and runs stably: energy stays bounded.
    solid::Settings st = p.integrator;
    st.substeps = needed;
    s.set_integrator(st);
    CHECK_NOTHROW(s.check_stability(1.0));
    // (Verlet's energy error is O((omega h)^2) but bounded; a growing energy means instability.)
    kick(s, 1e-3, 3);
    double e_first = 0, e_last = 0;
    for (int i = 0; i < 2000; ++i) {
      s.advance(StepInfo{i, 1.0, 1});
      if (i < 500) e_first = std::max(e_first, total_energy(s));
      if (i >= 1500) e_last = std::max(e_last, total_energy(s));
    }
    CHECK(s.find_non_finite() == -1);
    CHECK(e_last < 1.1 * e_first);
    // And the guard is not vacuous: 5 % beyond the integrator's limit the run blows up.
    LsmShell u("capsule", p, "bodies[0]");
    const double h = 1.05 * solid::stability_limit(m) / u.omega_max();
    kick(u, 1e-3, 3);
    const double u0 = total_energy(u);
    for (int i = 0; i < 3000 && total_energy(u) < 1e6 * u0; ++i)
      u.advance(StepInfo{i, h, 1});
    CHECK(total_energy(u) > 1e3 * u0);
  }
}

TEST_CASE("observed order: RK4 4, velocity Verlet 2 (sub-cycling)", "[lsm_shell][convergence]") {
  // Free vibration of a small shell; error of the positions at t = 40 against RK4 with 256
  // sub-steps; the step is varied through `substeps` at a fluid step dt = 1.
  const double k = 0.05;
  auto run = [&](solid::Method m, int substeps) {
    ShellParams p = small_shell(1, k);
    p.integrator.method = m;
    p.integrator.substeps = substeps;
    auto s = std::make_unique<LsmShell>("c", p);
    kick(*s, 0.02, 11);
    for (int i = 0; i < 40; ++i)
      s->advance(StepInfo{i, 1.0, 1});
    return s;
  };
  const auto ref = run(solid::Method::RK4, 256);
  std::printf("omega_max*dt = %.3f\n", ref->omega_max());
  for (auto [m, expected] :
       {std::pair{solid::Method::RK4, 4.0}, std::pair{solid::Method::Verlet, 2.0}}) {
    std::vector<double> err;
    for (int n : {2, 4, 8, 16})
      err.push_back(max_position_difference(run(m, n)->nodes(), ref->nodes()));
    for (std::size_t i = 1; i < err.size(); ++i) {
      const double order = std::log2(err[i - 1] / err[i]);
      std::printf("%s: h = %.4g -> %.4g, error %.3e -> %.3e, order %.3f\n", solid::to_string(m),
                  1.0 / (1 << i), 1.0 / (2 << i), err[i - 1], err[i], order);
      if (i + 1 == err.size()) CHECK(order == Approx(expected).margin(0.15));
    }
  }
}

TEST_CASE("energy: Verlet bounded, RK4 slow drift", "[lsm_shell][convergence]") {
  for (solid::Method m : {solid::Method::Verlet, solid::Method::RK4}) {
    ShellParams p = small_shell(1, 0.004); // omega_max*dt ~ 0.2
    p.integrator.method = m;
    LsmShell s("c", p);
    kick(s, 0.01, 5);
    const double e0 = total_energy(s);
    const int steps = 20000;
    double dev_first = 0, dev_second = 0;
    for (int i = 0; i < steps; ++i) {
      s.advance(StepInfo{i, 1.0, 1});
      const double d = std::abs(total_energy(s) - e0) / e0;
      (i < steps / 2 ? dev_first : dev_second) =
          std::max(i < steps / 2 ? dev_first : dev_second, d);
    }
    const double drift = (total_energy(s) - e0) / e0;
    std::printf("%s, omega_max*dt = %.3f, %d steps: max |dE|/E first half %.3e, second half "
                "%.3e, final drift %.3e\n",
                solid::to_string(m), s.omega_max(), steps, dev_first, dev_second, drift);
    if (m == solid::Method::Verlet) {
      CHECK(dev_second < 1.5 * dev_first); // bounded, not growing
      CHECK(dev_first < 0.01);
    } else {
      CHECK(drift < 0);              // RK4 dissipates: |R(i omega h)| < 1
      CHECK(dev_second > dev_first); // ... and the drift accumulates
      CHECK(std::abs(drift) < 0.05);
    }
  }
}

TEST_CASE("observables: rigid translation and rotation are recovered", "[lsm_shell]") {
  LsmShell s("capsule", small_shell(2, 1e-3));
  NodeSet& n = s.nodes();
  const Eigen::Vector3d V(1e-3, -2e-3, 5e-4), W(1e-4, 2e-4, -3e-4);
  for (std::size_t i = 0; i < n.size(); ++i) {
    const Eigen::Vector3d r(n.x[i], n.y[i], n.z[i]);
    const Eigen::Vector3d v = V + W.cross(r);
    n.vx[i] = v[0];
    n.vy[i] = v[1];
    n.vz[i] = v[2];
  }
  Observables o;
  o.set_prefix("capsule.");
  s.observe(o);
  auto get = [&](const std::string& name) {
    for (std::size_t i = 0; i < o.names().size(); ++i)
      if (o.names()[i] == "capsule." + name) return o.values()[i];
    FAIL("missing observable " << name);
    return 0.0;
  };
  CHECK(get("vcom_x") == Approx(V[0]));
  CHECK(get("vcom_y") == Approx(V[1]));
  CHECK(get("omega_z") == Approx(W[2]));
  CHECK(get("omega_x") == Approx(W[0]));
  CHECK(get("r_mean") == Approx(6.0));
  CHECK(std::abs(get("com_x")) < 1e-12);
  CHECK(get("e_elastic") == 0.0);
}

TEST_CASE("internal damping leaves rigid motion alone and damps deformation", "[lsm_shell]") {
  // A spinning, translating shell: with internal damping it moves as without any damping
  // (plain damping would slow it); a breathing shell loses its energy.
  auto shell = [](double gamma, double gamma_int) {
    ShellParams p = small_shell(2, 1e-3);
    p.integrator.damping = gamma;
    p.integrator.internal_damping = gamma_int;
    return LsmShell("capsule", p);
  };
  auto observe = [](LsmShell& s, const std::string& name) {
    Observables o;
    o.set_prefix("capsule.");
    s.observe(o);
    for (std::size_t i = 0; i < o.names().size(); ++i)
      if (o.names()[i] == "capsule." + name) return o.values()[i];
    FAIL("missing observable " << name);
    return 0.0;
  };
  auto run = [](LsmShell& s, int steps) {
    for (int k = 0; k < steps; ++k) {
      s.nodes().clear_forces();
      s.advance(StepInfo{k, 1.0, 1});
    }
  };
  const Eigen::Vector3d V(1e-3, -2e-3, 5e-4), W(1e-4, 2e-4, -3e-4);
  auto spin = [&](LsmShell& s) {
    NodeSet& n = s.nodes();
    for (std::size_t i = 0; i < n.size(); ++i) {
      const Eigen::Vector3d v = V + W.cross(Eigen::Vector3d(n.x[i], n.y[i], n.z[i]));
      n.vx[i] = v[0];
      n.vy[i] = v[1];
      n.vz[i] = v[2];
    }
  };
  LsmShell free_shell = shell(0, 0), internal = shell(0, 0.05), plain = shell(0.05, 0);
  for (LsmShell* s : {&free_shell, &internal, &plain}) {
    spin(*s);
    run(*s, 200);
  }
  auto angular_momentum = [](const LsmShell& s) {
    const NodeSet& n = s.nodes();
    Eigen::Vector3d L = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n.size(); ++i)
      L +=
          Eigen::Vector3d(n.x[i], n.y[i], n.z[i]).cross(Eigen::Vector3d(n.vx[i], n.vy[i], n.vz[i]));
    return L;
  };
  // Momentum and angular momentum as without damping (the spin's small centrifugal
  // oscillation is a deformation: it is damped, so omega and the energy differ slightly).
  for (const char* q : {"vcom_x", "vcom_y", "vcom_z"})
    CHECK(observe(internal, q) == Approx(observe(free_shell, q)).epsilon(1e-10));
  const Eigen::Vector3d L0 = angular_momentum(free_shell), L1 = angular_momentum(internal);
  // (v_rigid is held over the step while the RK4 stages move: an O(dt) torque, 7e-6 here)
  CHECK((L1 - L0).norm() < 1e-4 * L0.norm());
  CHECK(observe(internal, "e_kinetic") == Approx(observe(free_shell, "e_kinetic")).epsilon(1e-3));
  CHECK(observe(plain, "e_kinetic") < 1e-3 * observe(free_shell, "e_kinetic"));

  // Breathing: radial velocity 1e-3 on every node (no rigid part).
  auto breathe = [](LsmShell& s) {
    NodeSet& n = s.nodes();
    for (std::size_t i = 0; i < n.size(); ++i) {
      const double r = std::hypot(n.x[i], n.y[i], n.z[i]);
      n.vx[i] = 1e-3 * n.x[i] / r;
      n.vy[i] = 1e-3 * n.y[i] / r;
      n.vz[i] = 1e-3 * n.z[i] / r;
    }
  };
  LsmShell b0 = shell(0, 0), b1 = shell(0, 0.01);
  double e0 = 0;
  for (LsmShell* s : {&b0, &b1}) {
    breathe(*s);
    e0 = observe(*s, "e_kinetic");
    run(*s, 1000);
  }
  const double left0 = observe(b0, "e_kinetic") + observe(b0, "e_elastic");
  const double left1 = observe(b1, "e_kinetic") + observe(b1, "e_elastic");
  CHECK(left0 == Approx(e0).epsilon(1e-3)); // undamped: RK4 keeps the energy
  CHECK(left1 < 1e-3 * e0);                 // 1000 steps at gamma_int/M = 0.01: ~e^-10
}

TEST_CASE("registry: schema, defaults, bad parameters and memory estimate", "[lsm_shell]") {
  Registry reg;
  modules::register_lsm_shell(reg);
  const auto& info = reg.body("lsm_shell");
  for (const char* key : {"center", "radius", "layers", "layer_spacing", "subdivisions", "k",
                          "mass", "integrator", "substeps", "damping"})
    CHECK(info.schema.find(key) != nullptr);
  BuildContext ctx;
  ctx.name = "capsule";
  ctx.key_path = "bodies[0]";
  const ParamSet ps = ParamSet::from(
      info.schema, {{"k", 0.9e-4}, {"integrator", std::string("verlet")}}, "bodies[0]");
  auto b = info.create(ps, ctx);
  CHECK(b->name() == "capsule");
  CHECK(b->model() == "lsm_shell");
  CHECK(b->nodes().size() == 1926);
  CHECK(b->memory_bytes() <= info.memory_estimate(ps));
  CHECK(b->memory_bytes() >= info.memory_estimate(ps) * 9 / 10);
  CHECK_NOTHROW(b->check_stability(1.0));
  GroupReport r;
  b->report(r, Units::paper());
  REQUIRE(r.find("capsule.E_cap") != nullptr);
  CHECK(r.find("capsule.E_cap")->value == Approx(2.5 * 0.9e-4 / 1.94).epsilon(0.01));
  CHECK(r.find("capsule.omega_max*dt") != nullptr);
  // Innermost layer at negative radius.
  const ParamSet bad =
      ParamSet::from(info.schema, {{"radius", 2.0}, {"layer_spacing", 1.5}}, "bodies[0]");
  try {
    info.create(bad, ctx);
    FAIL("expected ConfigError");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies[0].layer_spacing");
  }
  // A radius in metres is named as the radius, under the values' own section, also where the
  // caller passes no key path (the memory estimate).
  const ParamSet metres = ParamSet::from(info.schema, {{"radius", 1.0e-5}}, "bodies[0]");
  try {
    (void)info.memory_estimate(metres);
    FAIL("expected ConfigError");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies[0].radius");
    CHECK_THAT(e.what(), Catch::Contains("not metres"));
  }
  CHECK_THROWS_AS(ParamSet::from(info.schema, {{"k", -1.0}}, "bodies[0]"), ConfigError);
  CHECK_THROWS_AS(ParamSet::from(info.schema, {{"integrator", std::string("euler")}}, "bodies[0]"),
                  ConfigError);
}

TEST_CASE("advance with threads gives the same result as serial", "[lsm_shell]") {
  ShellParams p;
  p.k = 1e-3;
  LsmShell a("a", p), b("b", p);
  kick(a, 1e-3, 1);
  kick(b, 1e-3, 1);
  for (int i = 0; i < 20; ++i) {
    a.advance(StepInfo{i, 1.0, 1});
    b.advance(StepInfo{i, 1.0, 2});
  }
  CHECK(max_position_difference(a.nodes(), b.nodes()) == 0.0);
}

namespace {
struct Breathing {
  double omega_eigen = 0, omega_sim = 0, omega_thin = 0, overlap = 0, lowest_symmetric = 0;
  double E = 0, rho_s = 0, R_mid = 0;
};

/// Breathing mode of the paper's shell in vacuum: the Ritz pair of the network's stiffness
/// matrix (Lanczos in the icosahedrally symmetric sector, started from the uniform radial
/// field) with the largest radial overlap; then a free-vibration run started from that shape.
Breathing breathing(double k, solid::Method method, int periods) {
  ShellParams p;
  p.center = {0, 0, 0};
  p.k = k;
  p.integrator.method = method;
  LsmShell s("capsule", p);
  const NodeSet eq = s.nodes();
  const std::size_t N = eq.size();
  const Eigen::SparseMatrix<double> K = test::stiffness(s.network(), eq);
  Eigen::VectorXd ur(Eigen::Index(3 * N));
  for (std::size_t i = 0; i < N; ++i) {
    const Eigen::Vector3d r = Eigen::Vector3d(eq.x[i], eq.y[i], eq.z[i]).normalized();
    ur.segment<3>(Eigen::Index(3 * i)) = r;
  }
  const test::RitzPairs rp = test::lanczos(K, ur, 160);
  Breathing b;
  Eigen::Index best = 0;
  const Eigen::VectorXd urn = ur.normalized();
  b.lowest_symmetric = -1;
  for (Eigen::Index c = 0; c < rp.values.size(); ++c) {
    const Eigen::VectorXd v = rp.vectors.col(c);
    const double res = (K * v - rp.values[c] * v).norm() / std::max(1e-300, std::abs(rp.values[c]));
    // Symmetric sector: the 12 original icosahedron vertices (one orbit) move alike radially.
    double rmin = 1e300, rmax = -1e300;
    for (std::size_t i = 0; i < 12; ++i) {
      const double rr = v.segment<3>(Eigen::Index(3 * i)).dot(ur.segment<3>(Eigen::Index(3 * i)));
      rmin = std::min(rmin, rr);
      rmax = std::max(rmax, rr);
    }
    const bool symmetric = rmax - rmin < 1e-6 * std::max(1e-12, std::abs(v.maxCoeff()));
    if (res < 1e-6 && symmetric && rp.values[c] > 1e-12 * k && b.lowest_symmetric < 0)
      b.lowest_symmetric = std::sqrt(rp.values[c]);
    if (std::abs(v.dot(urn)) > b.overlap) {
      b.overlap = std::abs(v.dot(urn));
      best = c;
    }
  }
  b.omega_eigen = std::sqrt(rp.values[best] / s.node_mass());
  // Free vibration from the mode shape, amplitude 1e-3 dx.
  const Eigen::VectorXd mode = rp.vectors.col(best) / rp.vectors.col(best).cwiseAbs().maxCoeff();
  NodeSet& n = s.nodes();
  for (std::size_t i = 0; i < N; ++i) {
    n.x[i] += 1e-3 * mode[Eigen::Index(3 * i)];
    n.y[i] += 1e-3 * mode[Eigen::Index(3 * i + 1)];
    n.z[i] += 1e-3 * mode[Eigen::Index(3 * i + 2)];
  }
  const double period_guess = 2 * M_PI / b.omega_eigen;
  const int steps = int(periods * period_guess) + 2;
  std::vector<double> signal;
  signal.reserve(std::size_t(steps));
  for (int t = 0; t < steps; ++t) {
    double proj = 0;
    for (std::size_t i = 0; i < N; ++i)
      proj += (n.x[i] - eq.x[i]) * mode[Eigen::Index(3 * i)] +
              (n.y[i] - eq.y[i]) * mode[Eigen::Index(3 * i + 1)] +
              (n.z[i] - eq.z[i]) * mode[Eigen::Index(3 * i + 2)];
    signal.push_back(proj);
    s.advance(StepInfo{t, 1.0, 1});
  }
  // The signal starts at its maximum: shift by a quarter of the guess is unnecessary since
  // only upward crossings of the cosine are used.
  b.omega_sim = 2 * M_PI / test::period_from_crossings(signal, 1.0);
  // Thin-shell estimate: E = E_cap = 5k/(2 l_cap), nu = 1/4 (isotropic cubic LSM formula the
  // paper's E_cap comes from), R = mid-surface radius, rho_s = total mass / (4 pi R^2 h),
  // h = (layers - 1) * spacing = 3 dx (the paper's thickness).
  const double h = (p.layers - 1) * p.layer_spacing;
  b.R_mid = p.radius - 0.5 * h;
  b.E = s.young_modulus();
  b.rho_s = double(N) * s.node_mass() / (4 * M_PI * b.R_mid * b.R_mid * h);
  b.omega_thin = std::sqrt(2 * b.E / (b.rho_s * (1 - 0.25))) / b.R_mid;
  return b;
}
} // namespace

TEST_CASE("breathing mode in vacuum: simulation vs stiffness eigenmode vs thin shell",
          "[lsm_shell][validation]") {
  const double k = 1e-2;
  const auto t0 = std::chrono::steady_clock::now();
  const Breathing b = breathing(k, solid::Method::RK4, 4);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("breathing (k = %g, RK4, dt = 1): omega eigen = %.6g (radial overlap %.4f, lowest "
              "symmetric %.6g), simulated = %.6g (%.2e rel), thin shell = %.6g (ratio eigen/thin "
              "%.4f; E = %.4g, rho_s = %.4g, R_mid = %.3g), wall %.2f s\n",
              k, b.omega_eigen, b.overlap, b.lowest_symmetric, b.omega_sim,
              b.omega_sim / b.omega_eigen - 1, b.omega_thin, b.omega_eigen / b.omega_thin, b.E,
              b.rho_s, b.R_mid, wall);
  CHECK(b.overlap > 0.9);
  CHECK(b.omega_sim == Approx(b.omega_eigen).epsilon(0.005));
}

TEST_CASE("shell forces: blocked SIMD gather equals the scalar CSR sum bit for bit",
          "[lsm_shell][forces]") {
  // Every subdivision level (node counts that are and are not multiples of the block width),
  // 1 to 3 layers, deformed; the reference sums each node's CSR springs in order.
  for (int sub : {0, 1, 2}) {
    for (int layers : {1, 2, 3}) {
      INFO("subdivisions " << sub << ", layers " << layers);
      ShellParams p = small_shell(sub, 0.01);
      p.layers = layers;
      p.layer_spacing = 0.2;
      LsmShell s("c", p);
      NodeSet& n = s.nodes();
      std::mt19937 rng(3);
      std::uniform_real_distribution<double> u(-0.05, 0.05);
      for (std::size_t i = 0; i < n.size(); ++i) {
        n.x[i] += u(rng);
        n.y[i] += u(rng);
        n.z[i] += u(rng);
      }
      const body::SpringNetwork& net = s.network();
      const std::size_t N = n.size();
      std::vector<double> ref(3 * N, 0.0), got(3 * N, -1.0);
      std::vector<std::vector<std::size_t>> springs(N); // each node's springs in CSR order
      for (std::size_t q = 0; q < net.spring_count(); ++q) {
        springs[std::size_t(net.spring_a(q))].push_back(q);
        springs[std::size_t(net.spring_b(q))].push_back(q);
      }
      for (std::size_t i = 0; i < N; ++i) {
        double sx = 0, sy = 0, sz = 0;
        for (const std::size_t q : springs[i]) {
          const auto j = std::size_t(net.spring_a(q)) == i ? std::size_t(net.spring_b(q))
                                                           : std::size_t(net.spring_a(q));
          const double dx = n.x[i] - n.x[j], dy = n.y[i] - n.y[j], dz = n.z[i] - n.z[j];
          const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
          const double c = -net.stiffness(q) * (r - net.rest(q)) / r;
          sx += c * dx;
          sy += c * dy;
          sz += c * dz;
        }
        ref[i] = sx;
        ref[N + i] = sy;
        ref[2 * N + i] = sz;
      }
      for (int threads : {1, 2}) {
        s.internal_forces(n.x.data(), n.y.data(), n.z.data(), got.data(), got.data() + N,
                          got.data() + 2 * N, threads);
        std::size_t differ = 0;
        double err = 0;
        for (std::size_t i = 0; i < 3 * N; ++i) {
          differ += got[i] != ref[i];
          err = std::max(err, std::abs(got[i] - ref[i]));
        }
        INFO("threads " << threads << ": " << differ << " differ, max |diff| " << err);
        CHECK(differ == 0);
      }
    }
  }
}

TEST_CASE("advance: the fused RK4 step is bit-identical to rk4_step at 1 and 2 threads, verlet "
          "alongside",
          "[lsm_shell][integrator]") {
  // The paper's shell (1926 nodes: above SpringBody::kMinTeamNodes, so 2 threads share the
  // step), with internal damping (the rigid-motion term) and a load that deforms it.
  ShellParams p;
  p.integrator.internal_damping = 0.05;
  LsmShell one("c", p), two("c", p), ref("c", p);
  REQUIRE(one.nodes().size() >= solid::SpringBody::kMinTeamNodes);
  solid::Workspace w;
  w.resize(ref.nodes().size(), true);
  auto force = [&ref](const double* x, const double* y, const double* z, double* fx, double* fy,
                      double* fz) { ref.internal_forces(x, y, z, fx, fy, fz, 1); };
  auto same = [](const NodeSet& a, const NodeSet& b) {
    const std::size_t bytes = a.size() * sizeof(double);
    for (auto m : {&NodeSet::x, &NodeSet::y, &NodeSet::z, &NodeSet::vx, &NodeSet::vy, &NodeSet::vz})
      if (std::memcmp((a.*m).data(), (b.*m).data(), bytes) != 0) return false;
    return true;
  };
  const solid::Method plan[] = {solid::Method::RK4, solid::Method::Verlet, solid::Method::RK4};
  for (const solid::Method m : plan) {
    solid::Settings st = p.integrator;
    st.method = m;
    for (LsmShell* s : {&one, &two, &ref})
      s->set_integrator(st);
    for (int t = 0; t < 20; ++t) {
      for (LsmShell* s : {&one, &two, &ref}) {
        NodeSet& n = s->nodes();
        for (std::size_t i = 0; i < n.size(); ++i) {
          n.fx[i] = 1e-3 * std::sin(0.37 * double(i));
          n.fy[i] = 1e-3 * std::cos(0.11 * double(i));
          n.fz[i] = -1e-3 * n.z[i] / p.radius;
        }
      }
      one.advance({t, 1.0, 1});
      two.advance({t, 1.0, 2});
      solid::advance(ref.nodes(), w, 1.0, st, force);
    }
    CHECK(same(one.nodes(), ref.nodes()));
    CHECK(same(two.nodes(), ref.nodes()));
  }
  const LsmShell rest("c", p);
  double moved = 0;
  for (std::size_t i = 0; i < rest.nodes().size(); ++i)
    moved = std::max(moved, std::abs(one.nodes().x[i] - rest.nodes().x[i]));
  CHECK(moved > 1e-3);
}
