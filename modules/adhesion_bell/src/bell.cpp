// Bell-model adhesion: see capsim/adhesion/bell.hpp for the model and its parameters.
//
// One step (compute_forces), per capsule node i, in fixed chunks of capsule nodes:
//   1. candidate pairs (r < r_cut) from the cell list (cells of edge r_cut/2): r^2 of 8 slots
//      at once and the in-range lanes compressed (AVX-512), or r^2 of a cell row in a SIMD
//      loop and a branch-free compaction (portable); visit order = cell-slot order;
//   2. mark i's bonds in a per-thread slot array indexed by substrate-local index;
//   3. one SIMD loop over the pairs (padded to a multiple of 8): each pair's bond (slot
//      gather), repulsion (one exp), spring for a bond, the force on i and the opposite forces
//      on the substrate nodes, bond statistics, and each bond's remaining hazard after this
//      step's k_r(r) dt (a second exp);
//   4. next bond list of i: bonds whose remaining hazard is still > 0 (compressed, or
//      branch-free); ruptures are the rare exception; bonds stretched beyond r_cut (not a
//      candidate pair) take a scalar path;
//   5. unbonded pairs only: formation draws (batched Philox), a bound rejects almost all of
//      them before exp(); a new bond draws its threshold E = -log u (rupture stream).
// Then, serially and in chunk order: add the substrate forces (at once, in the same order,
// when one thread runs the chunks), concatenate the next bond list, reduce energies and
// counters. Every draw is a pure function of (pair, step), so decisions never depend on the
// thread count; every sum runs in chunk order, so neither do the forces.
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/units.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

#if defined(__AVX2__)
#include <immintrin.h>
#endif
#if defined(__AVX512F__) && defined(__AVX512VL__)
#define CAPSIM_BELL_AVX512 1
#endif

namespace capsim::adhesion {

namespace {
constexpr double k_boltzmann = 1.380649e-23; // J/K

std::uint64_t pair_entity(std::int32_t a_node, std::int32_t b_node) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a_node)) << 32) |
         static_cast<std::uint64_t>(static_cast<std::uint32_t>(b_node));
}

// Batched CounterRng::uniform(step, pair_entity(a_node, b[q])) for n pairs of one capsule node:
// Philox4x32-10 (Salmon et al., SC'11; Random123's r123::Philox4x32) written as a plain loop
// over pairs so that the compiler runs it on SIMD lanes (32x32->64 multiplies: vpmuludq). Key
// word 0 comes from the seed, key word 1 is the stream. Bit-identical to CounterRng::uniform
// (checked at construction).
constexpr std::uint32_t kPhiloxM0 = 0xD2511F53u, kPhiloxM1 = 0xCD9E8D57u;
constexpr std::uint32_t kPhiloxW0 = 0x9E3779B9u, kPhiloxW1 = 0xBB67AE85u;

std::uint32_t philox_key0(std::uint64_t seed) { // = CounterRng's key word 0
  return static_cast<std::uint32_t>(seed) ^ (static_cast<std::uint32_t>(seed >> 32) * 0x9E3779B9u);
}

void uniform_batch(std::uint32_t key0, std::uint32_t key1, std::uint64_t step, std::int32_t a_node,
                   const std::int32_t* __restrict b, std::size_t n, double* __restrict u) {
  const auto s0 = static_cast<std::uint32_t>(step), s1 = static_cast<std::uint32_t>(step >> 32);
  const auto a = static_cast<std::uint32_t>(a_node);
#pragma omp simd
  for (std::size_t q = 0; q < n; ++q) {
    std::uint32_t c0 = s0, c1 = s1, c2 = static_cast<std::uint32_t>(b[q]), c3 = a;
    std::uint32_t k0 = key0, k1 = key1;
    for (int round = 0; round < 10; ++round) {
      if (round > 0) {
        k0 += kPhiloxW0;
        k1 += kPhiloxW1;
      }
      const std::uint64_t p0 = static_cast<std::uint64_t>(kPhiloxM0) * c0;
      const std::uint64_t p1 = static_cast<std::uint64_t>(kPhiloxM1) * c2;
      const std::uint32_t n0 = static_cast<std::uint32_t>(p1 >> 32) ^ c1 ^ k0;
      const std::uint32_t n2 = static_cast<std::uint32_t>(p0 >> 32) ^ c3 ^ k1;
      c1 = static_cast<std::uint32_t>(p1);
      c3 = static_cast<std::uint32_t>(p0);
      c0 = n0;
      c2 = n2;
    }
    const std::uint64_t hi = (static_cast<std::uint64_t>(c0) << 21) ^ (c1 >> 11);
    const auto m = static_cast<std::int64_t>(hi & ((std::uint64_t(1) << 53) - 1));
    u[q] = (static_cast<double>(m) + 0.5) * 0x1.0p-53;
  }
}
// exp(x) for the repulsion and the hazard: Cody-Waite reduction x = n ln2 + t, |t| <= ln2/2,
// degree-13 Taylor polynomial of e^t (truncation < 1e-17 relative), mostly by Estrin's scheme
// (dependency depth 6 instead of Horner's 13: the pair loop is latency-bound), times
// 2^n built from the exponent bits. Plain arithmetic, so a loop over pairs runs on SIMD
// lanes; within 2 ulp of std::exp for |x| < 700 (checked at construction).
inline double exp_simd(double x) {
  constexpr double log2e = 1.4426950408889634074, ln2_hi = 6.93147180369123816490e-01,
                   ln2_lo = 1.90821492927058770002e-10, shifter = 0x1.8p52;
  x = std::max(x, -700.0);
  const double nd = (x * log2e + shifter) - shifter; // round to nearest
  const double t = (x - nd * ln2_hi) - nd * ln2_lo;
  // e^t = 1 + (t + t^2 Q(t)), Q = sum_{k>=2} t^(k-2)/k! by Estrin: the two final roundings
  // keep the accuracy of Horner's scheme (max 2.2e-16 relative on [-40, 0]).
  const double t2 = t * t, t4 = t2 * t2, t8 = t4 * t4;
  const double p23 = 0.5 + t * (1.0 / 6.0), p45 = 1.0 / 24.0 + t * (1.0 / 120.0),
               p67 = 1.0 / 720.0 + t * (1.0 / 5040.0), p89 = 1.0 / 40320.0 + t * (1.0 / 362880.0),
               p1011 = 1.0 / 3628800.0 + t * (1.0 / 39916800.0),
               p1213 = 1.0 / 479001600.0 + t * (1.0 / 6227020800.0);
  const double qa = p23 + t2 * p45, qb = p67 + t2 * p89, qc = p1011 + t2 * p1213;
  const double q = (qa + t4 * qb) + t8 * qc;
  const double p = 1.0 + (t + t2 * q);
  const auto bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(nd) + 1023) << 52;
  double scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// k dt = exp(log_k_dt) for the integrated hazard, SIMD-friendly: 0 for log_k_dt < -700 and for
// NaN (a zero rate; exp would be < 1e-304, below any remaining hazard's resolution), capped at
// e^700 (the bond breaks in this step whatever its threshold: E <= 37.5).
inline double hazard_step_simd(double log_k_dt) {
  const double v = exp_simd(std::min(log_k_dt, 700.0));
  return log_k_dt >= -700.0 ? v : 0.0;
}
// The same with std::exp (scalar paths; inf for a huge stretch, 0 for NaN).
inline double hazard_step(double log_k_dt) {
  return std::isnan(log_k_dt) ? 0.0 : std::exp(log_k_dt);
}

// The rupture threshold E ~ Exp(1) of a bond formed at `step` (u in (0, 1): E in (0, 37.5]).
// Bonds set from outside without hazard state use step 2^64 - 1, never a simulation step.
constexpr std::uint64_t kInitialThresholdStep = ~std::uint64_t(0);
double threshold(const CounterRng& rupture, std::uint64_t step, std::int32_t a_node,
                 std::int32_t b_node) {
  return -std::log(rupture.uniform(step, pair_entity(a_node, b_node)));
}

// Grows v to at least n elements (never shrinks; no allocation once large enough).
template <class T>
void grow_to(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(std::max(n, 2 * v.size()));
}

