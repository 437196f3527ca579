// d3q19_kernel.hpp -- internal: the D3Q19 velocity set and the per-cell BGK + Guo update.
//
// Direction order: 0 rest; 1..9 a set of "positive" directions; q + 9 is the opposite of q
// (q = 1..9). Pairing opposite directions lets the equilibrium be computed as a symmetric part
// (shared by q and qbar) plus an antisymmetric part (sign flip), which halves the work.
// Every lattice-vector component is a template constant, so products with 0 and +-1 are
// resolved at compile time without -ffast-math (0.0 * x cannot be folded under IEEE rules).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>

namespace capsim::lbm::d3q19 {

inline constexpr int Q = 19;
inline constexpr int C[Q][3] = {
    {0, 0, 0},                                                                 // 0
    {1, 0, 0},   {0, 1, 0},  {0, 0, 1},                                        // 1..3
    {1, 1, 0},   {1, -1, 0}, {1, 0, 1},   {1, 0, -1}, {0, 1, 1},   {0, 1, -1}, // 4..9
    {-1, 0, 0},  {0, -1, 0}, {0, 0, -1},                                       // 10..12
    {-1, -1, 0}, {-1, 1, 0}, {-1, 0, -1}, {-1, 0, 1}, {0, -1, -1}, {0, -1, 1}, // 13..18
};
inline constexpr double W0 = 1.0 / 3.0, W1 = 1.0 / 18.0, W2 = 1.0 / 36.0;
inline constexpr double W[Q] = {W0, W1, W1, W1, W2, W2, W2, W2, W2, W2,
                                W1, W1, W1, W2, W2, W2, W2, W2, W2};
constexpr int opposite(int q) {
  return q == 0 ? 0 : (q <= 9 ? q + 9 : q - 9);
}

/// Doubles per q block: the padded grid (one ghost layer each side) rounded to whole cache
/// lines, plus one more line so that the 19 blocks never sit at a common power-of-two stride
/// (4 KiB aliasing between the streams of one row).
inline std::size_t padded_block(int nx, int ny, int nz) {
  const std::size_t cells = std::size_t(nx + 2) * std::size_t(ny + 2) * std::size_t(nz + 2);
  return (cells + 7) / 8 * 8 + 8;
}

/// Software prefetch of the cache line `ahead` doubles past p, for reading (kWrite false) or
/// for writing (kWrite true: the line is fetched for ownership before the stores reach it).
/// The address is formed as an integer: it may lie past the end of the array near the last
/// row, which a prefetch tolerates but pointer arithmetic would not.
template <bool kWrite>
[[gnu::always_inline]] inline void prefetch_ahead(const double* p, std::ptrdiff_t ahead) {
  const auto a = reinterpret_cast<std::uintptr_t>(p) +
                 static_cast<std::uintptr_t>(ahead * std::ptrdiff_t(sizeof(double)));
  __builtin_prefetch(reinterpret_cast<const void*>(a), kWrite ? 1 : 0, 3);
}

/// Prefetch distances of the streaming loops, in doubles ahead of the current 8-cell chunk:
/// 4 lines for the 19 source streams, 2 lines for the 19 destination streams. Measured at
/// 128^3 (docs/performance/lbm.md): without them the hardware prefetchers do not keep 38
/// streams fed and the update runs at about half the copy rate.
inline constexpr int kPrefetchRead = 32, kPrefetchWrite = 16;

template <int a>
[[gnu::always_inline]] inline double signed_term(double v) {
  static_assert(a == 1 || a == -1);
  if constexpr (a > 0)
    return v;
  else
    return -v;
}

/// c . v for the lattice vector (cx, cy, cz), with zero components dropped at compile time.
template <int cx, int cy, int cz>
[[gnu::always_inline]] inline double dot(double x, double y, double z) {
  if constexpr (cx == 0 && cy == 0 && cz == 0)
    return 0.0;
  else if constexpr (cy == 0 && cz == 0)
    return signed_term<cx>(x);
  else if constexpr (cx == 0 && cz == 0)
    return signed_term<cy>(y);
  else if constexpr (cx == 0 && cy == 0)
    return signed_term<cz>(z);
  else if constexpr (cz == 0)
    return signed_term<cx>(x) + signed_term<cy>(y);
  else if constexpr (cy == 0)
    return signed_term<cx>(x) + signed_term<cz>(z);
  else
    return signed_term<cy>(y) + signed_term<cz>(z);
}

/// Constants of one update, shared by all cells.
struct Relax {
  double omega;      // 1/tau
  double fx, fy, fz; // body-force density
  double src;        // 1 - omega/2 (Guo prefactor)
};

/// Relaxes one opposite pair (p, p + 9).
template <bool kForce, int p>
[[gnu::always_inline]] inline void relax_pair(const double* f, double* o, double rho, double ux,
                                              double uy, double uz, double usq15, double uf,
                                              const Relax& r) {
  constexpr int cx = C[p][0], cy = C[p][1], cz = C[p][2];
  constexpr double w = W[p];
  const double cu = dot<cx, cy, cz>(ux, uy, uz);
  const double wr = w * rho;
  double sym = wr * (1.0 + 4.5 * cu * cu - usq15);
  double asym = wr * 3.0 * cu;
  const double fp = f[p], fm = f[p + 9];
  double op = fp + r.omega * (sym + asym - fp);
  double om = fm + r.omega * (sym - asym - fm);
  if constexpr (kForce) {
    const double cf = dot<cx, cy, cz>(r.fx, r.fy, r.fz);
    const double k = r.src * w;
    const double s_sym = k * (9.0 * cu * cf - 3.0 * uf);
    const double s_asym = k * 3.0 * cf;
    op += s_sym + s_asym;
    om += s_sym - s_asym;
  }
  o[p] = op;
  o[p + 9] = om;
}

/// The moments of one cell: rho = sum f, u = (sum c f + F/2)/rho. Shared by the collision and
/// by the deferred field refresh (LbmD3Q19::refresh_fields), so both give the same bits.
template <bool kForce>
[[gnu::always_inline]] inline void moments(const double* f, const Relax& r, double& rho_out,
                                           double& ux_out, double& uy_out, double& uz_out) {
  // Written out so that no loop remains inside the vectorised cell loop.
  const double d1 = f[1] - f[10], d2 = f[2] - f[11], d3 = f[3] - f[12], d4 = f[4] - f[13],
               d5 = f[5] - f[14], d6 = f[6] - f[15], d7 = f[7] - f[16], d8 = f[8] - f[17],
               d9 = f[9] - f[18];
  const double rho = f[0] + (f[1] + f[10]) + (f[2] + f[11]) + (f[3] + f[12]) + (f[4] + f[13]) +
                     (f[5] + f[14]) + (f[6] + f[15]) + (f[7] + f[16]) + (f[8] + f[17]) +
                     (f[9] + f[18]);
  // Momentum: sum over pairs of c_p (f_p - f_pbar), with c_p from C[1..9].
  double jx = d1 + d4 + d5 + d6 + d7;
  double jy = d2 + d4 - d5 + d8 + d9;
  double jz = d3 + d6 - d7 + d8 - d9;
  if constexpr (kForce) {
    jx += 0.5 * r.fx;
    jy += 0.5 * r.fy;
    jz += 0.5 * r.fz;
  }
  const double inv = 1.0 / rho;
  rho_out = rho;
  ux_out = jx * inv;
  uy_out = jy * inv;
  uz_out = jz * inv;
}

/// One BGK collision with Guo forcing: pre-collision f -> post-collision o, and the moments
/// (rho, u) with u = (sum c f + F/2)/rho.
template <bool kForce>
[[gnu::always_inline]] inline void collide(const double* f, double* o, const Relax& r,
                                           double& rho_out, double& ux_out, double& uy_out,
                                           double& uz_out) {
  double rho, ux, uy, uz;
  moments<kForce>(f, r, rho, ux, uy, uz);
  const double usq15 = 1.5 * (ux * ux + uy * uy + uz * uz);
  const double uf = kForce ? (ux * r.fx + uy * r.fy + uz * r.fz) : 0.0;
  double o0 = f[0] + r.omega * (W0 * rho * (1.0 - usq15) - f[0]);
  if constexpr (kForce) o0 += r.src * W0 * (-3.0 * uf);
  o[0] = o0;
  // Spelled out (not a fold in a lambda): GCC 12 does not always inline the lambda, and an
  // out-of-line call in the cell loop blocks vectorisation.
  relax_pair<kForce, 1>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 2>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 3>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 4>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 5>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 6>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 7>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 8>(f, o, rho, ux, uy, uz, usq15, uf, r);
  relax_pair<kForce, 9>(f, o, rho, ux, uy, uz, usq15, uf, r);
  rho_out = rho;
  ux_out = ux;
  uy_out = uy;
  uz_out = uz;
}

/// Equilibrium populations at (rho, u).
inline void equilibrium(double rho, double ux, double uy, double uz, double* o) {
  const double usq15 = 1.5 * (ux * ux + uy * uy + uz * uz);
  for (int q = 0; q < Q; ++q) {
    const double cu = C[q][0] * ux + C[q][1] * uy + C[q][2] * uz;
    o[q] = W[q] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - usq15);
  }
}

} // namespace capsim::lbm::d3q19
