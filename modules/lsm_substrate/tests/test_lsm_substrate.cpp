// Tests of lsm_substrate. Reference: shared/guide/validation.md sec. 3 (simple cubic lattice:
// C11 = (k1 + 2 k2)/a, C12 = C44 = k2/a; k1 = k2 = k -> E = 5k/(2a), nu = 1/4), paper sec. 2.3.
#include <capsim/body/lsm_substrate.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <Eigen/Dense>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

using namespace capsim;
using body::LsmSubstrate;
using body::SubstrateParams;

namespace {

SubstrateParams block(int nx, int ny, int nz, double k, bool fix_bottom) {
  SubstrateParams p;
  p.nx = nx;
  p.ny = ny;
  p.nz = nz;
  p.k = k;
  p.origin = {0, 0, 0};
  p.fix_bottom = fix_bottom;
  return p;
}

std::vector<double> forces(const LsmSubstrate& s, int threads = 1) {
  const std::size_t N = s.nodes().size();
  std::vector<double> f(3 * N);
  s.internal_forces(s.nodes().x.data(), s.nodes().y.data(), s.nodes().z.data(), f.data(),
                    f.data() + N, f.data() + 2 * N, threads);
  return f;
}

void perturb(LsmSubstrate& s, double amp, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amp, amp);
  NodeSet& n = s.nodes();
  for (std::size_t i = 0; i < n.size(); ++i) {
    n.x[i] += u(rng);
    n.y[i] += u(rng);
    n.z[i] += u(rng);
  }
}

struct Moduli {
  double E = 0, nu_a = 0, nu_b = 0;
  int steps = 0;
};

/// Uniaxial stress sigma along `axis` on a free block: nodal loads on the two end faces are
/// sigma times the node's share of the face area (a^2 * c_b * c_c / 4 with c = adjacent-cell
/// counts), the block relaxes under damped RK4, and the strains come from a least-squares
/// affine fit of the displacements.
Moduli stretch(const SubstrateParams& p, int axis, double sigma) {
  LsmSubstrate s("block", p);
  NodeSet& n = s.nodes();
  const NodeSet ref = n;
  const int dims[3] = {p.nx, p.ny, p.nz};
  for (int k = 0; k < p.nz; ++k)
    for (int j = 0; j < p.ny; ++j)
      for (int i = 0; i < p.nx; ++i) {
        const int idx[3] = {i, j, k};
        if (idx[axis] != 0 && idx[axis] != dims[axis] - 1) continue;
        double area = p.spacing * p.spacing;
        for (int b = 0; b < 3; ++b)
          if (b != axis) area *= 0.5 * double((idx[b] > 0) + (idx[b] < dims[b] - 1));
        const double f = (idx[axis] == 0 ? -1.0 : 1.0) * sigma * area;
        (axis == 0 ? n.fx : axis == 1 ? n.fy : n.fz)[s.index(i, j, k)] = f;
      }
  solid::Settings st = p.integrator;
  st.damping = 0.15;
  s.set_integrator(st);
  Moduli m;
  double vmax = 1;
  for (; m.steps < 100000 && vmax > 1e-13; ++m.steps) {
    s.advance(StepInfo{m.steps, 1.0, 1});
    vmax = 0;
    for (std::size_t i = 0; i < n.size(); ++i)
      vmax = std::max({vmax, std::abs(n.vx[i]), std::abs(n.vy[i]), std::abs(n.vz[i])});
  }
  Eigen::MatrixXd A(Eigen::Index(n.size()), 4), U(Eigen::Index(n.size()), 3);
  for (std::size_t i = 0; i < n.size(); ++i) {
    A.row(Eigen::Index(i)) << ref.x[i], ref.y[i], ref.z[i], 1.0;
    U.row(Eigen::Index(i)) << n.x[i] - ref.x[i], n.y[i] - ref.y[i], n.z[i] - ref.z[i];
  }
  const Eigen::MatrixXd G = A.colPivHouseholderQr().solve(U); // G(c, r) = d u_r / d X_c
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;
  m.E = sigma / G(axis, axis);
  m.nu_a = -G(b, b) / G(axis, axis);
  m.nu_b = -G(c, c) / G(axis, axis);
  return m;
}

} // namespace

