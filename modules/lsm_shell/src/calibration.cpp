// lsm_shell calibration: mode loads, Newton relaxation of the spring network, the moduli fit.
// The relations are in capsim/body/lsm_shell_calibration.hpp.
#include <capsim/body/lsm_shell_calibration.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/core/scene.hpp>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

namespace capsim::body {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Normalised zonal harmonic Y_l0 = sqrt((2l+1)/(4 pi)) P_l(c), c = cos(theta).
double zonal(int l, double c) {
  double p0 = 1, p1 = c;
  if (l == 0) p1 = 1;
  for (int n = 2; n <= l; ++n) {
    const double p2 = ((2 * n - 1) * c * p1 - (n - 1) * p0) / n;
    p0 = p1;
    p1 = p2;
  }
  return std::sqrt((2 * l + 1) / (4 * kPi)) * p1;
}

/// S_l of the thin-shell model (membrane part minimised over the tangential displacement,
/// Koiter bending of the normal displacement), l >= 0.
double model_stiffness(int l, double K, double G, double kb, double R) {
  const double lam = double(l) * double(l + 1);
  const double nu = (K - G) / (K + G);
  const double membrane = l == 0 ? 4 * K : 4 * K * G * (lam - 2) / (lam * K + (lam - 2) * G);
  return membrane + kb * (lam - 2) * (lam - 1 - nu) / (R * R);
}

/// The static problem of one shell: reference state, pins, the Hessian's sparsity pattern.
class Relaxation {
public:
  Relaxation(const LsmShell& shell) : net_(shell.network()), n_(shell.nodes().size()) {
    const NodeSet& nd = shell.nodes();
    X_.resize(Eigen::Index(3 * n_));
    for (std::size_t i = 0; i < n_; ++i) {
      X_[Eigen::Index(3 * i)] = nd.x[i];
      X_[Eigen::Index(3 * i + 1)] = nd.y[i];
      X_[Eigen::Index(3 * i + 2)] = nd.z[i];
    }
    D_.resize(net_.spring_count());
    c_.resize(net_.spring_count());
    for (std::size_t s = 0; s < net_.spring_count(); ++s) {
      D_[s] = X_.segment<3>(Eigen::Index(3 * std::size_t(net_.spring_a(s)))) -
              X_.segment<3>(Eigen::Index(3 * std::size_t(net_.spring_b(s))));
      c_[s] = D_[s].squaredNorm() - net_.rest(s) * net_.rest(s);
    }
    choose_pins();
  }

  struct Result {
    Eigen::VectorXd u;
    double residual = 0, reaction = 0;
    int iterations = 0;
  };

  /// Static equilibrium under the dead load f (3N, node-major).
  Result solve(const Eigen::VectorXd& f, const CalibrationSettings& s, int degree) {
    const Eigen::Index N = Eigen::Index(3 * n_);
    double fmax = 0, fsum = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      fmax = std::max(fmax, f.segment<3>(Eigen::Index(3 * i)).norm());
      fsum += f.segment<3>(Eigen::Index(3 * i)).norm();
    }
    Eigen::VectorXd u = Eigen::VectorXd::Zero(N);
    Result out;
    double previous = 0;
    for (int it = 0;; ++it) {
      Eigen::VectorXd r = f;
      add_spring_forces(u, r);
      double reaction = 0;
      for (const Eigen::Index d : pins_) {
        reaction = std::max(reaction, std::abs(r[d]));
        r[d] = 0;
      }
      double res = 0;
      for (std::size_t i = 0; i < n_; ++i)
        res = std::max(res, r.segment<3>(Eigen::Index(3 * i)).norm());
      out.residual = res / fmax;
      out.reaction = reaction / fsum;
      out.iterations = it;
      if (!std::isfinite(out.residual))
        throw NumericalInstability(0, "calibration", "lsm_shell", fmt::format("l = {}", degree),
                                   out.residual, "the relaxation's residual force is not finite");
      if (out.residual <= s.force_tolerance) break;
      if (it >= s.max_newton)
        throw NumericalInstability(
            0, "calibration", "lsm_shell", fmt::format("l = {}, Newton iteration {}", degree, it),
            out.residual,
            fmt::format("static relaxation did not reach the force tolerance {:g} (residual "
                        "{:.3g} of the largest load); raise the tolerance (round-off) or lower the "
                        "amplitude (a strongly nonlinear response)",
                        s.force_tolerance, out.residual));
      // Modified Newton: the Hessian of the rest state (or of the last refactorisation) as
      // long as it contracts the residual tenfold per iteration (it does by about the strain,
      // 1e-4); else the exact Hessian at x.
      if (!factorized_ || (it > 0 && out.residual > 0.1 * previous)) factorize(u, degree);
      previous = out.residual;
      u += ldlt_.solve(r);
    }
    out.u = u;
    return out;
  }