// The pair arrays are padded to a multiple of kLanes (>= any SIMD width used here, 8 doubles on
// AVX-512) with neutral entries, so the vectorised pair loop never runs a scalar remainder.
constexpr std::size_t kLanes = 16;
// Cell-list cells of edge >= r_cut / 2, a query scans 5 cells along each axis: ~1/3 fewer
// distance tests than r_cut-sized cells on a flat substrate.
constexpr int kCellSubdivisions = 2;
// Slack at the end of the pair arrays: whole-vector stores of the scan may write past n.
constexpr std::size_t kSlack = 16;

// acc[4 jb[k] + d] += f_d[k] (d = x, y, z) for k in [0, n), in order; the jb[k] are distinct
// within a group of 4. With AVX: 4 pairs transposed to (x, y, z, 0) rows, one 256-bit add each
// (lane for lane the same additions as the scalar loop).
#if defined(__AVX2__)
// Four nodes' (x, y, z) from three SoA arrays to four (x, y, z, 0) vectors.
inline void transpose4_xyz0(const double* x4, const double* y4, const double* z4, __m256d r[4]) {
  const __m256d x = _mm256_loadu_pd(x4), y = _mm256_loadu_pd(y4), z = _mm256_loadu_pd(z4);
  const __m256d zero = _mm256_setzero_pd();
  const __m256d xy02 = _mm256_unpacklo_pd(x, y), xy13 = _mm256_unpackhi_pd(x, y);
  const __m256d z02 = _mm256_unpacklo_pd(z, zero), z13 = _mm256_unpackhi_pd(z, zero);
  r[0] = _mm256_permute2f128_pd(xy02, z02, 0x20);
  r[1] = _mm256_permute2f128_pd(xy13, z13, 0x20);
  r[2] = _mm256_permute2f128_pd(xy02, z02, 0x31);
  r[3] = _mm256_permute2f128_pd(xy13, z13, 0x31);
}
#endif

void add_forces_aos(double* __restrict acc, const std::int32_t* __restrict jb,
                    const double* __restrict fx, const double* __restrict fy,
                    const double* __restrict fz, std::size_t n) {
  std::size_t k = 0;
#if defined(__AVX2__)
  for (; k + 4 <= n; k += 4) {
    __m256d r[4];
    transpose4_xyz0(fx + k, fy + k, fz + k, r);
    for (int l = 0; l < 4; ++l) {
      double* a = acc + 4 * static_cast<std::size_t>(jb[k + std::size_t(l)]);
      _mm256_storeu_pd(a, _mm256_add_pd(_mm256_loadu_pd(a), r[l]));
    }
  }
#endif
  for (; k < n; ++k) {
    double* a = acc + 4 * static_cast<std::size_t>(jb[k]);
    a[0] += fx[k];
    a[1] += fy[k];
    a[2] += fz[k];
  }
}

// acc[4 k + d] = f_d[ids[k]] (d = x, y, z; acc[4 k + 3] = 0), and back. A contiguous id range is
// transposed 4 nodes at a time (plain copies: the values are exactly the same).
void soa_to_aos(const NodeSet& nodes, std::span<const std::int32_t> ids, bool contiguous,
                double* __restrict acc) {
  const std::size_t n = ids.size();
  std::size_t k = 0;
#if defined(__AVX2__)
  if (contiguous && n > 0) {
    const double* fx = nodes.fx.data() + ids[0];
    const double* fy = nodes.fy.data() + ids[0];
    const double* fz = nodes.fz.data() + ids[0];
    for (; k + 4 <= n; k += 4) {
      __m256d r[4];
      transpose4_xyz0(fx + k, fy + k, fz + k, r);
      for (int l = 0; l < 4; ++l)
        _mm256_storeu_pd(acc + 4 * (k + std::size_t(l)), r[l]);
    }
  }
#else
  (void)contiguous;
#endif
  for (; k < n; ++k) {
    const auto j = static_cast<std::size_t>(ids[k]);
    acc[4 * k] = nodes.fx[j];
    acc[4 * k + 1] = nodes.fy[j];
    acc[4 * k + 2] = nodes.fz[j];
    acc[4 * k + 3] = 0.0;
  }
}
void aos_to_soa(const double* __restrict acc, std::span<const std::int32_t> ids, bool contiguous,
                NodeSet& nodes) {
  const std::size_t n = ids.size();
  std::size_t k = 0;
#if defined(__AVX2__)
  if (contiguous && n > 0) {
    double* fx = nodes.fx.data() + ids[0];
    double* fy = nodes.fy.data() + ids[0];
    double* fz = nodes.fz.data() + ids[0];
    for (; k + 4 <= n; k += 4) {
      const __m256d r0 = _mm256_loadu_pd(acc + 4 * k), r1 = _mm256_loadu_pd(acc + 4 * k + 4),
                    r2 = _mm256_loadu_pd(acc + 4 * k + 8), r3 = _mm256_loadu_pd(acc + 4 * k + 12);
      // rows (x, y, z, 0) of nodes k..k+3 -> columns
      const __m256d a02 = _mm256_permute2f128_pd(r0, r2, 0x20); // x0 y0 x2 y2
      const __m256d b02 = _mm256_permute2f128_pd(r0, r2, 0x31); // z0 0 z2 0
      const __m256d a13 = _mm256_permute2f128_pd(r1, r3, 0x20); // x1 y1 x3 y3
      const __m256d b13 = _mm256_permute2f128_pd(r1, r3, 0x31); // z1 0 z3 0
      _mm256_storeu_pd(fx + k, _mm256_unpacklo_pd(a02, a13));   // x0 x1 x2 x3
      _mm256_storeu_pd(fy + k, _mm256_unpackhi_pd(a02, a13));   // y0 y1 y2 y3
      _mm256_storeu_pd(fz + k, _mm256_unpacklo_pd(b02, b13));   // z0 z1 z2 z3
    }
  }
#else
  (void)contiguous;
#endif
  for (; k < n; ++k) {
    const auto j = static_cast<std::size_t>(ids[k]);
    nodes.fx[j] = acc[4 * k];
    nodes.fy[j] = acc[4 * k + 1];
    nodes.fz[j] = acc[4 * k + 2];
  }
}

// Appends the cell-list slots s in [s0, s1) with r^2 < rc2 to the pair arrays at n (B local
// index jb, node id j, distance vector p - x_s, r^2), in slot order; returns the new count.
// The arrays need room for n + (s1 - s0) + kSlack entries.
struct RowScan {
  const double *xs, *ys, *zs;
  const std::int32_t *local, *node;
  double px, py, pz, rc2;
  std::int32_t *jb, *j;
  double *dx, *dy, *dz, *r2;
  std::int32_t* tmp_slot; // portable path only
  double* tmp_r2;         // portable path only

  std::size_t operator()(std::size_t s0, std::size_t s1, std::size_t n) const {
#if CAPSIM_BELL_AVX512
    // r^2 of 8 slots at once, then the in-range lanes compressed (in registers: a
    // compress-store to memory is slow on some CPUs) and stored as whole vectors.
    const __m512d vx = _mm512_set1_pd(px), vy = _mm512_set1_pd(py), vz = _mm512_set1_pd(pz),
                  vrc2 = _mm512_set1_pd(rc2);
    for (std::size_t s = s0; s < s1; s += 8) {
      const std::size_t rem = s1 - s;
      const auto m = static_cast<__mmask8>(rem >= 8 ? 0xFFu : (1u << rem) - 1u);
      const __m512d ddx = _mm512_sub_pd(vx, _mm512_maskz_loadu_pd(m, xs + s));
      const __m512d ddy = _mm512_sub_pd(vy, _mm512_maskz_loadu_pd(m, ys + s));
      const __m512d ddz = _mm512_sub_pd(vz, _mm512_maskz_loadu_pd(m, zs + s));
      const __m512d rr = _mm512_add_pd(
          _mm512_add_pd(_mm512_mul_pd(ddx, ddx), _mm512_mul_pd(ddy, ddy)), _mm512_mul_pd(ddz, ddz));
      const __mmask8 in = _mm512_mask_cmp_pd_mask(m, rr, vrc2, _CMP_LT_OQ);
      _mm512_storeu_pd(dx + n, _mm512_maskz_compress_pd(in, ddx));
      _mm512_storeu_pd(dy + n, _mm512_maskz_compress_pd(in, ddy));
      _mm512_storeu_pd(dz + n, _mm512_maskz_compress_pd(in, ddz));
      _mm512_storeu_pd(r2 + n, _mm512_maskz_compress_pd(in, rr));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(jb + n),
                          _mm256_maskz_compress_epi32(in, _mm256_maskz_loadu_epi32(m, local + s)));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(j + n),
                          _mm256_maskz_compress_epi32(in, _mm256_maskz_loadu_epi32(m, node + s)));
      n += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(in)));
    }
    return n;
