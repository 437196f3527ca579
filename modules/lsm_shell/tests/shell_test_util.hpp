// Helpers shared by the lsm_shell tests: sparse stiffness assembly, a Lanczos eigen-solver with
// full re-orthogonalisation, zero-crossing frequency estimation, triangular-patch builder.
#pragma once

#include <capsim/body/lsm_shell.hpp>

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace capsim::test {

/// K = sum_springs k n n^T (e_i - e_j)(e_i - e_j)^T at the rest state (3N x 3N, node-major).
inline Eigen::SparseMatrix<double> stiffness(const body::SpringNetwork& net, const NodeSet& n) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(net.spring_count() * 36);
  for (std::size_t s = 0; s < net.spring_count(); ++s) {
    const auto i = std::size_t(net.spring_a(s)), j = std::size_t(net.spring_b(s));
    Eigen::Vector3d d(n.x[i] - n.x[j], n.y[i] - n.y[j], n.z[i] - n.z[j]);
    d.normalize();
    const Eigen::Matrix3d b = net.stiffness(s) * d * d.transpose();
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) {
        const auto I = Eigen::Index(3 * i + std::size_t(a)),
                   J = Eigen::Index(3 * j + std::size_t(c));
        const auto Ic = Eigen::Index(3 * i + std::size_t(c)),
                   Ja = Eigen::Index(3 * j + std::size_t(a));
        t.emplace_back(I, Ic, b(a, c));
        t.emplace_back(Ja, J, b(a, c));
        t.emplace_back(I, J, -b(a, c));
        t.emplace_back(Ja, Ic, -b(a, c));
      }
  }
  Eigen::SparseMatrix<double> K(Eigen::Index(3 * n.size()), Eigen::Index(3 * n.size()));
  K.setFromTriplets(t.begin(), t.end());
  return K;
}

struct RitzPairs {
  Eigen::VectorXd values;  ///< ascending
  Eigen::MatrixXd vectors; ///< columns, unit norm
};