TEST_CASE("paper substrate: lattice, bonds, surfaces, fixed layer", "[lsm_substrate]") {
  SubstrateParams p; // 72 x 42 x 9, origin shifted by -dx/2
  LsmSubstrate s("substrate", p);
  const std::size_t N = 72 * 42 * 9;
  REQUIRE(s.nodes().size() == N);
  CHECK(s.nodes().x[0] == -0.5);
  CHECK(s.nodes().z[s.index(0, 0, 8)] == 7.5);
  // Nearest: 71*42*9 + 72*41*9 + 72*42*8; diagonals: 2 per face of each orientation.
  const std::size_t nearest = 71 * 42 * 9 + 72 * 41 * 9 + 72 * 42 * 8;
  const std::size_t diagonal = 2 * (71 * 41 * 9 + 71 * 42 * 8 + 72 * 41 * 8);
  CHECK(s.bond_count() == nearest + diagonal);
  std::size_t fixed = 0;
  for (auto f : s.nodes().fixed)
    fixed += f;
  CHECK(fixed == 72 * 42);
  REQUIRE(s.surfaces().size() == 1);
  const Surface& top = s.surfaces()[0];
  CHECK(top.name == "top");
  CHECK(top.vertices_per_face == 4);
  CHECK(top.face_count() == 71 * 41);
  const NodeSet& n = s.nodes();
  for (std::size_t f = 0; f < top.face_count(); ++f) {
    const auto a = std::size_t(top.faces[4 * f]), b = std::size_t(top.faces[4 * f + 1]),
               c = std::size_t(top.faces[4 * f + 2]);
    const double nz = (n.x[b] - n.x[a]) * (n.y[c] - n.y[a]) - (n.y[b] - n.y[a]) * (n.x[c] - n.x[a]);
    REQUIRE(nz > 0);
    REQUIRE(n.z[a] == 7.5);
  }
  CHECK(s.adhesive_nodes().size() == 72 * 42);
  p.adhesive_all = true;
  CHECK(LsmSubstrate("s", p).adhesive_nodes().size() == N);
  std::printf("paper substrate: E_sub = %.4g, omega_max = %.4g (Gershgorin %.4g) 1/dt\n",
              s.young_modulus(), s.omega_max(), s.omega_bound());
}

TEST_CASE("spring constants: per-cell counting", "[lsm_substrate]") {
  const double k = 2.0;
  LsmSubstrate s("b", block(5, 4, 4, k, false));
  // Stencil 0 = (1,0,0) edge, 1 = (0,1,0) edge, 4 = (0,0,1) edge, 2 = (1,1,0) diagonal.
  CHECK(s.bond_stiffness(1, 1, 1, 0) == k);     // interior edge: 4 cells * k/4
  CHECK(s.bond_stiffness(1, 0, 1, 0) == k / 2); // edge on a face: 2 cells
  CHECK(s.bond_stiffness(1, 0, 0, 0) == k / 4); // edge on a block edge: 1 cell
  CHECK(s.bond_stiffness(1, 1, 1, 2) == k);     // interior diagonal: 2 cells * k/2
  CHECK(s.bond_stiffness(1, 1, 0, 2) == k / 2); // surface diagonal (bottom face)
  CHECK(s.bond_stiffness(1, 1, 3, 2) == k / 2); // surface diagonal (top face)
  CHECK(s.bond_stiffness(4, 1, 1, 0) == 0.0);   // would leave the block
  CHECK(s.bond_stiffness(0, 1, 1, 3) == 0.0);   // (-1,1,0) from i = 0
  SubstrateParams pp = block(5, 4, 4, k, false);
  pp.springs = body::SpringCounting::Paper;
  LsmSubstrate q("b", pp);
  CHECK(q.bond_stiffness(1, 0, 0, 0) == k);
  CHECK(q.bond_stiffness(1, 1, 0, 2) == k / 2);
  CHECK(q.bond_stiffness(1, 1, 1, 2) == k);
}