#else
    // Portable: r^2 of the row in a SIMD loop, a branch-free compaction, then the gathers.
    const std::size_t len = s1 - s0, n0 = n;
#pragma omp simd
    for (std::size_t k = 0; k < len; ++k) {
      const double ddx = px - xs[s0 + k], ddy = py - ys[s0 + k], ddz = pz - zs[s0 + k];
      tmp_r2[k] = ddx * ddx + ddy * ddy + ddz * ddz;
    }
    for (std::size_t k = 0; k < len; ++k) {
      tmp_slot[n] = static_cast<std::int32_t>(s0 + k);
      r2[n] = tmp_r2[k];
      n += tmp_r2[k] < rc2 ? 1 : 0;
    }
    for (std::size_t q = n0; q < n; ++q) {
      const auto s = static_cast<std::size_t>(tmp_slot[q]);
      jb[q] = local[s];
      j[q] = node[s];
      dx[q] = px - xs[s];
      dy[q] = py - ys[s];
      dz[q] = pz - zs[s];
    }
    return n;
#endif
  }
};
} // namespace

// ---------------------------------------------------------------------------------------
// Parameters

const Schema& BellParams::schema() {
  static const Schema s = [] {
    const double inf = std::numeric_limits<double>::infinity();
    Schema sc;
    sc.real("kappa", 3.0e-7, 0.0, inf, "m/dt^2", "bond spring constant (eq. 2)", true);
    sc.real("l_eq", 2.0, 0.0, inf, "dx", "rest length of a bond (eq. 2)", true);
    sc.real("r_cut_factor", 2.0, 0.0, 1.0e3, "1",
            "candidate-pair cut-off r_cut = r_cut_factor * l_eq (paper: 2)", true);
    sc.real("k_on", 1.0e-3, 0.0, inf, "1/dt", "on-rate of an unstressed bond (eq. 5)");
    sc.real("k_off", 1.67e-5, 0.0, inf, "1/dt",
            "off-rate of an unstressed bond (eq. 4; paper 3.3e-6 .. 1.67e-5)");
    sc.real("r0_kappa_over_kT", 0.9, 0.0, inf, "1/dx",
            "Bell sensitivity r0*kappa/kT (eq. 4; the paper's 'dx^2' must read 1/dx)");
    sc.real("kappa_over_kT", 2.1, 0.0, inf, "1/dx^2",
            "kappa/kT for detailed balance (eq. 5); not in the paper: 2.1 = kappa dx^2/(k_B "
            "298 K) in the paper's units",
            true);
    sc.real("u_s_over_kappa", 14.4, 0.0, inf, "dx^2",
            "repulsion strength u_s = u_s_over_kappa * kappa (eq. 3; paper 14.4)");
    sc.real("l_s", 0.75, 0.0, inf, "dx", "repulsion decay length (eq. 3; paper 0.75)", true);
    sc.integer("rupture_buffer", 1000000, 0, 1000000000, "events",
               "rupture events kept until drained by the output layer (newest dropped)");
    sc.boolean("cut_at_r_cut", false,
               "a bond stretched to r >= r_cut breaks in that step (default: it keeps pulling "
               "until it ruptures by eq. 4)");
    sc.boolean("repel_bonded", true,
               "the repulsion (eq. 3) acts on bonded pairs too (false: on unbonded pairs only)");
    return sc;
  }();
  return s;
}

BellParams BellParams::from(const ParamSet& p) {
  BellParams b;
  b.kappa = p.real("kappa");
  b.l_eq = p.real("l_eq");
  b.r_cut_factor = p.real("r_cut_factor");
  b.k_on = p.real("k_on");
  b.k_off = p.real("k_off");
  b.r0_kappa_over_kT = p.real("r0_kappa_over_kT");
  b.kappa_over_kT = p.real("kappa_over_kT");
  b.u_s_over_kappa = p.real("u_s_over_kappa");
  b.l_s = p.real("l_s");
  b.rupture_buffer = p.integer("rupture_buffer");
  b.cut_at_r_cut = p.boolean("cut_at_r_cut");
  b.repel_bonded = p.boolean("repel_bonded");
  return b;
}

void BellParams::validate(const std::string& key_path) const {
  const Schema& s = schema();
  ParamSet ps;
  auto put = [&](const char* key, ParamValue v) { ps.set(*s.find(key), std::move(v), key_path); };
  put("kappa", kappa);
  put("l_eq", l_eq);
  put("r_cut_factor", r_cut_factor);
  put("k_on", k_on);
  put("k_off", k_off);
  put("r0_kappa_over_kT", r0_kappa_over_kT);
  put("kappa_over_kT", kappa_over_kT);
  put("u_s_over_kappa", u_s_over_kappa);
  put("l_s", l_s);
  put("rupture_buffer", rupture_buffer);
  put("cut_at_r_cut", cut_at_r_cut);
  put("repel_bonded", repel_bonded);
  if (!std::isfinite(r_cut()))
    throw ConfigError(key_path + ".r_cut_factor", fmt::format("{}", r_cut_factor),
                      "r_cut_factor * l_eq finite", "1", "cut-off overflows");
}

// ---------------------------------------------------------------------------------------
// Construction and binding

void BellAdhesion::Chunk::reset() {
  nf = 0;
  nb = 0;
  events.clear();
  energy = tension = length = mid_x = mid_y = 0;
  bonds = formed = broken = pairs = 0;
  bad_a = bad_b = -1;
  bad_value = 0;
}

BellAdhesion::BellAdhesion(const BellParams& params, std::uint64_t seed,
                           const std::string& key_path)
    : params_((params.validate(key_path), params)),
      rates_(params_), repulsion_{params_.u_s_over_kappa * params_.kappa, params_.l_s,
                                  params_.r_cut()},
      rng_rupture_(seed, streams::bond_rupture), rng_formation_(seed, streams::bond_formation),
      key_path_(key_path) {
  repulsion_.prepare();
  philox_key0_ = philox_key0(seed);
  // The batched draws must reproduce CounterRng bit for bit (guards against a change there).
  const std::int32_t b[4] = {0, 1, 5000, 2147483647};
  for (std::uint64_t st : {std::uint64_t(0), std::uint64_t(123456789), std::uint64_t(1) << 40})
    for (std::uint32_t key : {streams::bond_rupture, streams::bond_formation}) {
      double u[4];
      uniform_batch(philox_key0_, key, st, 77, b, 4, u);
      const CounterRng& rng = key == streams::bond_rupture ? rng_rupture_ : rng_formation_;
      for (int q = 0; q < 4; ++q)
        CAPSIM_CHECK(u[q] == rng.uniform(st, pair_entity(77, b[q])),
                     "adhesion 'bell': batched Philox draws differ from CounterRng");
    }
  for (double x = -40.0; x <= 40.0; x += 0.0123) { // repulsion and hazard arguments
    const double ref = std::exp(x);
    CAPSIM_CHECK(std::abs(exp_simd(x) - ref) <= 4.5e-16 * ref,
                 "adhesion 'bell': vectorised exp out of its error bound");
  }
}

void BellAdhesion::Scratch::reserve_pairs(std::size_t n) {
  if (n <= capacity) return;
  capacity = std::max(n, 2 * capacity);
  const std::size_t m = capacity + kSlack;
  for (auto* v : {&jb, &j, &bond, &cell_slot, &free_q, &free_j})
    v->resize(m);
  for (auto* v : {&dx, &dy, &dz, &r2, &h, &row_r2, &free_u})
    v->resize(m);
}

std::size_t BellAdhesion::Scratch::memory_bytes() const {
  std::size_t m = 0;
  for (const auto* v : {&slot, &jb, &j, &bond, &cell_slot, &free_q, &free_j})
    m += v->capacity() * sizeof(std::int32_t);
  for (const auto* v : {&dx, &dy, &dz, &r2, &h, &row_r2, &free_u})
    m += v->capacity() * sizeof(double);
  return m;
}

void BellAdhesion::Chunk::reserve_forces(std::size_t n) {
  grow_to(f_node, n);
  for (auto* v : {&f_x, &f_y, &f_z})
    grow_to(*v, n);
}

