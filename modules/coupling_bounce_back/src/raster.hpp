// raster.hpp -- internal: watertight rasterisation of triangles onto the lattice line families
// of D3Q19.
//
// A line family is the set of lattice lines parallel to one lattice vector d (3 axes and 6 face
// diagonals: the 18 moving D3Q19 directions are the 9 families, both ways). A family is
// described by integer vectors (a, b, e) and (alpha, beta) with
//     u = a.p, v = b.p, s = e.p      and      p = U alpha + V beta + S d,
// so the lattice lines are the integer pairs (U, V) and the lattice points on a line are the
// integer S. A triangle projected to (u, v) is pierced by the lines inside its projection.
//
// Why watertight: a point of a closed surface mesh must be crossed exactly once by a line that
// passes through a shared edge or vertex, or the inside/outside classification breaks (the
// undeformed substrate puts nodes exactly on lattice lines). Each edge function is computed
// from the edge's two nodes in a canonical order (lower node index first) and negated for the
// triangle that runs the edge the other way, so the two triangles sharing an edge see the exact
// negatives of each other; exact zeros are resolved by a symbolic perturbation (Edelsbrunner &
// Muecke's simulation of simplicity) of every lattice point by the same delta = (eps, eps^2,
// eps^3), whose sign is again antisymmetric in the edge direction. Hence every line passes
// through exactly one of the triangles around an edge or vertex it hits, and since all 9
// families see the same perturbed points, they agree with each other and with the column
// classification. A cell centre exactly on a triangle counts as lying on the side of its plane
// that delta points to (tie_side), in every family alike.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#define CAPSIM_RASTER_AVX512 1
#endif

namespace capsim::coupling::detail {

struct Family {
  int a[3], b[3], e[3], alpha[3], beta[3], d[3];
};

// {a, b, e, alpha, beta, d}; (a x b).d > 0 for every family, so a triangle whose projection is
// counter-clockwise has its normal along +d (static_assert below).
inline constexpr Family kFamilies[9] = {
    // d = (1,0,0): u = y, v = z, s = x
    {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}},
    // d = (0,1,0): u = z, v = x, s = y
    {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}},
    // d = (0,0,1): u = x, v = y, s = z   (the classification columns)
    {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
    // d = (1,1,0): u = z, v = x - y, s = y  -> p = (V + S, S, U)
    {{0, 0, 1}, {1, -1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {1, 1, 0}},
    // d = (1,-1,0): u = z, v = -x - y, s = x -> p = (S, -V - S, U)
    {{0, 0, 1}, {-1, -1, 0}, {1, 0, 0}, {0, 0, 1}, {0, -1, 0}, {1, -1, 0}},
    // d = (1,0,1): u = y, v = z - x, s = z -> p = (S - V, U, S)
    {{0, 1, 0}, {-1, 0, 1}, {0, 0, 1}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 1}},
    // d = (1,0,-1): u = y, v = x + z, s = x -> p = (S, U, V - S)
    {{0, 1, 0}, {1, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, -1}},
    // d = (0,1,1): u = x, v = y - z, s = z -> p = (U, V + S, S)
    {{1, 0, 0}, {0, 1, -1}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 1, 1}},
    // d = (0,1,-1): u = x, v = -y - z, s = y -> p = (U, S, -V - S)
    {{1, 0, 0}, {0, -1, -1}, {0, 1, 0}, {1, 0, 0}, {0, 0, -1}, {0, 1, -1}},
};