TEST_CASE("stencil force: zero at rest, -grad U, momentum, threads", "[lsm_substrate]") {
  LsmSubstrate s("b", block(7, 5, 4, 0.3, false));
  for (double v : forces(s))
    REQUIRE(std::abs(v) < 1e-15);
  CHECK(s.elastic_energy() == 0.0);
  perturb(s, 0.1, 3);
  const auto f = forces(s);
  const std::size_t N = s.nodes().size();
  double sum[3] = {0, 0, 0};
  for (std::size_t i = 0; i < N; ++i)
    for (int a = 0; a < 3; ++a)
      sum[a] += f[std::size_t(a) * N + i];
  for (double v : sum)
    CHECK(std::abs(v) < 1e-13);
  NodeSet& n = s.nodes();
  const double h = 1e-6;
  for (std::size_t i : {std::size_t(0), std::size_t(40), N - 1}) {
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
  CHECK(forces(s, 2) == f); // bitwise: the two-colour plane order is the serial order
}

TEST_CASE("uniaxial stretch: E = 5k/(2a) and nu = 1/4 within 1 %", "[lsm_substrate][validation]") {
  const double k = 0.25, a = 1.0, sigma = 1e-6;
  const double E_th = 2.5 * k / a;
  for (int axis : {0, 2}) {
    const Moduli m = stretch(block(11, 7, 6, k, false), axis, sigma);
    std::printf("per_cell, stretch along %c: E = %.6f vs 5k/(2a) = %.6f (%.2e rel), nu = %.6f, "
                "%.6f vs 0.25 (%d steps)\n",
                "xyz"[axis], m.E, E_th, m.E / E_th - 1, m.nu_a, m.nu_b, m.steps);
    CHECK(m.steps < 100000);
    CHECK(m.E == Approx(E_th).epsilon(0.01));
    CHECK(m.nu_a == Approx(0.25).epsilon(0.01));
    CHECK(m.nu_b == Approx(0.25).epsilon(0.01));
  }
  // The naive reading (nearest k, every diagonal k/2) is anisotropic: C11 = 2k, C12 = k/2 give
  // E = (C11 - C12)(C11 + 2 C12)/(C11 + C12) = 1.8 k/a, nu = 0.2. The paper's literal surface
  // convention (nearest k everywhere) is stiffer than 5k/(2a) on a finite block.
  SubstrateParams pp = block(11, 7, 6, k, false);
  pp.springs = body::SpringCounting::Paper;
  const Moduli mp = stretch(pp, 0, sigma);
  std::printf("paper surface springs, stretch along x: E = %.6f (%.3f of 5k/(2a)), nu = %.4f, "
              "%.4f\n",
              mp.E, mp.E / E_th, mp.nu_a, mp.nu_b);
  CHECK(mp.E > 1.01 * E_th);
}

TEST_CASE("stability: estimate vs dense spectrum, refusal, suggested sub-cycling",
          "[lsm_substrate][stability]") {
  {
    LsmSubstrate s("b", block(4, 3, 3, 1.0, true));
    const std::size_t N = s.nodes().size();
    // Dense stiffness by central differences of the force (exact for a linear network at rest
    // up to O(eps^2)), fixed nodes removed.
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(Eigen::Index(3 * N), Eigen::Index(3 * N));
    NodeSet& n = s.nodes();
    std::vector<double>* comp[3] = {&n.x, &n.y, &n.z};
    const double h = 1e-6;
    for (std::size_t i = 0; i < N; ++i)
      for (int a = 0; a < 3; ++a) {
        const double x0 = (*comp[a])[i];
        (*comp[a])[i] = x0 + h;
        const auto fp = forces(s);
        (*comp[a])[i] = x0 - h;
        const auto fm = forces(s);
        (*comp[a])[i] = x0;
        for (std::size_t j = 0; j < N; ++j)
          for (int b = 0; b < 3; ++b)
            K(Eigen::Index(3 * j + std::size_t(b)), Eigen::Index(3 * i + std::size_t(a))) =
                -(fp[std::size_t(b) * N + j] - fm[std::size_t(b) * N + j]) / (2 * h);
      }
    std::vector<Eigen::Index> free;
    for (std::size_t i = 0; i < N; ++i)
      if (!n.fixed[i])
        for (int a = 0; a < 3; ++a)
          free.push_back(Eigen::Index(3 * i + std::size_t(a)));
    Eigen::MatrixXd Kf(Eigen::Index(free.size()), Eigen::Index(free.size()));
    for (std::size_t r = 0; r < free.size(); ++r)
      for (std::size_t c = 0; c < free.size(); ++c)
        Kf(Eigen::Index(r), Eigen::Index(c)) = K(free[r], free[c]);
    Kf = 0.5 * (Kf + Kf.transpose()).eval();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Kf, Eigen::EigenvaluesOnly);
    const double omega_true = std::sqrt(es.eigenvalues().maxCoeff());
    std::printf("4x3x3 block (bottom fixed): omega_max dense %.6f, Lanczos %.6f, Gershgorin %.6f\n",
                omega_true, s.omega_max(), s.omega_bound());
    CHECK(s.omega_max() == Approx(omega_true).epsilon(0.01));
    CHECK(s.omega_bound() >= omega_true);
  }
  for (solid::Method m : {solid::Method::RK4, solid::Method::Verlet}) {
    SubstrateParams p = block(12, 8, 5, 1.5, true);
    p.integrator.method = m;
    LsmSubstrate s("substrate", p, "bodies[1]");
    int needed = 0;
    try {
      s.check_stability(1.0);
      FAIL("stiff substrate must be refused");
    } catch (const ConfigError& e) {
      CHECK(e.key_path() == "bodies[1].k");
      CHECK(std::string(e.what()).find("substeps >=") != std::string::npos);
      needed = s.stability(1.0).substeps_needed;
    }
    REQUIRE(needed > 1);
    solid::Settings st = p.integrator;
    st.substeps = needed;
    s.set_integrator(st);
    CHECK_NOTHROW(s.check_stability(1.0));
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-1e-3, 1e-3);
    for (std::size_t i = 0; i < s.nodes().size(); ++i)
      if (!s.nodes().fixed[i]) s.nodes().vz[i] = u(rng);
    double e_first = 0, e_last = 0;
    for (int i = 0; i < 2000; ++i) {
      s.advance(StepInfo{i, 1.0, 1});
      const double e = s.elastic_energy() + s.kinetic_energy();
      if (i < 500) e_first = std::max(e_first, e);
      if (i >= 1500) e_last = std::max(e_last, e);
    }
    CHECK(s.find_non_finite() == -1);
    CHECK(e_last < 1.1 * e_first);
    // Fixed nodes never move.
    for (int j = 0; j < p.ny; ++j)
      CHECK(s.nodes().z[s.index(3, j, 0)] == 0.0);
  }
}