void BellAdhesion::Chunk::reserve_bonds(std::size_t n) {
  grow_to(next_b_local, n);
  grow_to(next_b, n);
  grow_to(next_h, n);
}

std::size_t BellAdhesion::Chunk::memory_bytes() const {
  return sizeof(Chunk) +
         (f_node.capacity() + next_b_local.capacity() + next_b.capacity()) * sizeof(std::int32_t) +
         (f_x.capacity() + f_y.capacity() + f_z.capacity() + next_h.capacity()) * sizeof(double) +
         events.capacity() * sizeof(RuptureEvent);
}

namespace {
void check_ids(const ElasticBody& body, std::span<const std::int32_t> ids,
               std::vector<std::int32_t>& local_of) {
  local_of.assign(body.nodes().size(), -1);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const std::int32_t i = ids[k];
    if (i < 0 || static_cast<std::size_t>(i) >= body.nodes().size())
      throw Error(fmt::format("adhesion 'bell': body '{}' lists adhesive node {} but has {} nodes",
                              body.name(), i, body.nodes().size()));
    if (local_of[std::size_t(i)] >= 0)
      throw Error(
          fmt::format("adhesion 'bell': body '{}' lists adhesive node {} twice", body.name(), i));
    local_of[std::size_t(i)] = static_cast<std::int32_t>(k);
  }
}
} // namespace

void BellAdhesion::bind(ElasticBody& a, ElasticBody& b) {
  if (&a == &b)
    throw ConfigError(key_path_ + ".between", a.name(), "two different bodies", "",
                      "an adhesion joins a capsule and a substrate");
  const auto ia = a.adhesive_nodes();
  const auto ib = b.adhesive_nodes();
  check_ids(a, ia, a_local_of_);
  check_ids(b, ib, b_local_of_);
  a_ = &a;
  b_ = &b;
  a_ids_.assign(ia.begin(), ia.end());
  b_ids_.assign(ib.begin(), ib.end());
  b_contiguous_ = detail::is_contiguous(b_ids_.data(), b_ids_.size());
  for (auto* v : {&bond_a_, &bond_b_, &bond_b_local_, &next_a_, &next_b_, &next_b_local_})
    v->clear();
  bond_h_.clear();
  next_h_.clear();
  off_.assign(a_ids_.size() + 1, 0);
  next_count_.assign(a_ids_.size(), 0);
  chunks_.resize(chunk_count(a_ids_.size(), chunk_size));
  scratch_.clear();
  pending_ = false;
  energy_ = mean_tension_ = mean_length_ = 0;
  pairs_in_range_ = bonds_seen_ = 0;
}

// ---------------------------------------------------------------------------------------
// The step

void BellAdhesion::compute_forces(const StepInfo& step) {
  CAPSIM_CHECK(a_ && b_, "adhesion 'bell': compute_forces() before bind()");
  const int nt = resolve_threads(step.threads);
  if (scratch_.size() < static_cast<std::size_t>(nt)) scratch_.resize(std::size_t(nt));
  for (auto& s : scratch_)
    if (s.slot.size() != b_ids_.size() + 1) s.slot.assign(b_ids_.size() + 1, -1);

  const std::int64_t bad = cells_.build(b_->nodes(), b_ids_, params_.r_cut(), kCellSubdivisions);
  if (bad >= 0)
    throw NumericalInstability(step.step, "adhesion", "bell",
                               fmt::format("{} node {}", b_->name(), b_ids_[std::size_t(bad)]),
                               std::numeric_limits<double>::quiet_NaN(), "non-finite position");
  if (!(step.dt > 0) || !std::isfinite(step.dt))
    throw NumericalInstability(step.step, "adhesion", "bell", "StepInfo::dt", step.dt,
                               "time step must be positive and finite");

  // Per-step bound on the formation probability, so that most unbonded pairs decide without
  // exp(): w_f <= w_f at the maximum of log k_f over r in [0, r_cut] (at r - l_eq = s/q,
  // clamped). Inflated by 1e-12 against rounding: a draw u >= bound can never satisfy
  // u < w_f(r), so the decision is exactly the same.
  log_dt_ = std::log(step.dt);
  const double rc = params_.r_cut();
  const double d_star = std::clamp(rates_.s / rates_.q, -params_.l_eq, rc - params_.l_eq);
  w_f_bound_ = std::min(
      1.0, step_probability(rates_.log_formation(params_.l_eq + d_star) + log_dt_) * (1 + 1e-12));
  if (!(w_f_bound_ >= 0)) w_f_bound_ = 1.0; // never: kept so a bound can only widen

  // One thread runs the chunks in order, so it may add the substrate forces at once, in the
  // order the serial pass below would (the same sums, bit for bit); threads buffer them.
  // It adds them to a copy of B's force accumulators, (x, y, z, 0) per adhesive node: one
  // 256-bit add per pair instead of three scalar read-modify-writes; the same additions in the
  // same order, so the copied back forces are the ones the threads' serial pass gives.
  direct_ = nt == 1;
  direct_pos_ = 0;
  NodeSet& bn = b_->nodes();
  if (direct_) {
    b_force_.resize(4 * b_ids_.size());
    soa_to_aos(bn, b_ids_, b_contiguous_, b_force_.data());
  }
  for_each_chunk(a_ids_.size(), chunk_size, nt, [&](std::size_t k, std::size_t b, std::size_t e) {
    process_chunk(chunks_[k], b, e, step, scratch_[std::size_t(omp_get_thread_num())]);
  });
  if (direct_) aos_to_soa(b_force_.data(), b_ids_, b_contiguous_, bn);

  // Serial reductions in chunk order (deterministic).
  for (const Chunk& c : chunks_)
    if (c.bad_a >= 0)
      throw NumericalInstability(step.step, "adhesion", "bell",
                                 c.bad_b >= 0
                                     ? fmt::format("bond {} node {} - {} node {}", a_->name(),
                                                   c.bad_a, b_->name(), c.bad_b)
                                     : fmt::format("{} node {}", a_->name(), c.bad_a),
                                 c.bad_value, "non-finite position or bond length");
  double energy = 0, tension = 0, length = 0, mx = 0, my = 0;
  std::int64_t bonds = 0, formed = 0, broken = 0, pairs = 0;
  std::size_t next_total = 0;
  double* __restrict bfx = bn.fx.data();
  double* __restrict bfy = bn.fy.data();
  double* __restrict bfz = bn.fz.data();
  for (const Chunk& c : chunks_) {
    for (std::size_t k = 0; k < c.nf; ++k) {
      const auto j = static_cast<std::size_t>(c.f_node[k]);
      bfx[j] += c.f_x[k];
      bfy[j] += c.f_y[k];
      bfz[j] += c.f_z[k];
    }
    energy += c.energy;
    tension += c.tension;
    length += c.length;
    mx += c.mid_x;
    my += c.mid_y;
    bonds += c.bonds;
    formed += c.formed;
    broken += c.broken;
    pairs += c.pairs;
    next_total += c.nb;
  }
  energy_ = energy;
  bonds_seen_ = bonds;
  pairs_in_range_ = pairs;
  mean_tension_ = bonds > 0 ? tension / double(bonds) : 0.0;
  mean_length_ = bonds > 0 ? length / double(bonds) : 0.0;
  const double cx = bonds > 0 ? mx / double(bonds) : 0.0;
  const double cy = bonds > 0 ? my / double(bonds) : 0.0;

  CAPSIM_CHECK(!direct_ || direct_pos_ == next_total,
               "adhesion 'bell': next bond list out of step");
  next_a_.resize(next_total); // (direct: already filled; only the size shrinks)
  next_b_.resize(next_total);
  next_b_local_.resize(next_total);
  next_h_.resize(next_total);
  pending_events_.clear();
  std::size_t pos = 0;
  for (std::size_t k = 0; k < chunks_.size(); ++k) {
    const Chunk& c = chunks_[k];
    if (!direct_) {
      const auto nb = std::ptrdiff_t(c.nb), at = std::ptrdiff_t(pos);
      std::copy(c.next_b.begin(), c.next_b.begin() + nb, next_b_.begin() + at);
      std::copy(c.next_b_local.begin(), c.next_b_local.begin() + nb, next_b_local_.begin() + at);
      std::copy(c.next_h.begin(), c.next_h.begin() + nb, next_h_.begin() + at);
      const std::size_t b = k * chunk_size, e = std::min(a_ids_.size(), b + chunk_size);
      for (std::size_t ia = b; ia < e; ++ia)
        for (std::int32_t m = 0; m < next_count_[ia]; ++m)
          next_a_[pos++] = a_ids_[ia];
    } else {
      pos += c.nb;
    }
    for (RuptureEvent ev : c.events) {
      ev.dx -= cx;
      ev.dy -= cy;
      ev.r = std::hypot(ev.dx, ev.dy);
      pending_events_.push_back(ev);
    }
  }
  CAPSIM_CHECK(pos == next_total, "adhesion 'bell': next bond list out of step");
  pending_formed_ = formed;
  pending_broken_ = broken;
  pending_ = true;
}