/// Lanczos with full re-orthogonalisation from `start`: the Krylov space stays in the
/// symmetry sector of `start`; with enough steps it spans that sector exactly.
inline RitzPairs lanczos(const Eigen::SparseMatrix<double>& K, Eigen::VectorXd start, int m) {
  const Eigen::Index n = K.rows();
  Eigen::MatrixXd Q(n, m);
  std::vector<double> alpha, beta;
  start.normalize();
  Q.col(0) = start;
  int k = 0;
  for (; k < m; ++k) {
    Eigen::VectorXd w = K * Q.col(k);
    alpha.push_back(Q.col(k).dot(w));
    for (int pass = 0; pass < 2; ++pass)
      w -= Q.leftCols(k + 1) * (Q.leftCols(k + 1).transpose() * w);
    const double b = w.norm();
    if (k + 1 == m || b < 1e-10 * std::abs(alpha.back())) {
      ++k;
      break;
    }
    beta.push_back(b);
    Q.col(k + 1) = w / b;
  }
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(k, k);
  for (int i = 0; i < k; ++i) {
    T(i, i) = alpha[std::size_t(i)];
    if (i + 1 < k) T(i, i + 1) = T(i + 1, i) = beta[std::size_t(i)];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(T);
  return {es.eigenvalues(), Q.leftCols(k) * es.eigenvectors()};
}

/// The breathing mode of a shell at rest: the Ritz pair (Lanczos from the uniform radial field,
/// 160 steps) with the largest overlap with that field.
struct BreathingMode {
  double lambda = 0;  ///< eigenvalue of K [m/dt^2]
  double overlap = 0; ///< |<mode, uniform radial>|
  Eigen::VectorXd vector;
};
inline BreathingMode breathing_mode(const body::LsmShell& s) {
  const NodeSet& eq = s.nodes();
  const std::size_t N = eq.size();
  const Eigen::SparseMatrix<double> K = stiffness(s.network(), eq);
  Eigen::VectorXd ur(Eigen::Index(3 * N));
  for (std::size_t i = 0; i < N; ++i)
    ur.segment<3>(Eigen::Index(3 * i)) = Eigen::Vector3d(eq.x[i], eq.y[i], eq.z[i]).normalized();
  const RitzPairs rp = lanczos(K, ur, 160);
  BreathingMode b;
  for (Eigen::Index c = 0; c < rp.values.size(); ++c)
    if (const double o = std::abs(rp.vectors.col(c).dot(ur.normalized())); o > b.overlap) {
      b.overlap = o;
      b.lambda = rp.values[c];
      b.vector = rp.vectors.col(c);
    }
  return b;
}

/// Mean period of a signal from its first and last upward zero crossings (linear interpolation).
inline double period_from_crossings(const std::vector<double>& s, double dt) {
  std::vector<double> up;
  for (std::size_t i = 1; i < s.size(); ++i)
    if (s[i - 1] < 0 && s[i] >= 0) up.push_back(double(i - 1) + s[i - 1] / (s[i - 1] - s[i]));
  if (up.size() < 2) return 0;
  return (up.back() - up.front()) / double(up.size() - 1) * dt;
}

/// A flat triangular patch (spacing a) with rows along x; springs counted once per triangle
/// (k/2 per triangle edge: interior edges get k, boundary edges k/2), which makes a homogeneous
/// strain an exact equilibrium of the finite patch.
struct TriPatch {
  NodeSet nodes;
  body::SpringNetwork net;
  std::vector<std::int32_t> left, right; ///< zig-zag boundary nodes
  double height = 0;                     ///< (rows - 1) * a * sqrt(3)/2
};

inline TriPatch make_tri_patch(int cols, int rows, double a, double k) {
  TriPatch p;
  p.nodes.resize(std::size_t(cols * rows));
  const double h = a * std::sqrt(3.0) / 2.0;
  auto id = [cols](int i, int j) { return std::int32_t(j * cols + i); };
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      p.nodes.x[std::size_t(id(i, j))] = a * (i + 0.5 * (j % 2));
      p.nodes.y[std::size_t(id(i, j))] = h * j;
    }
  std::map<std::pair<std::int32_t, std::int32_t>, double> kk;
  auto tri = [&](std::int32_t u, std::int32_t v, std::int32_t w) {
    for (auto e : {std::minmax(u, v), std::minmax(v, w), std::minmax(w, u)})
      kk[e] += 0.5 * k;
  };
  for (int j = 0; j + 1 < rows; ++j)
    for (int i = 0; i + 1 < cols; ++i) {
      if (j % 2 == 0) {
        tri(id(i, j), id(i + 1, j), id(i, j + 1));
        tri(id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
      } else {
        tri(id(i, j), id(i + 1, j + 1), id(i, j + 1));
        tri(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      }
    }
  p.net.clear(p.nodes.size());
  for (const auto& [e, kv] : kk)
    p.net.add(e.first, e.second, a * 1.0, kv);
  p.net.finalize();
  for (int j = 0; j < rows; ++j) {
    p.left.push_back(id(0, j));
    p.right.push_back(id(cols - 1, j));
  }
  p.height = h * (rows - 1);
  return p;
}

/// Least-squares affine fit u = G X + b of the displacement over all nodes; returns G (3x3).
inline Eigen::Matrix3d displacement_gradient(const NodeSet& ref, const NodeSet& cur) {
  const std::size_t n = ref.size();
  Eigen::MatrixXd A(Eigen::Index(n), 4);
  Eigen::MatrixXd U(Eigen::Index(n), 3);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = Eigen::Index(i);
    A.row(r) << ref.x[i], ref.y[i], ref.z[i], 1.0;
    U.row(r) << cur.x[i] - ref.x[i], cur.y[i] - ref.y[i], cur.z[i] - ref.z[i];
  }
  // Columns with no spread (a flat patch: z = 0) are dropped from the fit.
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  std::vector<int> cols;
  for (int c = 0; c < 3; ++c)
    if ((A.col(c).array() - A.col(c).mean()).abs().maxCoeff() > 1e-12) cols.push_back(c);
  Eigen::MatrixXd B(Eigen::Index(n), Eigen::Index(cols.size() + 1));
  for (std::size_t q = 0; q < cols.size(); ++q)
    B.col(Eigen::Index(q)) = A.col(cols[q]);
  B.col(Eigen::Index(cols.size())).setOnes();
  const Eigen::MatrixXd X = B.colPivHouseholderQr().solve(U);
  for (std::size_t q = 0; q < cols.size(); ++q)
    for (int r = 0; r < 3; ++r)
      G(r, cols[q]) = X(Eigen::Index(q), r);
  return G;
}

} // namespace capsim::test