  const Eigen::VectorXd& reference() const { return X_; }

private:
  /// Six pinned degrees of freedom that remove the rigid motions: all of node a, the two
  /// components of node b across the line ab, and the component of node c that the rotation
  /// about ab moves most. a, b, c are far apart (a sphere: a pole, its antipode, the equator).
  void choose_pins() {
    auto pos = [this](std::size_t i) {
      return Eigen::Vector3d(X_.segment<3>(Eigen::Index(3 * i)));
    };
    const std::size_t a = 0;
    std::size_t b = 0, c = 0;
    double best = -1;
    for (std::size_t i = 0; i < n_; ++i)
      if (const double d = (pos(i) - pos(a)).norm(); d > best) best = d, b = i;
    const Eigen::Vector3d axis = (pos(b) - pos(a)).normalized();
    best = -1;
    for (std::size_t i = 0; i < n_; ++i) {
      const Eigen::Vector3d d = pos(i) - pos(a);
      if (const double p = (d - d.dot(axis) * axis).norm(); p > best) best = p, c = i;
    }
    Eigen::Index along = 0;
    axis.cwiseAbs().maxCoeff(&along);
    const Eigen::Vector3d moved = axis.cross(pos(c) - pos(a));
    Eigen::Index cm = 0;
    moved.cwiseAbs().maxCoeff(&cm);
    const auto A = Eigen::Index(3 * a), B = Eigen::Index(3 * b), C = Eigen::Index(3 * c);
    pins_ = {A, A + 1, A + 2, C + cm};
    for (Eigen::Index q = 0; q < 3; ++q)
      if (q != along) pins_.push_back(B + q);
    pinned_.assign(3 * n_, 0);
    for (const Eigen::Index d : pins_)
      pinned_[std::size_t(d)] = 1;
  }

  /// Adds the spring forces at the displacement u to f. In displacement form, to keep the
  /// round-off of the small stretches small: r - l0 = (2 D.du + du.du + (D.D - l0^2))/(r + l0)
  /// with D the rest-state vector of the spring and du the difference of its ends' u.
  void add_spring_forces(const Eigen::VectorXd& u, Eigen::VectorXd& f) const {
    for (std::size_t s = 0; s < net_.spring_count(); ++s) {
      const auto ia = Eigen::Index(3 * std::size_t(net_.spring_a(s)));
      const auto ib = Eigen::Index(3 * std::size_t(net_.spring_b(s)));
      const Eigen::Vector3d du = u.segment<3>(ia) - u.segment<3>(ib);
      const Eigen::Vector3d d = D_[s] + du;
      const double r = d.norm(), l0 = net_.rest(s);
      const double stretch = (2 * D_[s].dot(du) + du.dot(du) + c_[s]) / (r + l0);
      const Eigen::Vector3d fs = (-net_.stiffness(s) * stretch / r) * d;
      f.segment<3>(ia) += fs;
      f.segment<3>(ib) -= fs;
    }
  }