TEST_CASE("registry: schema, parameters, memory estimate, report", "[lsm_substrate]") {
  Registry reg;
  modules::register_lsm_substrate(reg);
  const auto& info = reg.body("lsm_substrate");
  for (const char* key : {"nx", "ny", "nz", "spacing", "origin", "k", "springs", "mass",
                          "integrator", "substeps", "damping", "adhesive", "fix_bottom"})
    CHECK(info.schema.find(key) != nullptr);
  BuildContext ctx;
  ctx.name = "substrate";
  ctx.key_path = "bodies[1]";
  const ParamSet ps =
      ParamSet::from(info.schema, {{"k", 2e-6}, {"adhesive", std::string("all")}}, "bodies[1]");
  auto b = info.create(ps, ctx);
  CHECK(b->nodes().size() == 72 * 42 * 9);
  CHECK(b->adhesive_nodes().size() == 72 * 42 * 9);
  CHECK(b->memory_bytes() <= info.memory_estimate(ps));
  CHECK(b->memory_bytes() >= info.memory_estimate(ps) * 9 / 10);
  CHECK_NOTHROW(b->check_stability(1.0));
  GroupReport r;
  b->report(r, Units::paper());
  REQUIRE(r.find("substrate.E_sub") != nullptr);
  CHECK(r.find("substrate.E_sub")->value == Approx(5e-6));
  CHECK_THROWS_AS(ParamSet::from(info.schema, {{"nz", std::int64_t(1)}}, "bodies[1]"), ConfigError);
  CHECK_THROWS_AS(ParamSet::from(info.schema, {{"adhesive", std::string("bottom")}}, "bodies[1]"),
                  ConfigError);
}

