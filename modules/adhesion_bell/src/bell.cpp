// Bell-model adhesion: see capsim/adhesion/bell.hpp for the model and its parameters.
//
// One step (compute_forces), per capsule node i, in fixed chunks of capsule nodes:
//   1. mark i's bonds in a per-thread slot array indexed by substrate-local index;
//   2. visit i's candidate pairs (cell list, r < r_cut): repulsion; if bonded, spring force
//      and a rupture draw; if not, a formation draw; matched bonds are flagged;
//   3. visit i's bonds that were not matched (stretched beyond r_cut): spring + rupture draw;
//   4. add the summed force to node i; record the opposite forces on substrate nodes.
// Then, serially and in chunk order: add the substrate forces, concatenate the next bond list,
// reduce energies and counters. Every draw is a pure function of (pair, step), so decisions
// never depend on the thread count; every sum runs in chunk order, so neither do the forces.
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/units.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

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
// word 0 is common to both streams, key word 1 (the stream) is per pair. Bit-identical to
// CounterRng::uniform (checked at construction).
constexpr std::uint32_t kPhiloxM0 = 0xD2511F53u, kPhiloxM1 = 0xCD9E8D57u;
constexpr std::uint32_t kPhiloxW0 = 0x9E3779B9u, kPhiloxW1 = 0xBB67AE85u;

std::uint32_t philox_key0(std::uint64_t seed) { // = CounterRng's key word 0
  return static_cast<std::uint32_t>(seed) ^ (static_cast<std::uint32_t>(seed >> 32) * 0x9E3779B9u);
}

void uniform_batch(std::uint32_t key0, const std::uint32_t* __restrict key1, std::uint64_t step,
                   std::int32_t a_node, const std::int32_t* __restrict b, std::size_t n,
                   double* __restrict u) {
  const auto s0 = static_cast<std::uint32_t>(step), s1 = static_cast<std::uint32_t>(step >> 32);
  const auto a = static_cast<std::uint32_t>(a_node);
#pragma omp simd
  for (std::size_t q = 0; q < n; ++q) {
    std::uint32_t c0 = s0, c1 = s1, c2 = static_cast<std::uint32_t>(b[q]), c3 = a;
    std::uint32_t k0 = key0, k1 = key1[q];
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
// exp(x) for the repulsion, x = -r/l_s in [-r_cut/l_s, 0]: Cody-Waite reduction
// x = n ln2 + t, |t| <= ln2/2, degree-13 Taylor polynomial of e^t (truncation < 1e-17
// relative), times 2^n built from the exponent bits. Plain arithmetic, so a loop over pairs
// runs on SIMD lanes; within 2 ulp of std::exp for |x| < 700 (checked at construction).
inline double exp_simd(double x) {
  constexpr double log2e = 1.4426950408889634074, ln2_hi = 6.93147180369123816490e-01,
                   ln2_lo = 1.90821492927058770002e-10, shifter = 0x1.8p52;
  x = std::max(x, -700.0);
  const double nd = (x * log2e + shifter) - shifter; // round to nearest
  const double t = (x - nd * ln2_hi) - nd * ln2_lo;
  double p = 1.0 / 6227020800.0;
  p = p * t + 1.0 / 479001600.0;
  p = p * t + 1.0 / 39916800.0;
  p = p * t + 1.0 / 3628800.0;
  p = p * t + 1.0 / 362880.0;
  p = p * t + 1.0 / 40320.0;
  p = p * t + 1.0 / 5040.0;
  p = p * t + 1.0 / 720.0;
  p = p * t + 1.0 / 120.0;
  p = p * t + 1.0 / 24.0;
  p = p * t + 1.0 / 6.0;
  p = p * t + 0.5;
  p = p * t + 1.0;
  p = p * t + 1.0;
  const auto bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(nd) + 1023) << 52;
  double scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}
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
  if (!std::isfinite(r_cut()))
    throw ConfigError(key_path + ".r_cut_factor", fmt::format("{}", r_cut_factor),
                      "r_cut_factor * l_eq finite", "1", "cut-off overflows");
}

// ---------------------------------------------------------------------------------------
// Construction and binding

void BellAdhesion::Chunk::reset() {
  b_force.clear();
  next_b_local.clear();
  next_b.clear();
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
  const std::uint32_t keys[4] = {streams::bond_rupture, streams::bond_formation,
                                 streams::bond_rupture, streams::bond_formation};
  const std::int32_t b[4] = {0, 1, 5000, 2147483647};
  for (std::uint64_t st : {std::uint64_t(0), std::uint64_t(123456789), std::uint64_t(1) << 40}) {
    double u[4];
    uniform_batch(philox_key0_, keys, st, 77, b, 4, u);
    for (int q = 0; q < 4; ++q) {
      const CounterRng& rng = keys[q] == streams::bond_rupture ? rng_rupture_ : rng_formation_;
      CAPSIM_CHECK(u[q] == rng.uniform(st, pair_entity(77, b[q])),
                   "adhesion 'bell': batched Philox draws differ from CounterRng");
    }
  }
  for (double x = -40.0; x <= 0.0; x += 0.0123) {
    const double ref = std::exp(x);
    CAPSIM_CHECK(std::abs(exp_simd(x) - ref) <= 4.5e-16 * ref,
                 "adhesion 'bell': vectorised exp out of its error bound");
  }
}