constexpr int cross_dot(const Family& f) {
  const int cx = f.a[1] * f.b[2] - f.a[2] * f.b[1];
  const int cy = f.a[2] * f.b[0] - f.a[0] * f.b[2];
  const int cz = f.a[0] * f.b[1] - f.a[1] * f.b[0];
  return cx * f.d[0] + cy * f.d[1] + cz * f.d[2];
}
constexpr bool families_consistent() {
  for (const Family& f : kFamilies) {
    if (cross_dot(f) <= 0) return false;
    auto dot = [](const int* x, const int* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    if (dot(f.e, f.d) != 1 || dot(f.e, f.alpha) != 0 || dot(f.e, f.beta) != 0) return false;
    if (dot(f.a, f.alpha) != 1 || dot(f.a, f.beta) != 0 || dot(f.a, f.d) != 0) return false;
    if (dot(f.b, f.alpha) != 0 || dot(f.b, f.beta) != 1 || dot(f.b, f.d) != 0) return false;
  }
  return true;
}
static_assert(families_consistent(), "line families must be dual bases of the lattice");

/// a.p with the integer components folded at compile time (0 * x is not foldable under IEEE).
template <int A0, int A1, int A2>
[[gnu::always_inline]] inline double dot3(double x, double y, double z) {
  double r = 0.0;
  if constexpr (A0 == 1)
    r = x;
  else if constexpr (A0 == -1)
    r = -x;
  if constexpr (A1 == 1)
    r = (A0 == 0) ? y : r + y;
  else if constexpr (A1 == -1)
    r = (A0 == 0) ? -y : r - y;
  if constexpr (A2 == 1)
    r = (A0 == 0 && A1 == 0) ? z : r + z;
  else if constexpr (A2 == -1)
    r = (A0 == 0 && A1 == 0) ? -z : r - z;
  return r;
}

/// One triangle: node indices (for the canonical edge order) and positions.
struct Tri {
  std::int32_t id[3];
  double x[3], y[3], z[3];
};

/// Side of the plane of t on which a point lying exactly on it ends up after the perturbation
/// delta = (eps, eps^2, eps^3): sign(N . delta), N = (r1 - r0) x (r2 - r0). +1: the normal
/// (fluid) side.
inline int tie_side(const Tri& t) {
  const double ax = t.x[1] - t.x[0], ay = t.y[1] - t.y[0], az = t.z[1] - t.z[0];
  const double bx = t.x[2] - t.x[0], by = t.y[2] - t.y[0], bz = t.z[2] - t.z[0];
  const double n[3] = {ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx};
  for (double c : n)
    if (c != 0.0) return c > 0 ? 1 : -1;
  return 1;
}

/// Lowest lattice point at or beyond the crossing s on the larger-s side: points with S > s are
/// there, and S == s is there when the perturbed point lies on that side of the plane.
inline int first_above(double s, int side, const Tri& t) {
  const double c = std::ceil(s);
  if (c != s) return int(c);
  // tie: the point is on the normal side iff tie_side > 0; the normal points to larger s iff
  // side > 0.
  return (tie_side(t) > 0) == (side > 0) ? int(c) : int(c) + 1;
}

/// A line of family F piercing a triangle: the line (U, V), the crossing parameter s, the
/// barycentric weights of the crossing point and the side the normal points to along d
/// (+1: the fluid side is at larger s).
struct Hit {
  int U, V;
  double s;
  double l0, l1, l2;
  int side;
};

namespace raster_impl {
/// One edge in canonical order (lower node index first): its start (ua, va), its vector
/// (du, dv) and nm = ni = -1 when the triangle runs the edge the other way (its edge function
/// is negated).
struct Edge {
  double ua, va, du, dv;
  double nm;
  int ni;
};
// An exact zero of the edge function (the line passes through the edge) is resolved by the
// symbolic perturbation of every lattice point by delta = (eps, eps^2, eps^3): the line moves by
// (a.delta, b.delta) and E by du b.delta - dv a.delta, whose sign is that of the first non-zero
// coefficient of eps, eps^2, eps^3 (never all zero for a proper edge). The sign depends on the
// edge only (perturbed_sign, called only for the rare exact zeros).
[[gnu::always_inline]] inline Edge make_edge(const double* u, const double* v,
                                             const std::int32_t* id, int i, int j) {
  const bool neg = id[j] < id[i];
  const int A = neg ? j : i, B = neg ? i : j;
  Edge e;
  e.ua = u[A];
  e.va = v[A];
  e.du = u[B] - u[A];
  e.dv = v[B] - v[A];
  e.nm = neg ? -1.0 : 1.0;
  e.ni = neg ? -1 : 1;
  return e;
}
template <int A0, int A1, int A2, int B0, int B1, int B2>
[[gnu::noinline]] int perturbed_sign(const Edge& e) {
  double p = e.du * B0 - e.dv * A0;
  if (p == 0.0) p = e.du * B1 - e.dv * A1;
  if (p == 0.0) p = e.du * B2 - e.dv * A2;
  return p > 0 ? 1 : (p < 0 ? -1 : 0);
}
/// Edge function value (given du (V - va), the row's share) and its perturbed sign, both
/// negated for a triangle that runs the edge against the canonical order.
template <int A0, int A1, int A2, int B0, int B1, int B2>
[[gnu::always_inline]] inline double edge_value(const Edge& e, double row, double U, int& sign) {
  const double E = row - e.dv * (U - e.ua);
  int sg = (E > 0) - (E < 0);
  if (sg == 0) [[unlikely]]
    sg = perturbed_sign<A0, A1, A2, B0, B1, B2>(e);
  sign = sg * e.ni;
  return E * e.nm; // exact negation when nm = -1
}
} // namespace raster_impl

/// Calls hit(Hit) for every lattice line of family F that pierces triangle t, in the order
/// V ascending, then U ascending.
template <int F, class HitFn>
[[gnu::always_inline]] inline void rasterise(const Tri& t, HitFn&& hit) {
  constexpr Family f = kFamilies[F];
  double u[3], v[3], s[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = dot3<f.a[0], f.a[1], f.a[2]>(t.x[i], t.y[i], t.z[i]);
    v[i] = dot3<f.b[0], f.b[1], f.b[2]>(t.x[i], t.y[i], t.z[i]);
    s[i] = dot3<f.e[0], f.e[1], f.e[2]>(t.x[i], t.y[i], t.z[i]);
  }
  const double umin = std::min({u[0], u[1], u[2]});
  const double umax = std::max({u[0], u[1], u[2]});
  const double vmin = std::min({v[0], v[1], v[2]});
  const double vmax = std::max({v[0], v[1], v[2]});
  const int U0 = int(std::ceil(umin)), U1 = int(std::floor(umax));
  const int V0 = int(std::ceil(vmin)), V1 = int(std::floor(vmax));
  if (U0 > U1 || V0 > V1) return;
  using raster_impl::Edge;
  using raster_impl::make_edge;
#define CAPSIM_EV raster_impl::edge_value<f.a[0], f.a[1], f.a[2], f.b[0], f.b[1], f.b[2]>
#define CAPSIM_PS raster_impl::perturbed_sign<f.a[0], f.a[1], f.a[2], f.b[0], f.b[1], f.b[2]>
  // Edge k is opposite vertex k: (1,2), (2,0), (0,1).
  const Edge e0 = make_edge(u, v, t.id, 1, 2);
  const Edge e1 = make_edge(u, v, t.id, 2, 0);
  const Edge e2 = make_edge(u, v, t.id, 0, 1);
  const double ds1 = s[1] - s[0], ds2 = s[2] - s[0];
  // A vertex exactly on a lattice line: the edge functions of its two edges are exactly zero
  // there (the perturbation decides), but E evaluated from an edge's other end, its start in
  // the canonical order, keeps the rounding residue of du (V - va) - dv (U - ua) (a fused
  // multiply-add), and a line touching a convex surface at such a vertex would then cross it
  // once. Such triangles zero them.
  bool vertex_on_line = false;
  for (int i = 0; i < 3; ++i)
    vertex_on_line |= u[i] == std::floor(u[i]) && v[i] == std::floor(v[i]);
  auto at_vertex = [&](int U, int V, double& E0, double& E1, double& E2, int& g0, int& g1,
                       int& g2) {
    for (int i = 0; i < 3; ++i) {
      if (double(U) != u[i] || double(V) != v[i]) continue;
      // the edges at vertex i: every edge k != i (edge k is opposite vertex k)
      if (i != 0) {
        g0 = CAPSIM_PS(e0) * e0.ni;
        E0 = 0.0 * e0.nm;
      }
      if (i != 1) {
        g1 = CAPSIM_PS(e1) * e1.ni;
        E1 = 0.0 * e1.nm;
      }
      if (i != 2) {
        g2 = CAPSIM_PS(e2) * e2.ni;
        E2 = 0.0 * e2.nm;
      }
    }
  };
  // Candidates are tested without branches into a small buffer (most triangles are small and
  // whether a line hits is unpredictable), then the hits are reported in the same order.
  struct Pre {
    int U, V, g;
    double E1, E2, sum;
  };
  constexpr int kBuf = 32;
  Pre buf[kBuf];
  const long ncand = long(U1 - U0 + 1) * long(V1 - V0 + 1);
  auto report = [&](const Pre& p) {
    const double l1 = p.E1 / p.sum, l2 = p.E2 / p.sum;
    Hit h;
    h.U = p.U;
    h.V = p.V;
    h.l1 = l1;
    h.l2 = l2;
    h.l0 = 1.0 - l1 - l2;
    h.s = s[0] + l1 * ds1 + l2 * ds2;
    h.side = p.g; // (a x b).d > 0 for every family: projected orientation = side along d
    hit(h);
  };
  if (ncand <= kBuf) {
    int n = 0;
    for (int V = V0; V <= V1; ++V) {
      const double r0 = e0.du * (double(V) - e0.va), r1 = e1.du * (double(V) - e1.va),
                   r2 = e2.du * (double(V) - e2.va);
      for (int U = U0; U <= U1; ++U) {
        int g0, g1, g2;
        double E0 = CAPSIM_EV(e0, r0, U, g0);
        double E1 = CAPSIM_EV(e1, r1, U, g1);
        double E2 = CAPSIM_EV(e2, r2, U, g2);
        if (vertex_on_line) [[unlikely]]
          at_vertex(U, V, E0, E1, E2, g0, g1, g2);
        const double sum = E0 + E1 + E2; // zero projected area: no line passes through
        buf[n] = {U, V, g0, E1, E2, sum};
        n += (g0 != 0) & (g0 == g1) & (g0 == g2) & (sum != 0.0);
      }
    }
    for (int i = 0; i < n; ++i)
      report(buf[i]);
    return;
  }
  for (int V = V0; V <= V1; ++V) {
    const double r0 = e0.du * (double(V) - e0.va), r1 = e1.du * (double(V) - e1.va),
                 r2 = e2.du * (double(V) - e2.va);
    for (int U = U0; U <= U1; ++U) {
      int g0, g1, g2;
      double E0 = CAPSIM_EV(e0, r0, U, g0);
      double E1 = CAPSIM_EV(e1, r1, U, g1);
      double E2 = CAPSIM_EV(e2, r2, U, g2);
      if (vertex_on_line) [[unlikely]]
        at_vertex(U, V, E0, E1, E2, g0, g1, g2);
      if (g0 == 0 || g0 != g1 || g0 != g2) continue;
      const double sum = E0 + E1 + E2;
      if (sum == 0.0) continue;
      report({U, V, g0, E1, E2, sum});
    }
  }
#undef CAPSIM_EV
#undef CAPSIM_PS
}

#ifdef CAPSIM_RASTER_AVX512
namespace raster_impl {
/// The u and v coefficients of families 0-7, one family per lane, and the lanes whose
/// coefficient is non-zero.
struct Lanes8 {
  alignas(64) double a[3][8];
  alignas(64) double b[3][8];
  unsigned char am[3], bm[3], em[3];
};
constexpr Lanes8 make_lanes8() {
  Lanes8 L{};
  for (int k = 0; k < 3; ++k) {
    L.am[k] = L.bm[k] = L.em[k] = 0;
    for (int l = 0; l < 8; ++l) {
      L.a[k][l] = kFamilies[l].a[k];
      L.b[k][l] = kFamilies[l].b[k];
      L.am[k] |= (kFamilies[l].a[k] != 0 ? 1 : 0) << l;
      L.bm[k] |= (kFamilies[l].b[k] != 0 ? 1 : 0) << l;
      L.em[k] |= (kFamilies[l].e[k] != 0 ? 1 : 0) << l;
    }
  }
  return L;
}
inline constexpr Lanes8 kLanes8 = make_lanes8();
} // namespace raster_impl

namespace raster_impl {
/// What the caller needs besides a hit's weights: per lane the family's alpha, beta and d (so
/// that p = U alpha + V beta + S d), the link direction for a hit whose normal points to larger
/// s (qm, the direction -d into the solid) and to smaller s (qp, +d), and the box. With `on`
/// (every cell index fits an int32) lanes8 works out each hit's lattice segment as the caller's
/// scalar code would: S0 = ceil(s), Sf = S0, Ss = S0 - 1 for side +1 (the other way round for
/// -1), the cells' coordinates, the z range, the periodic wrap in x and y (and z when
/// z_periodic) and the cell index
/// x + nx (y + ny z). All of it is integer arithmetic (exact); a hit whose s is an integer (or
/// NaN: first_above's tie rule), or whose cells lie more than one period outside the box in a
/// periodic direction, is not done here (Cand::vec clear) and the caller does it the scalar way.
/// Plain int arrays, loaded where they are used: __m256i members built from such arrays are
/// miscompiled by GCC 12 -O3 (one member overwritten before its use); `capsim_bench_coupling
/// --hash` compares the two paths' results.
struct LaneGeo {
  alignas(32) std::int32_t al[3][8], be[3][8], dd[3][8], qp[8], qm[8];
  std::int32_t nx = 0, ny = 0, nz = 0;
  bool on = false;
  bool z_periodic = false; // z wraps like x and y (no flat walls)
};
/// fam[l]: the family of lane l; qplus[F], qminus[F]: the directions +d, -d of family F.
inline LaneGeo make_lane_geo(const int* fam, const int* qplus, const int* qminus, int nx, int ny,
                             int nz, bool z_periodic) {
  LaneGeo g;
  for (int l = 0; l < 8; ++l) {
    const Family& f = kFamilies[fam[l]];
    for (int k = 0; k < 3; ++k) {
      g.al[k][l] = f.alpha[k];
      g.be[k][l] = f.beta[k];
      g.dd[k][l] = f.d[k];
    }
    g.qp[l] = qplus[fam[l]];
    g.qm[l] = qminus[fam[l]];
  }
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.z_periodic = z_periodic;
  g.on = nx > 0 && ny > 0 && nz > 0 &&
         double(nx) * double(ny) * double(nz) <= double(std::numeric_limits<std::int32_t>::max());
  return g;
}

/// Eight (triangle, family) pairs, one per lane: the candidate lines of every lane tested with
/// exactly the arithmetic of rasterise<F> (the same operations in the same order, the same fused
/// multiply-adds: the edge function fnmadd(dv, U - ua, du (V - va)), the sum E0 + E1 + E2), and
/// the weights and crossing parameter of its Hit (l1 = E1/sum, l2 = E2/sum, l0 = (1 - l1) - l2,
/// s = fma(l2, ds2, fma(l1, ds1, s0)), the compiler's contraction of rasterise<F>'s expression).
struct Lanes8Out {
  struct Cand {
    alignas(64) double l0[8], l1[8], l2[8], s[8];
    // The lattice segment of each hit (LaneGeo): the cells on the fluid and solid sides, the
    // direction into the solid, S0 - 1 (S0 the first lattice point above the crossing), for the
    // lanes `vec`; `inz`: both cells inside the z range (else the flat walls take the link).
    alignas(32) std::int32_t cf[8], cs[8], q[8], k[8];
    int i, j;
    unsigned hits, pos, vec, inz;
  };
  Cand buf[16]; // candidate vectors with hits, in the order (V, U) ascending
  int nb = 0;
  alignas(32) int U0[8], V0[8];
  unsigned keep = 0; // lanes whose hits are in buf
  unsigned rest = 0; // lanes left to rasterise<F> (exact zero of an edge function: the
                     // perturbation decides; a vertex on a lattice line; more than 4 x 4
                     // candidate lines)
};
/// The lattice segments of the hits h of one candidate vector (see LaneGeo) into c.
[[gnu::always_inline]] inline void lanes8_links(const LaneGeo& g, __m256i U, __m256i V, __m512d s,
                                                __mmask8 h, __mmask8 pos, Lanes8Out::Cand& c) {
  auto ld = [](const std::int32_t* x) {
    return _mm256_load_si256(reinterpret_cast<const __m256i*>(x));
  };
  const __m256i nx = _mm256_set1_epi32(g.nx), ny = _mm256_set1_epi32(g.ny),
                nz = _mm256_set1_epi32(g.nz);
  constexpr int kUp = _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC;
  const __m512d sc = _mm512_roundscale_pd(s, kUp);
  // first_above: ceil(s) unless s == ceil(s) (a tie, or NaN): those lanes stay scalar
  const __mmask8 plain = _mm512_cmp_pd_mask(sc, s, _CMP_NEQ_OQ);
  const __m256i S0 = _mm512_cvttpd_epi32(sc);
  const __m256i Sm1 = _mm256_sub_epi32(S0, _mm256_set1_epi32(1));
  // side +1 (pos): fluid at larger s, Sf = S0, Ss = S0 - 1, q = -d; side -1 the other way
  const __m256i Sf = _mm256_mask_blend_epi32(pos, Sm1, S0);
  const __m256i Ss = _mm256_mask_blend_epi32(pos, S0, Sm1);
  __m256i pf[3], ps[3];
  for (int k = 0; k < 3; ++k) {
    // alpha, beta, d in {-1, 0, 1}: sign(x, a) is x * a
    const __m256i base =
        _mm256_add_epi32(_mm256_sign_epi32(U, ld(g.al[k])), _mm256_sign_epi32(V, ld(g.be[k])));
    const __m256i d = ld(g.dd[k]);
    pf[k] = _mm256_add_epi32(base, _mm256_sign_epi32(Sf, d));
    ps[k] = _mm256_add_epi32(base, _mm256_sign_epi32(Ss, d));
  }
  // periodic wrap by one period (what wrap_cell's remainder gives for -n <= x < 2n)
  __mmask8 wrapped = 0xff;
  auto wrap = [&](__m256i& x, __m256i n) {
    const __mmask8 lo = _mm256_cmplt_epi32_mask(x, _mm256_setzero_si256());
    const __mmask8 hi = _mm256_cmpge_epi32_mask(x, n);
    x = _mm256_mask_add_epi32(x, lo, x, n);
    x = _mm256_mask_sub_epi32(x, hi, x, n);
    wrapped &= _mm256_cmplt_epu32_mask(x, n);
  };
  // 0 <= z < nz for both cells (unsigned compare); z-periodic: z wraps too, no cell is beyond
  // a wall
  __mmask8 inz = 0xff;
  if (g.z_periodic) {
    wrap(pf[2], nz);
    wrap(ps[2], nz);
  } else {
    inz = _mm256_cmplt_epu32_mask(pf[2], nz) & _mm256_cmplt_epu32_mask(ps[2], nz);
  }
  wrap(pf[0], nx);
  wrap(ps[0], nx);
  wrap(pf[1], ny);
  wrap(ps[1], ny);
  auto cell = [&](const __m256i* p) {
    return _mm256_add_epi32(
        p[0], _mm256_mullo_epi32(nx, _mm256_add_epi32(p[1], _mm256_mullo_epi32(ny, p[2]))));
  };
  _mm256_store_si256(reinterpret_cast<__m256i*>(c.cf), cell(pf));
  _mm256_store_si256(reinterpret_cast<__m256i*>(c.cs), cell(ps));
  _mm256_store_si256(reinterpret_cast<__m256i*>(c.q),
                     _mm256_mask_blend_epi32(pos, ld(g.qp), ld(g.qm)));
  _mm256_store_si256(reinterpret_cast<__m256i*>(c.k), Sm1);
  c.vec = g.on ? unsigned(h & plain & (__mmask8(~inz) | wrapped)) : 0u;
  c.inz = inz;
}

/// u, v, s: the vertices' coordinates per lane; neg[k]: lanes whose triangle runs edge k
/// against the canonical order; valid: the lanes in use.
[[gnu::always_inline]] inline void lanes8(const __m512d* u, const __m512d* v, const __m512d* sv,
                                          const __mmask8* neg, __mmask8 valid, Lanes8Out& o,
                                          const LaneGeo& g) {
  o.nb = 0;
  o.keep = o.rest = 0;
  const __m512d nz = _mm512_set1_pd(-0.0);
  const __m512d umin = _mm512_min_pd(_mm512_min_pd(u[0], u[1]), u[2]);
  const __m512d umax = _mm512_max_pd(_mm512_max_pd(u[0], u[1]), u[2]);
  const __m512d vmin = _mm512_min_pd(_mm512_min_pd(v[0], v[1]), v[2]);
  const __m512d vmax = _mm512_max_pd(_mm512_max_pd(v[0], v[1]), v[2]);
  constexpr int kUp = _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC;
  constexpr int kDown = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
  const __m256i U0 = _mm512_cvttpd_epi32(_mm512_roundscale_pd(umin, kUp));
  const __m256i U1 = _mm512_cvttpd_epi32(_mm512_roundscale_pd(umax, kDown));
  const __m256i V0 = _mm512_cvttpd_epi32(_mm512_roundscale_pd(vmin, kUp));
  const __m256i V1 = _mm512_cvttpd_epi32(_mm512_roundscale_pd(vmax, kDown));
  const __m256i one = _mm256_set1_epi32(1);
  const __m256i nU = _mm256_add_epi32(_mm256_sub_epi32(U1, U0), one);
  const __m256i nV = _mm256_add_epi32(_mm256_sub_epi32(V1, V0), one);
  const __mmask8 any = valid & _mm256_cmpgt_epi32_mask(nU, _mm256_setzero_si256()) &
                       _mm256_cmpgt_epi32_mask(nV, _mm256_setzero_si256());
  if (!any) return;
  const __m256i four = _mm256_set1_epi32(4);
  // a vertex exactly on a lattice line: rasterise<F> zeroes its edge functions there
  __mmask8 vertex_on_line = 0;
  for (int i = 0; i < 3; ++i)
    vertex_on_line |= _mm512_cmp_pd_mask(_mm512_roundscale_pd(u[i], kDown), u[i], _CMP_EQ_OQ) &
                      _mm512_cmp_pd_mask(_mm512_roundscale_pd(v[i], kDown), v[i], _CMP_EQ_OQ);
  const __mmask8 big = any & (_mm256_cmpgt_epi32_mask(nU, four) |
                              _mm256_cmpgt_epi32_mask(nV, four) | vertex_on_line);
  const __mmask8 lanes = any & __mmask8(~big);
  o.rest = big;
  if (!lanes) return;
  // Edge k is opposite vertex k: (1,2), (2,0), (0,1); canonical order lower node index first:
  // from A = (neg ? J : I) to B = (neg ? I : J), the edge function negated where neg.
  __m512d ua[3], va[3], du[3], dv[3], flip[3];
  {
    const int I[3] = {1, 2, 0}, J[3] = {2, 0, 1};
    for (int k = 0; k < 3; ++k) {
      const __m512d uA = _mm512_mask_blend_pd(neg[k], u[I[k]], u[J[k]]);
      const __m512d uB = _mm512_mask_blend_pd(neg[k], u[J[k]], u[I[k]]);
      const __m512d vA = _mm512_mask_blend_pd(neg[k], v[I[k]], v[J[k]]);
      const __m512d vB = _mm512_mask_blend_pd(neg[k], v[J[k]], v[I[k]]);
      ua[k] = uA;
      va[k] = vA;
      du[k] = _mm512_sub_pd(uB, uA);
      dv[k] = _mm512_sub_pd(vB, vA);
      flip[k] = _mm512_maskz_mov_pd(neg[k], nz);
    }
  }
  alignas(32) int nUa[8], nVa[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(nUa), nU);
  _mm256_store_si256(reinterpret_cast<__m256i*>(nVa), nV);
  _mm256_store_si256(reinterpret_cast<__m256i*>(o.U0), U0);
  _mm256_store_si256(reinterpret_cast<__m256i*>(o.V0), V0);
  int mu = 0, mv = 0;
  for (int l = 0; l < 8; ++l)
    if (lanes >> l & 1) {
      mu = std::max(mu, nUa[l]);
      mv = std::max(mv, nVa[l]);
    }
  const __m512d ds1 = _mm512_sub_pd(sv[1], sv[0]), ds2 = _mm512_sub_pd(sv[2], sv[0]);
  __mmask8 zero = 0;
  const __m512d zd = _mm512_setzero_pd();
  for (int j = 0; j < mv; ++j) {
    const __mmask8 rowm = lanes & _mm256_cmpgt_epi32_mask(nV, _mm256_set1_epi32(j));
    const __m512d V = _mm512_cvtepi32_pd(_mm256_add_epi32(V0, _mm256_set1_epi32(j)));
    __m512d row[3];
    for (int k = 0; k < 3; ++k)
      row[k] = _mm512_mul_pd(du[k], _mm512_sub_pd(V, va[k]));
    for (int i = 0; i < mu; ++i) {
      const __mmask8 act = rowm & _mm256_cmpgt_epi32_mask(nU, _mm256_set1_epi32(i));
      const __m512d U = _mm512_cvtepi32_pd(_mm256_add_epi32(U0, _mm256_set1_epi32(i)));
      __m512d E[3];
      __mmask8 p = act, n = act;
      for (int k = 0; k < 3; ++k) {
        const __m512d e = _mm512_fnmadd_pd(dv[k], _mm512_sub_pd(U, ua[k]), row[k]);
        zero |= _mm512_mask_cmp_pd_mask(act, e, zd, _CMP_EQ_UQ); // zero or NaN: scalar path
        E[k] = _mm512_xor_pd(e, flip[k]); // exact negation for an edge run backwards
        p &= _mm512_cmp_pd_mask(E[k], zd, _CMP_GT_OQ);
        n &= _mm512_cmp_pd_mask(E[k], zd, _CMP_LT_OQ);
      }
      const __m512d sum = _mm512_add_pd(_mm512_add_pd(E[0], E[1]), E[2]);
      const __mmask8 h = (p | n) & _mm512_cmp_pd_mask(sum, zd, _CMP_NEQ_UQ);
      if (!h) continue;
      Lanes8Out::Cand& c = o.buf[o.nb++];
      const __m512d l1 = _mm512_div_pd(E[1], sum), l2 = _mm512_div_pd(E[2], sum);
      _mm512_store_pd(c.l1, l1);
      _mm512_store_pd(c.l2, l2);
      _mm512_store_pd(c.l0, _mm512_sub_pd(_mm512_sub_pd(_mm512_set1_pd(1.0), l1), l2));
      const __m512d s = _mm512_fmadd_pd(l2, ds2, _mm512_fmadd_pd(l1, ds1, sv[0]));
      _mm512_store_pd(c.s, s);
      c.i = i;
      c.j = j;
      c.hits = h;
      c.pos = p;
      lanes8_links(g, _mm256_add_epi32(U0, _mm256_set1_epi32(i)),
                   _mm256_add_epi32(V0, _mm256_set1_epi32(j)), s, h, p, c);
    }
  }
  o.keep = unsigned(lanes) & ~unsigned(zero);
  o.rest |= unsigned(zero) & unsigned(lanes);
}
} // namespace raster_impl

/// A hit's lattice segment as lanes8 found it (raster_impl::LaneGeo).
struct LinkAt {
  std::int64_t cf, cs; // cells on the fluid side and on the solid side
  int q;               // direction from cf into cs
  int k;               // S0 - 1
  bool inz;            // both cells inside the z range
};
namespace raster_impl {
template <class HitFn>
[[gnu::always_inline]] inline void report(const Lanes8Out::Cand& c, int l, int U, int V,
                                          HitFn& hit) {
  const int side = (c.pos >> l & 1) ? 1 : -1;
  if (c.vec >> l & 1) {
    const LinkAt a{c.cf[l], c.cs[l], c.q[l], c.k[l], (c.inz >> l & 1) != 0};
    hit(l, U, V, side, c.l0[l], c.l1[l], c.l2[l], c.s[l], &a);
  } else {
    hit(l, U, V, side, c.l0[l], c.l1[l], c.l2[l], c.s[l], static_cast<const LinkAt*>(nullptr));
  }
}
} // namespace raster_impl

/// Families 0-7 of triangle t at once, one family per lane (u and v as sums of +-x, +-y, +-z
/// with the absent terms -0, which leaves every value as it is). Calls hit(F, U, V, side, l0,
/// l1, l2, s, link) for every line of family F that pierces t, per family in the order of
/// rasterise<F> (V ascending, then U ascending); link: the hit's lattice segment (g, LinkAt)
/// or nullptr where lanes8 left it to the caller. Returns the families (bit F) left to
/// rasterise<F> (their hits are not reported here). g: families 0-7 in lanes 0-7.
template <class HitFn>
[[gnu::always_inline]] inline unsigned rasterise8(const Tri& t, raster_impl::Lanes8Out& o,
                                                  const raster_impl::LaneGeo& g, HitFn&& hit) {
  using raster_impl::kLanes8;
  const __m512d nz = _mm512_set1_pd(-0.0);
  __m512d u[3], v[3], sv[3];
  for (int i = 0; i < 3; ++i) {
    const __m512d X = _mm512_set1_pd(t.x[i]), Y = _mm512_set1_pd(t.y[i]),
                  Z = _mm512_set1_pd(t.z[i]);
    auto comb = [&](const double(*c)[8], const unsigned char* msk) {
      __m512d r = _mm512_mask_mul_pd(nz, msk[0], _mm512_load_pd(c[0]), X);
      r = _mm512_add_pd(r, _mm512_mask_mul_pd(nz, msk[1], _mm512_load_pd(c[1]), Y));
      return _mm512_add_pd(r, _mm512_mask_mul_pd(nz, msk[2], _mm512_load_pd(c[2]), Z));
    };
    u[i] = comb(kLanes8.a, kLanes8.am);
    v[i] = comb(kLanes8.b, kLanes8.bm);
    // s = e.p, e a unit axis: the coordinate itself
    sv[i] = _mm512_mask_blend_pd(kLanes8.em[2], _mm512_mask_blend_pd(kLanes8.em[1], X, Y), Z);
  }
  const __mmask8 neg[3] = {__mmask8(t.id[2] < t.id[1] ? 0xff : 0),
                           __mmask8(t.id[0] < t.id[2] ? 0xff : 0),
                           __mmask8(t.id[1] < t.id[0] ? 0xff : 0)};
  raster_impl::lanes8(u, v, sv, neg, 0xff, o, g);
  for (int b = 0; b < o.nb; ++b) {
    const auto& c = o.buf[b];
    for (unsigned k = c.hits & o.keep; k; k &= k - 1) {
      const int l = __builtin_ctz(k);
      raster_impl::report(c, l, o.U0[l] + c.i, o.V0[l] + c.j, hit);
    }
  }
  return o.rest;
}

/// Family 8 (d = (0,1,-1): u = x, v = -y - z, s = y) of up to 8 triangles t[0..n) at once, one
/// triangle per lane. Calls hit(l, U, V, side, l0, l1, l2, s, link) for the hits of triangle l,
/// the triangles in order, each in the order of rasterise<8>, and rest(l) in its place for a
/// triangle left to rasterise<8>. g: family 8 in every lane.
template <class HitFn, class RestFn>
[[gnu::always_inline]] inline void
rasterise_f8(const Tri* const* t, int n, raster_impl::Lanes8Out& o, const raster_impl::LaneGeo& g,
             HitFn&& hit, RestFn&& rest) {
  static_assert(kFamilies[8].a[0] == 1 && kFamilies[8].a[1] == 0 && kFamilies[8].a[2] == 0 &&
                    kFamilies[8].b[0] == 0 && kFamilies[8].b[1] == -1 && kFamilies[8].b[2] == -1 &&
                    kFamilies[8].e[1] == 1,
                "family 8 is u = x, v = -y - z, s = y");
  alignas(64) double c[9][8] = {};
  unsigned char ng[3] = {0, 0, 0};
  for (int l = 0; l < n; ++l) {
    for (int i = 0; i < 3; ++i) {
      c[i][l] = t[l]->x[i];
      c[3 + i][l] = t[l]->y[i];
      c[6 + i][l] = t[l]->z[i];
    }
    const std::int32_t* id = t[l]->id;
    ng[0] |= (id[2] < id[1] ? 1 : 0) << l;
    ng[1] |= (id[0] < id[2] ? 1 : 0) << l;
    ng[2] |= (id[1] < id[0] ? 1 : 0) << l;
  }
  const __m512d nz = _mm512_set1_pd(-0.0);
  __m512d u[3], v[3], sv[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = _mm512_load_pd(c[i]);
    sv[i] = _mm512_load_pd(c[3 + i]);
    // rasterise<8>: r = -y; r = r - z
    v[i] = _mm512_sub_pd(_mm512_xor_pd(sv[i], nz), _mm512_load_pd(c[6 + i]));
  }
  const __mmask8 neg[3] = {ng[0], ng[1], ng[2]};
  raster_impl::lanes8(u, v, sv, neg, __mmask8((1u << n) - 1), o, g);
  for (int l = 0; l < n; ++l) {
    if (o.rest >> l & 1) {
      rest(l);
      continue;
    }
    if (!(o.keep >> l & 1)) continue;
    for (int b = 0; b < o.nb; ++b) {
      const auto& cb = o.buf[b];
      if (cb.hits >> l & 1) raster_impl::report(cb, l, o.U0[l] + cb.i, o.V0[l] + cb.j, hit);
    }
  }
}
#endif

} // namespace capsim::coupling::detail