  /// The exact Hessian of the spring energy at u, k [n n^T + (1 - l0/r)(1 - n n^T)] per spring,
  /// with the pinned rows and columns replaced by the identity.
  void factorize(const Eigen::VectorXd& u, int degree) {
    const Eigen::Index N = X_.size();
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(net_.spring_count() * 36 + pins_.size());
    auto add = [&](Eigen::Index i, Eigen::Index j, double v) {
      if (!pinned_[std::size_t(i)] && !pinned_[std::size_t(j)]) t.emplace_back(i, j, v);
    };
    for (std::size_t s = 0; s < net_.spring_count(); ++s) {
      const auto ia = Eigen::Index(3 * std::size_t(net_.spring_a(s)));
      const auto ib = Eigen::Index(3 * std::size_t(net_.spring_b(s)));
      const Eigen::Vector3d d = D_[s] + u.segment<3>(ia) - u.segment<3>(ib);
      const double r = d.norm();
      const Eigen::Vector3d e = d / r;
      const double kk = net_.stiffness(s), g = 1.0 - net_.rest(s) / r;
      const Eigen::Matrix3d h =
          kk * (e * e.transpose() + g * (Eigen::Matrix3d::Identity() - e * e.transpose()));
      for (Eigen::Index p = 0; p < 3; ++p)
        for (Eigen::Index q = 0; q < 3; ++q) {
          add(ia + p, ia + q, h(p, q));
          add(ib + p, ib + q, h(p, q));
          add(ia + p, ib + q, -h(p, q));
          add(ib + p, ia + q, -h(p, q));
        }
    }
    for (const Eigen::Index d : pins_)
      t.emplace_back(d, d, 1.0);
    Eigen::SparseMatrix<double> H(N, N);
    H.setFromTriplets(t.begin(), t.end());
    if (!analysed_) {
      ldlt_.analyzePattern(H);
      analysed_ = true;
    }
    ldlt_.factorize(H);
    factorized_ = true;
    if (ldlt_.info() != Eigen::Success)
      throw NumericalInstability(0, "calibration", "lsm_shell", fmt::format("l = {}", degree), 0,
                                 "the stiffness matrix of the pinned shell is singular (the "
                                 "network has a mechanism)");
  }

  const SpringNetwork& net_;
  std::size_t n_;
  Eigen::VectorXd X_;
  std::vector<Eigen::Vector3d> D_; ///< rest-state spring vectors X_a - X_b
  std::vector<double> c_;          ///< D.D - l0^2 (round-off of the stored rest length)
  std::vector<Eigen::Index> pins_;
  std::vector<char> pinned_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  bool analysed_ = false, factorized_ = false;
};

/// Solves S_0, S_2, S_4 for (K_s, G_s, k_b) by Newton's method in three unknowns.
std::array<double, 3> fit_moduli(double S0, double S2, double S4, double R) {
  // Start: no bending; K from l = 0, G from l = 2 (1/M_2 = 3/(8G) + 1/(4K)).
  double K = S0 / 4;
  double G = 3.0 / (8.0 * (1.0 / S2 - 1.0 / (4 * K)));
  if (!(G > 0)) G = S2 / 2;
  Eigen::Vector3d v(K, G, 0.0);
  auto residual = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3d((model_stiffness(0, p[0], p[1], p[2], R) - S0) / S0,
                           (model_stiffness(2, p[0], p[1], p[2], R) - S2) / S2,
                           (model_stiffness(4, p[0], p[1], p[2], R) - S4) / S4);
  };
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector3d r = residual(v);
    if (r.cwiseAbs().maxCoeff() < 1e-14) break;
    Eigen::Matrix3d J;
    const Eigen::Vector3d scale(v[0], v[1], std::max(std::abs(v[2]), v[1] * R * R * 1e-3));
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector3d p = v;
      const double h = 1e-7 * scale[c];
      p[c] += h;
      J.col(c) = (residual(p) - r) / h;
    }
    v -= J.fullPivLu().solve(r);
  }
  const Eigen::Vector3d r = residual(v);
  if (!(r.cwiseAbs().maxCoeff() < 1e-9) || !(v[0] > 0) || !(v[1] > 0))
    throw NumericalInstability(0, "calibration", "lsm_shell", "moduli fit", r.norm(),
                               fmt::format("the mode stiffnesses S_0 = {:.6g}, S_2 = {:.6g}, S_4 "
                                           "= {:.6g} fit no positive K_s, G_s of the thin-shell "
                                           "model",
                                           S0, S2, S4));
  return {v[0], v[1], v[2]};
}

} // namespace