void BellAdhesion::Scratch::resize_pairs(std::size_t n) {
  for (auto* v : {&jb, &j})
    v->resize(n);
  key1.resize(n);
  for (auto* v : {&dx, &dy, &dz, &r2, &u, &r, &e_rep, &g})
    v->resize(n);
}

std::size_t BellAdhesion::Scratch::memory_bytes() const {
  return (slot.capacity() + jb.capacity() + j.capacity() + key1.capacity()) * sizeof(std::int32_t) +
         (dx.capacity() + dy.capacity() + dz.capacity() + r2.capacity() + u.capacity() +
          r.capacity() + e_rep.capacity() + g.capacity()) *
             sizeof(double);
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
  for (auto* v : {&bond_a_, &bond_b_, &bond_b_local_, &next_a_, &next_b_, &next_b_local_})
    v->clear();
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
    if (s.slot.size() != b_ids_.size()) s.slot.assign(b_ids_.size(), -1);

  const std::int64_t bad = cells_.build(b_->nodes(), b_ids_, params_.r_cut());
  if (bad >= 0)
    throw NumericalInstability(step.step, "adhesion", "bell",
                               fmt::format("{} node {}", b_->name(), b_ids_[std::size_t(bad)]),
                               std::numeric_limits<double>::quiet_NaN(), "non-finite position");
  if (!(step.dt > 0) || !std::isfinite(step.dt))
    throw NumericalInstability(step.step, "adhesion", "bell", "StepInfo::dt", step.dt,
                               "time step must be positive and finite");

  // Per-step bounds on the probabilities, so that most pairs decide without exp(): inside
  // r_cut, w_r <= w_r(r_cut) (k_r grows with r) and w_f <= w_f at the maximum of log k_f over
  // r in [0, r_cut] (at r - l_eq = s/q, clamped). Inflated by 1e-12 against rounding: a
  // draw u >= bound can never satisfy u < w(r), so the decision is exactly the same.
  log_dt_ = std::log(step.dt);
  const double rc = params_.r_cut();
  w_r_bound_ = std::min(1.0, step_probability(rates_.log_rupture(rc) + log_dt_) * (1 + 1e-12));
  const double d_star = std::clamp(rates_.s / rates_.q, -params_.l_eq, rc - params_.l_eq);
  w_f_bound_ = std::min(
      1.0, step_probability(rates_.log_formation(params_.l_eq + d_star) + log_dt_) * (1 + 1e-12));
  if (!(w_f_bound_ >= 0)) w_f_bound_ = 1.0; // never: kept so a bound can only widen

  for_each_chunk(a_ids_.size(), chunk_size, nt, [&](std::size_t k, std::size_t b, std::size_t e) {
    process_chunk(chunks_[k], b, e, step, scratch_[std::size_t(omp_get_thread_num())]);
  });

  // Serial reductions in chunk order (deterministic).
  for (const Chunk& c : chunks_)
    if (c.bad_a >= 0)
      throw NumericalInstability(step.step, "adhesion", "bell",
                                 c.bad_b >= 0
                                     ? fmt::format("bond {} node {} - {} node {}", a_->name(),
                                                   c.bad_a, b_->name(), c.bad_b)
                                     : fmt::format("{} node {}", a_->name(), c.bad_a),
                                 c.bad_value, "non-finite position or bond length");
  NodeSet& bn = b_->nodes();
  double energy = 0, tension = 0, length = 0, mx = 0, my = 0;
  std::int64_t bonds = 0, formed = 0, broken = 0, pairs = 0;
  std::size_t next_total = 0;
  for (const Chunk& c : chunks_) {
    c.b_force.scatter(bn);
    energy += c.energy;
    tension += c.tension;
    length += c.length;
    mx += c.mid_x;
    my += c.mid_y;
    bonds += c.bonds;
    formed += c.formed;
    broken += c.broken;
    pairs += c.pairs;
    next_total += c.next_b.size();
  }
  energy_ = energy;
  bonds_seen_ = bonds;
  pairs_in_range_ = pairs;
  mean_tension_ = bonds > 0 ? tension / double(bonds) : 0.0;
  mean_length_ = bonds > 0 ? length / double(bonds) : 0.0;
  const double cx = bonds > 0 ? mx / double(bonds) : 0.0;
  const double cy = bonds > 0 ? my / double(bonds) : 0.0;

  next_a_.resize(next_total);
  next_b_.resize(next_total);
  next_b_local_.resize(next_total);
  pending_events_.clear();
  std::size_t pos = 0;
  for (std::size_t k = 0; k < chunks_.size(); ++k) {
    const Chunk& c = chunks_[k];
    std::copy(c.next_b.begin(), c.next_b.end(), next_b_.begin() + std::ptrdiff_t(pos));
    std::copy(c.next_b_local.begin(), c.next_b_local.end(),
              next_b_local_.begin() + std::ptrdiff_t(pos));
    const std::size_t b = k * chunk_size, e = std::min(a_ids_.size(), b + chunk_size);
    for (std::size_t ia = b; ia < e; ++ia)
      for (std::int32_t m = 0; m < next_count_[ia]; ++m)
        next_a_[pos++] = a_ids_[ia];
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
  // Chunk sums kept in registers (same order of additions as accumulating into c directly).
  double energy = 0, tension = 0, length = 0, mid_x = 0, mid_y = 0;
  std::int64_t bonds = 0;
  NodeSet& an = a_->nodes();
  const NodeSet& bn = b_->nodes();
  std::int32_t* slot = scratch.slot.data();
  const double kappa = params_.kappa, l_eq = params_.l_eq;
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
    for (std::size_t k = k0; k < k1; ++k)
      slot[bond_b_local_[k]] = static_cast<std::int32_t>(k);

    double fx = 0, fy = 0, fz = 0;
    std::int32_t kept = 0;
    auto keep = [&](std::int32_t jb, std::int32_t j) __attribute__((always_inline)) {
      c.next_b_local.push_back(jb);
      c.next_b.push_back(j);
      ++kept;
    };
    // A bond of length r along d = x_i - x_j: energy, statistics, rupture draw. Returns the
    // spring's -dU/dr (positive pushes the nodes apart).
    auto bond = [&](std::int32_t jb, std::int32_t j, double r, double dx, double dy, bool in_range,
                    double u) __attribute__((always_inline)) {
      const double ext = r - l_eq;
      energy += 0.5 * kappa * ext * ext;
      tension += kappa * ext;
      length += r;
      const double mx = px - 0.5 * dx, my = py - 0.5 * dy;
      mid_x += mx;
      mid_y += my;
      ++bonds;
      // Inside r_cut the bound decides most draws; beyond it w_r is evaluated every time.
      const bool breaks =
          (!in_range || u < w_r_bound_) && u < step_probability(rates_.log_rupture(r) + log_dt_);
      if (breaks) {
        ++c.broken;
        c.events.push_back({step.step, mx, my, 0.0, r, i, j});
      } else {
        keep(jb, j);
      }
      return -kappa * ext;
    };

    // Candidate pairs in visit order, then every pair's draw in one SIMD batch (rupture
    // stream for a bond, formation stream otherwise: the same numbers as drawing one by one),
    // then the decisions and forces in visit order.
    std::size_t n = 0;
    cells_.for_each_within(px, py, pz,
                           [&](std::int32_t jb, double dx, double dy, double dz, double r2) {
                             if (n == scratch.jb.size())
                               scratch.resize_pairs(std::max<std::size_t>(64, 2 * n));
                             scratch.jb[n] = jb;
                             scratch.dx[n] = dx;
                             scratch.dy[n] = dy;
                             scratch.dz[n] = dz;
                             scratch.r2[n] = r2;
                             ++n;
                           });
    c.pairs += std::int64_t(n);
    for (std::size_t q = 0; q < n; ++q) {
      const std::int32_t jb = scratch.jb[q];
      scratch.j[q] = b_ids_[std::size_t(jb)];
      scratch.key1[q] = slot[jb] >= 0 ? streams::bond_rupture : streams::bond_formation;
    }
    uniform_batch(philox_key0_, scratch.key1.data(), st, i, scratch.j.data(), n, scratch.u.data());
    {
      // Distance, repulsion (one exp: ExpRepulsion::eval_inside) and the pair's total
      // -dU/dr / r (repulsion, plus the spring for a bond): SIMD over the pairs.
      const double u_s = repulsion_.u_s, l_s = repulsion_.l_s,
                   us_ls = repulsion_.u_s / repulsion_.l_s, shift = repulsion_.cached_shift;
      const double* __restrict r2v = scratch.r2.data();
      const std::uint32_t* __restrict key = scratch.key1.data();
      double* __restrict rv = scratch.r.data();
      double* __restrict ev = scratch.e_rep.data();
      double* __restrict gv = scratch.g.data();
#pragma omp simd
      for (std::size_t q = 0; q < n; ++q) {
        const double r = std::sqrt(r2v[q]);
        const double e = exp_simd(-r / l_s);
        double f = us_ls * e;
        if (key[q] == streams::bond_rupture) f += -kappa * (r - l_eq);
        rv[q] = r;
        ev[q] = u_s * e - shift;
        gv[q] = r2v[q] > 0 ? f / r : 0.0;
      }
    }
    const std::size_t at = c.b_force.grow(n);
    std::size_t pushed = at;
    for (std::size_t q = 0; q < n; ++q) {
      const std::int32_t jb = scratch.jb[q], j = scratch.j[q];
      const double r = scratch.r[q], u = scratch.u[q];
      energy += scratch.e_rep[q];
      if (slot[jb] >= 0) {
        slot[jb] = -2; // matched: this bond is handled here
        bond(jb, j, r, scratch.dx[q], scratch.dy[q], true, u);
      } else if (w_f_bound_ > 0) { // (k_on = 0: no draw needed)
        if (u < w_f_bound_ && u < step_probability(rates_.log_formation(r) + log_dt_)) {
          ++c.formed;
          keep(jb, j);
        }
      }
      if (scratch.r2[q] > 0) { // coincident nodes: no direction, no force
        const double g = scratch.g[q], gx = g * scratch.dx[q], gy = g * scratch.dy[q],
                     gz = g * scratch.dz[q];
        fx += gx;
        fy += gy;
        fz += gz;
        c.b_force.node[pushed] = j;
        c.b_force.fx[pushed] = -gx;
        c.b_force.fy[pushed] = -gy;
        c.b_force.fz[pushed] = -gz;
        ++pushed;
      }
    }
    c.b_force.truncate(pushed);

    // Bonds stretched beyond r_cut (not visited above).
    for (std::size_t k = k0; k < k1; ++k) {
      const std::int32_t jb = bond_b_local_[k];
      if (slot[jb] == -2) {
        slot[jb] = -1;
        continue;
      }
      slot[jb] = -1;
      const std::int32_t j = bond_b_[k];
      const double dx = px - bn.x[std::size_t(j)], dy = py - bn.y[std::size_t(j)],
                   dz = pz - bn.z[std::size_t(j)];
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (!std::isfinite(r2)) {
        c.bad_a = i;
        c.bad_b = j;
        c.bad_value = r2;
        continue;
      }
      const double r = std::sqrt(r2);
      const double f = bond(jb, j, r, dx, dy, false, rng_rupture_.uniform(st, pair_entity(i, j)));
      const double g = f / r; // r >= r_cut > 0
      fx += g * dx;
      fy += g * dy;
      fz += g * dz;
      c.b_force.push(j, -g * dx, -g * dy, -g * dz);
    }
    an.fx[std::size_t(i)] += fx;
    an.fy[std::size_t(i)] += fy;
    an.fz[std::size_t(i)] += fz;
    next_count_[ia] = kept;
  }
  c.energy = energy;
  c.tension = tension;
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
  if (cells_.build(bn, b_ids_, params_.r_cut()) >= 0)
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
                             std::span<const std::int32_t> b_nodes) {
  CAPSIM_CHECK(a_ && b_, "adhesion 'bell': set_bonds() before bind()");
  if (a_nodes.size() != b_nodes.size())
    throw Error(fmt::format("adhesion 'bell': set_bonds() got {} capsule and {} substrate ids",
                            a_nodes.size(), b_nodes.size()));
  const std::size_t n = a_nodes.size();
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
  for (std::size_t k = 0; k < n; ++k) {
    const auto ia = std::size_t(a_local_of_[std::size_t(a_nodes[k])]);
    const auto p = std::size_t(count[ia]++);
    bond_a_[p] = a_nodes[k];
    bond_b_[p] = b_nodes[k];
    bond_b_local_[p] = b_local_of_[std::size_t(b_nodes[k])];
  }
  rebuild_offsets();
  pending_ = false;
  evaluate_energy_only();
}

void BellAdhesion::form_all_bonds() {
  CAPSIM_CHECK(a_ && b_, "adhesion 'bell': form_all_bonds() before bind()");
  const NodeSet& an = a_->nodes();
  if (cells_.build(b_->nodes(), b_ids_, params_.r_cut()) >= 0)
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
  for (const Chunk& c : chunks_)
    m += sizeof(Chunk) + c.b_force.memory_bytes() +
         (c.next_b.capacity() + c.next_b_local.capacity()) * sizeof(std::int32_t) +
         c.events.capacity() * sizeof(RuptureEvent);
  for (const Scratch& s : scratch_)
    m += s.memory_bytes();
  m += (events_.capacity() + pending_events_.capacity()) * sizeof(RuptureEvent);
  return m;
}

} // namespace capsim::adhesion