void BellAdhesion::process_chunk(Chunk& c, std::size_t begin, std::size_t end, const StepInfo& step,
                                 Scratch& scratch) {
  c.reset();
  // Chunk sums kept in registers (a fixed order of additions for a given chunk).
  double energy = 0, length = 0, mid_x = 0, mid_y = 0;
  std::int64_t bonds = 0;
  NodeSet& an = a_->nodes();
  NodeSet& bn = b_->nodes();
  std::int32_t* const slot = scratch.slot.data();
  const double kappa = params_.kappa, l_eq = params_.l_eq, rc = params_.r_cut();
  const double u_s = repulsion_.u_s, l_s = repulsion_.l_s, us_ls = repulsion_.u_s / repulsion_.l_s,
               shift = repulsion_.cached_shift, neg_inv_ls = -1.0 / repulsion_.l_s;
  // Repulsion weight and coefficient u_s/l_s of a bonded pair (repel_bonded false: none).
  const double rep_bonded = params_.repel_bonded ? 1.0 : 0.0, us_ls_bonded = rep_bonded * us_ls;
  const double sens = rates_.s, log_kr_dt0 = rates_.log_k_off + log_dt_; // log k_r dt at l_eq
  const auto st = static_cast<std::uint64_t>(step.step);

  for (std::size_t ia = begin; ia < end; ++ia) {
    const std::int32_t i = a_ids_[ia];
    const double px = an.x[std::size_t(i)], py = an.y[std::size_t(i)], pz = an.z[std::size_t(i)];
    next_count_[ia] = 0;
    if (!std::isfinite(px + py + pz)) {
      c.bad_a = i;
      c.bad_value = px + py + pz;
      continue;
    }
    const auto k0 = static_cast<std::size_t>(off_[ia]), k1 = static_cast<std::size_t>(off_[ia + 1]);
    const std::size_t nbond = k1 - k0;

    // 1. Candidate pairs (r < r_cut) in visit order.
    std::size_t n = 0;
    cells_.for_each_row(px, py, pz, [&](std::size_t s0, std::size_t s1) {
      if (n + (s1 - s0) + kLanes > scratch.capacity) scratch.reserve_pairs(n + (s1 - s0) + kLanes);
      const RowScan scan{cells_.xs(),
                         cells_.ys(),
                         cells_.zs(),
                         cells_.local(),
                         cells_.node(),
                         px,
                         py,
                         pz,
                         rc * rc,
                         scratch.jb.data(),
                         scratch.j.data(),
                         scratch.dx.data(),
                         scratch.dy.data(),
                         scratch.dz.data(),
                         scratch.r2.data(),
                         scratch.cell_slot.data(),
                         scratch.row_r2.data()};
      n = scan(s0, s1, n);
    });
    c.pairs += std::int64_t(n);
    const std::size_t n_pad = (n + kLanes - 1) / kLanes * kLanes;
    std::int32_t* __restrict jbv = scratch.jb.data();
    std::int32_t* __restrict jv = scratch.j.data();
    std::int32_t* __restrict bondv = scratch.bond.data();
    double* __restrict dxv = scratch.dx.data();
    double* __restrict dyv = scratch.dy.data();
    double* __restrict dzv = scratch.dz.data();
    double* __restrict r2v = scratch.r2.data();
    double* __restrict hv = scratch.h.data();
    // Neutral padding: no force, no bond, no energy. Its B local index is the sentinel
    // b_ids_.size(), whose slot stays -1 (the pair loop tells padding lanes by their data, not by
    // q < n: a bound on q makes the compiler split the loop and run the split ends scalar).
    const auto pad_jb = static_cast<std::int32_t>(b_ids_.size());
    for (std::size_t q = n; q < n_pad; ++q) {
      jbv[q] = pad_jb;
      jv[q] = 0;
      dxv[q] = dyv[q] = dzv[q] = r2v[q] = 0.0;
    }

    // 2. Bonds of i -> slot[b local] = bond index within i (reset below).
    for (std::size_t k = k0; k < k1; ++k)
      slot[bond_b_local_[k]] = static_cast<std::int32_t>(k - k0);

    // 3. Forces, statistics and hazards: one SIMD loop over the pairs (blocks of kLanes).
    if (c.nf + n_pad + nbond > c.f_node.size()) c.reserve_forces(c.nf + n_pad + nbond);
    double fx = 0, fy = 0, fz = 0;
    {
      // The force targets (node ids) are only read by the threads' serial pass; one thread adds
      // by local index (step 5).
      if (!direct_) std::copy_n(jv, n, c.f_node.data() + c.nf);
      double* __restrict ox = c.f_x.data() + c.nf;
      double* __restrict oy = c.f_y.data() + c.nf;
      double* __restrict oz = c.f_z.data() + c.nf;
      // i's remaining hazards, gathered for the bonded lanes only (a masked gather).
      const double* __restrict hold = bond_h_.data() + k0;
      // (Bond count and midpoints are summed in step 4, the tension from the lengths at the
      // end: fewer reductions here, fewer registers; this loop is the step's largest part.)
      double e_sum = 0, l_sum = 0;
      // n_pad is a multiple of any vector length up to kLanes: no scalar remainder runs.
#pragma omp simd reduction(+ : fx, fy, fz, e_sum, l_sum)
      for (std::size_t q = 0; q < n_pad; ++q) {
        const bool valid = jbv[q] != pad_jb;
        const std::int32_t bk = slot[jbv[q]]; // (padding: slot[pad_jb] = -1)
        const bool bonded = bk >= 0;
        bondv[q] = bk;
        const double r2 = r2v[q];
        const double r = std::sqrt(r2);
        // -r / l_s without a division: product with 1/l_s plus one residual correction (an FMA
        // gives the exact residual), the correctly rounded quotient but in rare ties.
        const double x0 = r * neg_inv_ls;
        const double e = exp_simd(std::fma(std::fma(x0, l_s, r), neg_inv_ls, x0));
        const double ext = r - l_eq;
        const double f = (bonded ? us_ls_bonded : us_ls) * e - (bonded ? kappa * ext : 0.0);
        const double g = r2 > 0 ? f / r : 0.0; // coincident nodes: no direction, no force
        const double gx = g * dxv[q], gy = g * dyv[q], gz = g * dzv[q];
        fx += gx;
        fy += gy;
        fz += gz;
        ox[q] = -gx;
        oy[q] = -gy;
        oz[q] = -gz;
        e_sum += (valid ? (bonded ? rep_bonded : 1.0) * (u_s * e - shift) : 0.0) +
                 (bonded ? 0.5 * kappa * ext * ext : 0.0);
        l_sum += bonded ? r : 0.0;
        // The bond's remaining hazard after this step (E - H, minus k_r(r) dt).
        const double h_old = bonded ? hold[bk] : 0.0;
        const double dh = hazard_step_simd(log_kr_dt0 + sens * ext);
        hv[q] = h_old - (bonded ? dh : 0.0);
      }
      c.nf += n;
      energy += e_sum;
      length += l_sum;
    }

    // 4. Next bond list of i: matched bonds that survive (visit order), then the bonds
    // stretched beyond r_cut (old order), then new bonds. Branch-free except for events.
    // One thread writes straight into the next bond list at the chunk's final position (chunks
    // run in order; see compute_forces); threads fill per-chunk buffers, concatenated later.
    std::int32_t *nbl, *nbj;
    double* nbh;
    if (direct_) {
      // Grown by a little, not doubled: the lists shrink to the bond count every step and
      // resize() zero-fills what it adds (the capacity still grows geometrically).
      const std::size_t need = direct_pos_ + c.nb + nbond + n + kSlack;
      if (need > next_b_.size()) {
        for (auto* v : {&next_a_, &next_b_, &next_b_local_})
          v->resize(need + 256);
        next_h_.resize(need + 256);
      }
      nbl = next_b_local_.data() + direct_pos_;
      nbj = next_b_.data() + direct_pos_;
      nbh = next_h_.data() + direct_pos_;
    } else {
      if (c.nb + nbond + n + kSlack > c.next_b.size()) c.reserve_bonds(c.nb + nbond + n + kSlack);
      nbl = c.next_b_local.data();
      nbj = c.next_b.data();
      nbh = c.next_h.data();
    }
    const std::size_t nb_begin = c.nb;
    std::size_t nb = c.nb, nfree = 0, matched = 0;
    std::int32_t* __restrict fq = scratch.free_q.data();
    auto rupture = [&](std::size_t q) {
      ++c.broken;
      c.events.push_back(
          {step.step, px - 0.5 * dxv[q], py - 0.5 * dyv[q], 0.0, std::sqrt(r2v[q]), i, jv[q]});
    };
#if CAPSIM_BELL_AVX512
    // 8 pairs at once (n_pad is a multiple of 8; padding lanes are unbonded and not valid):
    // surviving bonds and unbonded pairs compressed in registers, stored as whole vectors.
    // Also: the matched bonds' count and the sums of their midpoints p - d/2.
    const __m256i zero = _mm256_setzero_si256(), lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m512d vpx = _mm512_set1_pd(px), vpy = _mm512_set1_pd(py), half = _mm512_set1_pd(0.5);
    __m512d vmx = _mm512_setzero_pd(), vmy = _mm512_setzero_pd();
    for (std::size_t q0 = 0; q0 < n_pad; q0 += 8) {
      const __m256i bk = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bondv + q0));
      const __m512d hq = _mm512_loadu_pd(hv + q0);
      const std::size_t rem = n - std::min(n, q0);
      const auto valid = static_cast<__mmask8>(rem >= 8 ? 0xFFu : (1u << rem) - 1u);
      const __mmask8 bonded = _mm256_cmpge_epi32_mask(bk, zero);
      const __mmask8 alive = _mm512_cmp_pd_mask(hq, _mm512_setzero_pd(), _CMP_GT_OQ);
      const auto keep = static_cast<__mmask8>(bonded & alive);
      const auto unbonded = static_cast<__mmask8>(valid & ~bonded);
      matched += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(bonded)));
      vmx = _mm512_mask_add_pd(vmx, bonded, vmx,
                               _mm512_fnmadd_pd(half, _mm512_loadu_pd(dxv + q0), vpx));
      vmy = _mm512_mask_add_pd(vmy, bonded, vmy,
                               _mm512_fnmadd_pd(half, _mm512_loadu_pd(dyv + q0), vpy));
      _mm256_storeu_si256(
          reinterpret_cast<__m256i*>(nbl + nb),
          _mm256_maskz_compress_epi32(
              keep, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(jbv + q0))));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(nbj + nb),
                          _mm256_maskz_compress_epi32(
                              keep, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(jv + q0))));
      _mm512_storeu_pd(nbh + nb, _mm512_maskz_compress_pd(keep, hq));
      nb += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(keep)));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(fq + nfree),
                          _mm256_maskz_compress_epi32(
                              unbonded, _mm256_add_epi32(lane, _mm256_set1_epi32(int(q0)))));
      nfree += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(unbonded)));
      if (const auto broke = static_cast<unsigned>(bonded & ~alive)) [[unlikely]] {
        for (unsigned l = 0; l < 8; ++l)
          if (broke & (1u << l)) rupture(q0 + l);
      }
    }
    mid_x += _mm512_reduce_add_pd(vmx);
    mid_y += _mm512_reduce_add_pd(vmy);