ShellModuli calibrate_shell(const ShellParams& p, const CalibrationSettings& s) {
  if (!(s.amplitude > 0) || !(s.amplitude < 0.1))
    throw ConfigError("calibration.amplitude", fmt::format("{}", s.amplitude), "(0, 0.1)", "1",
                      "the load's strain scale must be small and positive");
  if (!(s.force_tolerance > 0) || !(s.force_tolerance < 1))
    throw ConfigError("calibration.force_tolerance", fmt::format("{}", s.force_tolerance), "(0, 1)",
                      "1", "relative to the largest load force");
  const auto t0 = std::chrono::steady_clock::now();
  const LsmShell shell("calibration", p);
  const std::size_t per = shell.nodes_per_layer();
  const std::size_t L = std::size_t(p.layers);
  const std::size_t N = per * L;

  ShellModuli m;
  m.settings = s;
  m.layers = p.layers;
  m.nodes_per_layer = per;
  m.springs = shell.network().spring_count();
  m.k = p.k;
  m.radius = p.radius;
  m.mid_radius = p.radius - 0.5 * double(L - 1) * p.layer_spacing;
  m.thickness = double(L - 1) * p.layer_spacing;
  m.l_cap = shell.mean_spring_length();

  // Directions and solid-angle shares of the nodes (one layer: all layers share them).
  const NodeSet& nd = shell.nodes();
  std::vector<Eigen::Vector3d> e(per);
  for (std::size_t i = 0; i < per; ++i)
    e[i] = Eigen::Vector3d(nd.x[i] - p.center[0], nd.y[i] - p.center[1], nd.z[i] - p.center[2])
               .normalized();
  std::vector<double> w(per, 0.0);
  const std::vector<std::int32_t>& faces = shell.surfaces()[0].faces; // outer layer: 0 .. per-1
  double total = 0;
  for (std::size_t f = 0; f + 2 < faces.size(); f += 3) {
    const auto a = std::size_t(faces[f]), b = std::size_t(faces[f + 1]),
               c = std::size_t(faces[f + 2]);
    const double area = 0.5 * (e[b] - e[a]).cross(e[c] - e[a]).norm();
    w[a] += area / 3;
    w[b] += area / 3;
    w[c] += area / 3;
    total += area;
  }
  for (double& v : w)
    v *= 4 * kPi / total;

  // Initial guesses for the load size: a membrane of L layers' in-plane moduli.
  m.K_layer = std::sqrt(3.0) * p.k / 2;
  m.G_layer = std::sqrt(3.0) * p.k / 4;
  const double Kg = double(L) * m.K_layer, Gg = double(L) * m.G_layer;

  Relaxation relax(shell);
  // Normal loads l = 0, 2, 3, 4, and the l = 2 torsion (index 4): the tangential load
  // r x grad Y_20 / sqrt(lambda), which twists the two hemispheres against each other.
  for (int mode = 0; mode < 5; ++mode) {
    const bool torsion = mode == 4;
    const int l = torsion ? 2 : (mode == 0 ? 0 : mode + 1);
    const double lam = double(l) * double(l + 1);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(Eigen::Index(3 * N));
    Eigen::Vector3d net = Eigen::Vector3d::Zero();
    for (std::size_t lay = 0; lay < L; ++lay)
      for (std::size_t i = 0; i < per; ++i) {
        // e x grad Y_20 = -Y_20'(cos theta) (z x e), Y_20' = 3 sqrt(5/(4 pi)) cos theta.
        const Eigen::Vector3d dir =
            torsion ? Eigen::Vector3d(-3 * std::sqrt(5 / (4 * kPi)) * e[i].z() / std::sqrt(lam) *
                                      Eigen::Vector3d::UnitZ().cross(e[i]))
                    : Eigen::Vector3d(zonal(l, e[i].z()) * e[i]);
        const Eigen::Vector3d fi = w[i] / double(L) * dir;
        g.segment<3>(Eigen::Index(3 * (lay * per + i))) = fi;
        net += fi;
      }
    for (std::size_t lay = 0; lay < L; ++lay)
      for (std::size_t i = 0; i < per; ++i)
        g.segment<3>(Eigen::Index(3 * (lay * per + i))) -= w[i] / (4 * kPi * double(L)) * net;
    const double guess = torsion ? 4 * Gg : model_stiffness(l, Kg, Gg, 0.0, m.mid_radius);
    ModeMeasurement mm;
    mm.degree = l;
    mm.torsion = torsion;
    for (int a = 0; a < 2; ++a) {
      const double P = double(a + 1) * s.amplitude * m.mid_radius * guess;
      const Relaxation::Result r = relax.solve(P * g, s, l);
      const double q = g.dot(r.u);
      mm.load[std::size_t(a)] = P;
      mm.response[std::size_t(a)] = q;
      mm.stiffness[std::size_t(a)] = P / q;
      mm.residual = std::max(mm.residual, r.residual);
      mm.reaction = std::max(mm.reaction, r.reaction);
      mm.newton_iterations = std::max(mm.newton_iterations, r.iterations);
    }
    mm.nonlinearity = std::abs(mm.stiffness[1] - mm.stiffness[0]) / std::abs(mm.stiffness[0]);
    // S(P) = S_lin + c P + O(P^2): the two loads extrapolate to the linear response.
    mm.linear = 2 * mm.stiffness[0] - mm.stiffness[1];
    m.modes.push_back(mm);
  }

  const auto S = [&m](int l) {
    for (const auto& mm : m.modes)
      if (mm.degree == l && !mm.torsion) return mm.linear;
    return 0.0;
  };
  const std::array<double, 3> fit = fit_moduli(S(0), S(2), S(4), m.mid_radius);
  m.K_s = fit[0];
  m.G_s = fit[1];
  m.k_b = fit[2];
  m.nu_s = (m.K_s - m.G_s) / (m.K_s + m.G_s);
  m.E_s_h = 2 * m.G_s * (1 + m.nu_s);
  for (auto& mm : m.modes)
    mm.model =
        mm.torsion ? 4 * m.G_s : model_stiffness(mm.degree, m.K_s, m.G_s, m.k_b, m.mid_radius);
  m.G_torsion = m.modes.back().linear / 4;
  for (const auto& mm : m.modes)
    if (mm.degree == 3 || mm.torsion)
      m.model_misfit = std::max(m.model_misfit, std::abs(mm.model / mm.linear - 1));
  const double h = m.thickness;
  if (h > 0) {
    m.E = m.E_s_h / h;
    m.k_b_thin = m.E * h * h * h / (12 * (1 - m.nu_s * m.nu_s));
  }
  m.E_cap = shell.young_modulus();
  m.K_cap = m.E_cap * h / (2 * (1 - 0.25));
  m.G_cap = m.E_cap * h / (2 * (1 + 0.25));
  m.k_b_cap = m.E_cap * h * h * h / (12 * (1 - 0.0625));
  m.l2_over_layer_membrane = S(2) / model_stiffness(2, Kg, Gg, 0.0, m.mid_radius);
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return m;
}