namespace {

bool same_state(const NodeSet& a, const NodeSet& b) {
  const std::size_t bytes = a.size() * sizeof(double);
  for (auto m : {&NodeSet::x, &NodeSet::y, &NodeSet::z, &NodeSet::vx, &NodeSet::vy, &NodeSet::vz})
    if (a.size() != b.size() || std::memcmp((a.*m).data(), (b.*m).data(), bytes) != 0) return false;
  return true;
}

void push(NodeSet& n, double amp) {
  for (std::size_t i = 0; i < n.size(); ++i) {
    n.fx[i] = amp * std::sin(0.37 * double(i));
    n.fy[i] = amp * std::cos(0.11 * double(i));
    n.fz[i] = -amp * (1.0 + 0.5 * std::sin(0.05 * double(i)));
  }
}

} // namespace

TEST_CASE("advance: the fused RK4 step is bit-identical to rk4_step at 1 and 2 threads, verlet "
          "alongside",
          "[lsm_substrate][integrator]") {
  // 12 x 10 x 9 = 1080 nodes (above SpringBody::kMinTeamNodes, so 2 threads share the step);
  // odd nz: plane 0 and the top plane both go through the plane-pair hand-over.
  for (int nz : {9, 10}) {
    INFO("nz = " << nz);
    const SubstrateParams p = block(12, 10, nz, 5e-3, true);
    LsmSubstrate one("s", p), two("s", p), ref("s", p);
    REQUIRE(one.nodes().size() >= solid::SpringBody::kMinTeamNodes);
    for (LsmSubstrate* s : {&one, &two, &ref})
      perturb(*s, 0.05, 7);
    // The reference: the plain RK4 step with an overwriting force functor.
    solid::Workspace w;
    w.resize(ref.nodes().size());
    auto force = [&ref](const double* x, const double* y, const double* z, double* fx, double* fy,
                        double* fz) { ref.internal_forces(x, y, z, fx, fy, fz, 1); };
    // RK4, then Verlet (the workspace's force cache), then RK4 again (forces re-zeroed).
    const solid::Method plan[] = {solid::Method::RK4, solid::Method::Verlet, solid::Method::RK4};
    for (const solid::Method m : plan) {
      solid::Settings st = p.integrator;
      st.method = m;
      for (LsmSubstrate* s : {&one, &two, &ref})
        s->set_integrator(st);
      for (int t = 0; t < 20; ++t) {
        for (LsmSubstrate* s : {&one, &two, &ref})
          push(s->nodes(), 1e-4);
        one.advance({t, 1.0, 1});
        two.advance({t, 1.0, 2});
        solid::advance(ref.nodes(), w, 1.0, st, force);
      }
      CHECK(same_state(one.nodes(), ref.nodes()));
      CHECK(same_state(two.nodes(), ref.nodes()));
    }
    // The bodies moved (the comparison is not between untouched states).
    const LsmSubstrate rest("s", p);
    double moved = 0;
    for (std::size_t i = 0; i < rest.nodes().size(); ++i)
      moved = std::max(moved, std::abs(one.nodes().z[i] - rest.nodes().z[i]));
    CHECK(moved > 0.01);
  }
}