#else
    double mx_sum = 0, my_sum = 0;
    for (std::size_t q = 0; q < n; ++q) {
      const bool bonded = bondv[q] >= 0, alive = hv[q] > 0;
      nbl[nb] = jbv[q];
      nbj[nb] = jv[q];
      nbh[nb] = hv[q];
      nb += bonded && alive ? 1 : 0;
      fq[nfree] = static_cast<std::int32_t>(q);
      nfree += bonded ? 0 : 1;
      matched += bonded ? 1 : 0;
      mx_sum += bonded ? std::fma(-0.5, dxv[q], px) : 0.0;
      my_sum += bonded ? std::fma(-0.5, dyv[q], py) : 0.0;
      if (bonded && !alive) [[unlikely]]
        rupture(q);
    }
    mid_x += mx_sum;
    mid_y += my_sum;
#endif
    bonds += std::int64_t(matched);
    if (matched < nbond) [[unlikely]] {
      for (std::size_t q = 0; q < n; ++q)
        if (bondv[q] >= 0) slot[jbv[q]] = -2; // matched
      for (std::size_t k = k0; k < k1; ++k) {
        const std::int32_t jb = bond_b_local_[k], j = bond_b_[k];
        if (slot[jb] == -2) continue;
        // Stretched beyond r_cut (not a candidate pair): spring only.
        const double dx = px - bn.x[std::size_t(j)], dy = py - bn.y[std::size_t(j)],
                     dz = pz - bn.z[std::size_t(j)];
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (!std::isfinite(r2)) {
          c.bad_a = i;
          c.bad_b = j;
          c.bad_value = r2;
          continue;
        }
        const double r = std::sqrt(r2), ext = r - l_eq;
        energy += 0.5 * kappa * ext * ext;
        length += r;
        const double mx = px - 0.5 * dx, my = py - 0.5 * dy;
        mid_x += mx;
        mid_y += my;
        ++bonds;
        const double g = -kappa * ext / r; // r >= r_cut > 0
        fx += g * dx;
        fy += g * dy;
        fz += g * dz;
        c.f_node[c.nf] = j;
        c.f_x[c.nf] = -g * dx;
        c.f_y[c.nf] = -g * dy;
        c.f_z[c.nf] = -g * dz;
        ++c.nf;
        const double h = bond_h_[k] - hazard_step(log_kr_dt0 + sens * ext);
        if (h > 0 && !params_.cut_at_r_cut) {
          nbl[nb] = jb;
          nbj[nb] = j;
          nbh[nb] = h;
          ++nb;
        } else {
          ++c.broken;
          c.events.push_back({step.step, mx, my, 0.0, r, i, j});
        }
      }
    }
    for (std::size_t k = k0; k < k1; ++k)
      slot[bond_b_local_[k]] = -1;

    // 5. Formation: draws for the unbonded pairs only; the bound decides almost all of them.
    if (w_f_bound_ > 0 && nfree > 0) { // (k_on = 0: no draw needed)
      for (std::size_t m = 0; m < nfree; ++m)
        scratch.free_j[m] = jv[fq[m]];
      uniform_batch(philox_key0_, streams::bond_formation, st, i, scratch.free_j.data(), nfree,
                    scratch.free_u.data());
      for (std::size_t m = 0; m < nfree; ++m) {
        const double u = scratch.free_u[m];
        if (!(u < w_f_bound_)) continue;
        const auto q = static_cast<std::size_t>(fq[m]);
        if (u < step_probability(rates_.log_formation(std::sqrt(r2v[q])) + log_dt_)) {
          ++c.formed;
          nbl[nb] = jbv[q];
          nbj[nb] = jv[q];
          nbh[nb] = threshold(rng_rupture_, st, i, jv[q]);
          ++nb;
        }
      }
    }
    c.nb = nb;
    if (direct_) { // (see compute_forces): the pairs [0, n), then bonds beyond r_cut
      add_forces_aos(b_force_.data(), jbv, c.f_x.data(), c.f_y.data(), c.f_z.data(), n);
      for (std::size_t k = n; k < c.nf; ++k) {
        double* a =
            b_force_.data() + 4 * static_cast<std::size_t>(b_local_of_[std::size_t(c.f_node[k])]);
        a[0] += c.f_x[k];
        a[1] += c.f_y[k];
        a[2] += c.f_z[k];
      }
      c.nf = 0;
    }
    an.fx[std::size_t(i)] += fx;
    an.fy[std::size_t(i)] += fy;
    an.fz[std::size_t(i)] += fz;
    next_count_[ia] = static_cast<std::int32_t>(nb - nb_begin);
    if (direct_) std::fill_n(next_a_.data() + direct_pos_ + nb_begin, nb - nb_begin, i);
  }
  if (direct_) direct_pos_ += c.nb;
  c.energy = energy;
  // Sum of kappa (r - l_eq) over the chunk's bonds, from their lengths.
  c.tension = kappa * (length - double(bonds) * l_eq);
  c.length = length;
  c.mid_x = mid_x;
  c.mid_y = mid_y;
  c.bonds = bonds;
}