ShellParams scene_shell_params(const Scene& scene, const Registry& registry,
                               const std::string& name) {
  const ModuleSpec* pick = nullptr;
  std::string shells, all;
  for (const auto& b : scene.bodies) {
    all += (all.empty() ? "" : ", ") + b.name + " (" + b.model + ")";
    if (!name.empty() && b.name == name) pick = &b;
    if (b.model == "lsm_shell") {
      shells += (shells.empty() ? "" : ", ") + b.name;
      if (name.empty() && !pick)
        pick = &b;
      else if (name.empty())
        throw ConfigError("bodies", shells, "one lsm_shell body, or --body NAME", "",
                          "the scene has several lsm_shell bodies; name the one to calibrate "
                          "with --body");
    }
  }
  if (!pick) {
    if (!name.empty())
      throw ConfigError("--body", "'" + name + "'",
                        all.empty() ? "a body of the scene" : "one of: " + all, "",
                        "no body of that name in the scene");
    throw ConfigError("bodies", all.empty() ? "(none)" : all, "a body with model: lsm_shell", "",
                      "the scene has no lsm_shell body to calibrate (bodies[].model)");
  }
  if (pick->model != "lsm_shell")
    throw ConfigError(pick->key_path + ".model", pick->model, "lsm_shell", "",
                      "body '" + pick->name +
                          "' is not a shell; calibrate shell measures "
                          "lsm_shell bodies");
  // Built through the registry's factory, as a run builds it.
  BuildContext ctx;
  ctx.name = pick->name;
  ctx.key_path = pick->key_path;
  const std::unique_ptr<ElasticBody> body =
      registry.body(pick->model, pick->key_path + ".model").create(pick->params, ctx);
  const auto* shell = dynamic_cast<const LsmShell*>(body.get());
  if (!shell)
    throw ConfigError(pick->key_path + ".model", pick->model, "lsm_shell", "",
                      "the registered lsm_shell factory built another body type");
  return shell->params();
}

} // namespace capsim::body