void BellAdhesion::apply_topology(const StepInfo&) {
  if (!pending_) return;
  bond_a_.swap(next_a_);
  bond_b_.swap(next_b_);
  bond_b_local_.swap(next_b_local_);
  bond_h_.swap(next_h_);
  off_[0] = 0;
  for (std::size_t ia = 0; ia < a_ids_.size(); ++ia)
    off_[ia + 1] = off_[ia] + next_count_[ia];
  formed_step_ = pending_formed_;
  broken_step_ = pending_broken_;
  formed_total_ += pending_formed_;
  broken_total_ += pending_broken_;
  const auto cap = static_cast<std::size_t>(params_.rupture_buffer);
  for (const RuptureEvent& ev : pending_events_) {
    if (events_.size() < cap)
      events_.push_back(ev);
    else
      ++dropped_;
  }
  pending_events_.clear();
  pending_ = false;
}

// ---------------------------------------------------------------------------------------
// Bond-list management

void BellAdhesion::rebuild_offsets() {
  // bond_a_ is grouped by A local index in ascending order.
  std::fill(off_.begin(), off_.end(), 0);
  for (std::int32_t a : bond_a_)
    ++off_[std::size_t(a_local_of_[std::size_t(a)]) + 1];
  for (std::size_t ia = 0; ia < a_ids_.size(); ++ia)
    off_[ia + 1] += off_[ia];
}

void BellAdhesion::evaluate_energy_only() {
  const NodeSet& an = a_->nodes();
  const NodeSet& bn = b_->nodes();
  double e = 0, tension = 0, length = 0;
  std::int64_t pairs = 0;
  if (cells_.build(bn, b_ids_, params_.r_cut(), kCellSubdivisions) >= 0)
    throw Error(fmt::format("adhesion 'bell': non-finite position in body '{}'", b_->name()));
  for (std::int32_t i : a_ids_)
    cells_.for_each_within(an.x[std::size_t(i)], an.y[std::size_t(i)], an.z[std::size_t(i)],
                           [&](std::int32_t, double, double, double, double r2) {
                             ++pairs;
                             e += repulsion_.energy(std::sqrt(r2));
                           });
  for (std::size_t k = 0; k < bond_a_.size(); ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    const double r = std::hypot(an.x[i] - bn.x[j], an.y[i] - bn.y[j], an.z[i] - bn.z[j]);
    e += 0.5 * params_.kappa * (r - params_.l_eq) * (r - params_.l_eq);
    if (!params_.repel_bonded) e -= repulsion_.energy(r); // counted above with the pairs in range
    tension += params_.kappa * (r - params_.l_eq);
    length += r;
  }
  energy_ = e;
  pairs_in_range_ = pairs;
  bonds_seen_ = static_cast<std::int64_t>(bond_a_.size());
  mean_tension_ = bond_a_.empty() ? 0.0 : tension / double(bond_a_.size());
  mean_length_ = bond_a_.empty() ? 0.0 : length / double(bond_a_.size());
}

void BellAdhesion::set_bonds(std::span<const std::int32_t> a_nodes,
                             std::span<const std::int32_t> b_nodes,
                             std::span<const double> hazard_left) {
  CAPSIM_CHECK(a_ && b_, "adhesion 'bell': set_bonds() before bind()");
  if (a_nodes.size() != b_nodes.size())
    throw Error(fmt::format("adhesion 'bell': set_bonds() got {} capsule and {} substrate ids",
                            a_nodes.size(), b_nodes.size()));
  const std::size_t n = a_nodes.size();
  const bool given_h = !hazard_left.empty();
  if (given_h && hazard_left.size() != n)
    throw Error(fmt::format("adhesion 'bell': set_bonds() got {} bonds but {} hazards", n,
                            hazard_left.size()));
  for (std::size_t k = 0; given_h && k < n; ++k)
    if (!(hazard_left[k] > 0) || !std::isfinite(hazard_left[k]))
      throw Error(fmt::format("adhesion 'bell': set_bonds() bond {} has remaining hazard {} "
                              "(must be positive and finite)",
                              k, hazard_left[k]));
  std::vector<std::uint64_t> keys(n);
  std::vector<std::int32_t> count(a_ids_.size() + 1, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::int32_t i = a_nodes[k], j = b_nodes[k];
    const bool ok_a =
        i >= 0 && std::size_t(i) < a_local_of_.size() && a_local_of_[std::size_t(i)] >= 0;
    const bool ok_b =
        j >= 0 && std::size_t(j) < b_local_of_.size() && b_local_of_[std::size_t(j)] >= 0;
    if (!ok_a || !ok_b)
      throw Error(fmt::format("adhesion 'bell': set_bonds() pair {} ({}, {}) is not a pair of "
                              "adhesive nodes of '{}' and '{}'",
                              k, i, j, a_->name(), b_->name()));
    keys[k] = pair_entity(i, j);
    ++count[std::size_t(a_local_of_[std::size_t(i)]) + 1];
  }
  std::sort(keys.begin(), keys.end());
  if (std::adjacent_find(keys.begin(), keys.end()) != keys.end())
    throw Error("adhesion 'bell': set_bonds() lists a pair twice");
  // Stable counting sort by capsule local index (keeps the order within a capsule node).
  for (std::size_t ia = 0; ia < a_ids_.size(); ++ia)
    count[ia + 1] += count[ia];
  bond_a_.assign(n, 0);
  bond_b_.assign(n, 0);
  bond_b_local_.assign(n, 0);
  bond_h_.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto ia = std::size_t(a_local_of_[std::size_t(a_nodes[k])]);
    const auto p = std::size_t(count[ia]++);
    bond_a_[p] = a_nodes[k];
    bond_b_[p] = b_nodes[k];
    bond_b_local_[p] = b_local_of_[std::size_t(b_nodes[k])];
    bond_h_[p] = given_h ? hazard_left[k]
                         : threshold(rng_rupture_, kInitialThresholdStep, a_nodes[k], b_nodes[k]);
  }
  rebuild_offsets();
  pending_ = false;
  evaluate_energy_only();
}

void BellAdhesion::form_all_bonds() {
  CAPSIM_CHECK(a_ && b_, "adhesion 'bell': form_all_bonds() before bind()");
  const NodeSet& an = a_->nodes();
  if (cells_.build(b_->nodes(), b_ids_, params_.r_cut(), kCellSubdivisions) >= 0)
    throw Error("adhesion 'bell': form_all_bonds(): non-finite substrate position");
  std::vector<std::int32_t> a, b;
  for (std::int32_t i : a_ids_)
    cells_.for_each_within(an.x[std::size_t(i)], an.y[std::size_t(i)], an.z[std::size_t(i)],
                           [&](std::int32_t jb, double, double, double, double) {
                             a.push_back(i);
                             b.push_back(b_ids_[std::size_t(jb)]);
                           });
  set_bonds(a, b);
}

void BellAdhesion::save_state(StateWriter& out) const {
  CAPSIM_CHECK(!pending_, "adhesion 'bell': save_state between compute_forces and apply_topology");
  out.put("bond_a", bond_a_);
  out.put("bond_b", bond_b_);
  out.put("bond_hazard_left", bond_h_);
  const std::size_t ne = events_.size();
  std::vector<std::int64_t> step(ne);
  std::vector<double> geo(4 * ne);
  std::vector<std::int32_t> nodes(2 * ne);
  for (std::size_t k = 0; k < ne; ++k) {
    const RuptureEvent& e = events_[k];
    step[k] = e.step;
    geo[4 * k] = e.dx;
    geo[4 * k + 1] = e.dy;
    geo[4 * k + 2] = e.r;
    geo[4 * k + 3] = e.length;
    nodes[2 * k] = e.a_node;
    nodes[2 * k + 1] = e.b_node;
  }
  out.put("event_step", step);
  out.put("event_geometry", geo);
  out.put("event_nodes", nodes);
  const std::int64_t counters[9] = {dropped_,         formed_step_,    broken_step_,
                                    formed_total_,    broken_total_,   formed_observed_,
                                    broken_observed_, pairs_in_range_, bonds_seen_};
  out.put("counters", std::span<const std::int64_t>(counters));
  const double obs[3] = {energy_, mean_tension_, mean_length_};
  out.put("observables", std::span<const double>(obs));
}

void BellAdhesion::load_state(StateReader& in) {
  CAPSIM_CHECK(a_ && b_, "adhesion 'bell': load_state before bind");
  // At most one bond per pair of adhesive nodes.
  const std::size_t max_bonds = a_ids_.size() * b_ids_.size();
  std::vector<std::int32_t> a, b;
  std::vector<double> h;
  in.get_resize("bond_a", a, max_bonds);
  b.resize(a.size());
  h.resize(a.size());
  in.get("bond_b", b);
  in.get("bond_hazard_left", h);
  try {
    set_bonds(a, b, h); // validates nodes, duplicates and hazards
  } catch (const CheckpointError&) {
    throw;
  } catch (const Error& e) {
    in.fail(e.what());
  }
  std::vector<std::int64_t> step;
  std::vector<double> geo;
  std::vector<std::int32_t> nodes;
  in.get_resize("event_step", step, static_cast<std::size_t>(params_.rupture_buffer));
  geo.resize(4 * step.size());
  nodes.resize(2 * step.size());
  in.get("event_geometry", geo);
  in.get("event_nodes", nodes);
  events_.resize(step.size());
  for (std::size_t k = 0; k < step.size(); ++k)
    events_[k] = {step[k],        geo[4 * k],   geo[4 * k + 1],  geo[4 * k + 2],
                  geo[4 * k + 3], nodes[2 * k], nodes[2 * k + 1]};
  std::int64_t c[9];
  in.get("counters", std::span<std::int64_t>(c));
  dropped_ = c[0];
  formed_step_ = c[1];
  broken_step_ = c[2];
  formed_total_ = c[3];
  broken_total_ = c[4];
  formed_observed_ = c[5];
  broken_observed_ = c[6];
  pairs_in_range_ = c[7];
  bonds_seen_ = c[8];
  double obs[3];
  in.get("observables", std::span<double>(obs));
  energy_ = obs[0]; // set_bonds evaluated them at the restored positions; keep the saved ones
  mean_tension_ = obs[1];
  mean_length_ = obs[2];
}

void BellAdhesion::drain_ruptures(std::vector<RuptureEvent>& out) {
  out.insert(out.end(), events_.begin(), events_.end());
  events_.clear();
}

void BellAdhesion::drain_events(EventTable& out) {
  out.stream = "ruptures";
  out.columns = {"step [dt]",   "dx [dx]",          "dy [dx]",           "r [dx]",
                 "length [dx]", "capsule_node [1]", "substrate_node [1]"};
  out.rows.clear();
  out.rows.reserve(events_.size() * out.columns.size());
  for (const RuptureEvent& e : events_)
    out.rows.insert(out.rows.end(), {double(e.step), e.dx, e.dy, e.r, e.length, double(e.a_node),
                                     double(e.b_node)});
  events_.clear();
}

void BellAdhesion::snapshot(EventTable& out) const {
  out.stream = "bond_state";
  out.columns = {
      "dx [dx]",   "dy [dx]", "r [dx]",           "length [dx]",       "tension [m*dx/dt^2]",
      "kr_dt [1]", "w_r [1]", "capsule_node [1]", "substrate_node [1]"};
  out.rows.clear();
  const NodeSet& an = a_->nodes();
  const NodeSet& bn = b_->nodes();
  const std::size_t nb = bond_a_.size();
  double cx = 0, cy = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    cx += 0.5 * (an.x[i] + bn.x[j]);
    cy += 0.5 * (an.y[i] + bn.y[j]);
  }
  if (nb > 0) {
    cx /= double(nb);
    cy /= double(nb);
  }
  out.rows.reserve(nb * out.columns.size());
  for (std::size_t k = 0; k < nb; ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    const double dx = 0.5 * (an.x[i] + bn.x[j]) - cx, dy = 0.5 * (an.y[i] + bn.y[j]) - cy;
    const double len = std::sqrt((an.x[i] - bn.x[j]) * (an.x[i] - bn.x[j]) +
                                 (an.y[i] - bn.y[j]) * (an.y[i] - bn.y[j]) +
                                 (an.z[i] - bn.z[j]) * (an.z[i] - bn.z[j]));
    const double log_kr_dt = rates_.log_rupture(len) + log_dt_;
    out.rows.insert(out.rows.end(),
                    {dx, dy, std::hypot(dx, dy), len, params_.kappa * (len - params_.l_eq),
                     std::exp(log_kr_dt), step_probability(log_kr_dt), double(i), double(j)});
  }
}

// ---------------------------------------------------------------------------------------
// Reporting

void BellAdhesion::report(GroupReport& report, const Units& units) const {
  const BellParams& p = params_;
  report.ok("k_off*dt", p.k_off, "off-rate of an unstressed Bell bond per fluid step (eq. 4)");
  const std::string on_meaning = "on-rate of an unstressed Bell bond per fluid step (eq. 5)";
  if (p.k_on > 0.05 || p.k_off > 0.05)
    report.warn("k_on*dt", p.k_on, on_meaning,
                "k*dt > 0.05: the per-step probability 1-exp(-k dt) differs from k dt by more "
                "than 2.5%, so the bound fraction follows w_f/(w_f+w_r), not k_f/(k_f+k_r)");
  else
    report.ok("k_on*dt", p.k_on, on_meaning);
  if (p.k_off > 0)
    report.ok("k_on/k_off", p.k_on / p.k_off, "ratio of on- and off-rate (paper: 60 .. 250)");
  report.ok("k_off [1/s]", units.rate_per_s(p.k_off), "off-rate in physical units");
  const double kT = p.kappa / p.kappa_over_kT; // [m dx^2/dt^2]
  report.ok("kappa/kT", p.kappa_over_kT,
            fmt::format("1/dx^2, sets detailed balance (eq. 5); thermal bond fluctuation "
                        "sqrt(kT/kappa) = {:.3g} dx",
                        1.0 / std::sqrt(p.kappa_over_kT)));
  report.ok("r0", p.r0_kappa_over_kT / p.kappa_over_kT,
            fmt::format("Bell reactive compliance r0 = (r0 kappa/kT)/(kappa/kT) [dx] = {:.3g} m",
                        units.length_m(p.r0_kappa_over_kT / p.kappa_over_kT)));
  report.ok("T_implied", units.force_N(kT) * units.dx() / k_boltzmann,
            "temperature [K] implied by kappa and kappa/kT in these units");
  report.ok("u_s/kappa", p.u_s_over_kappa, "repulsion strength [dx^2] (eq. 3; paper 14.4)");
}

void BellAdhesion::observe(Observables& out) const {
  out.add("bonds", "1", double(bond_count()));
  out.add("bonds_formed", "1", double(formed_total_ - formed_observed_));
  out.add("bonds_broken", "1", double(broken_total_ - broken_observed_));
  formed_observed_ = formed_total_;
  broken_observed_ = broken_total_;
  out.add("bonds_formed_total", "1", double(formed_total_));
  out.add("bonds_broken_total", "1", double(broken_total_));
  out.add("pairs_in_range", "1", double(pairs_in_range_));
  out.add("mean_bond_tension", "m*dx/dt^2", mean_tension_);
  out.add("mean_bond_length", "dx", mean_length_);
  out.add("energy", "m*dx^2/dt^2", energy_);
  out.add("ruptures_dropped", "1", double(dropped_));
}

std::size_t BellAdhesion::memory_bytes() const {
  std::size_t m = sizeof(*this) + cells_.memory_bytes();
  for (const auto* v : {&a_ids_, &b_ids_, &a_local_of_, &b_local_of_, &bond_a_, &bond_b_,
                        &bond_b_local_, &off_, &next_a_, &next_b_, &next_b_local_, &next_count_})
    m += v->capacity() * sizeof(std::int32_t);
  m += (bond_h_.capacity() + next_h_.capacity() + b_force_.capacity()) * sizeof(double);
  for (const Chunk& c : chunks_)
    m += c.memory_bytes();
  for (const Scratch& s : scratch_)
    m += s.memory_bytes();
  m += (events_.capacity() + pending_events_.capacity()) * sizeof(RuptureEvent);
  return m;
}

} // namespace capsim::adhesion
