// Bell-model adhesion: see capsim/adhesion/bell.hpp for the model and its parameters, and
// BellBond there for eqs. 2-6 of one pair. This file runs them over all pairs in a step.
//
// One step (compute_forces), per capsule node i (process_node), in fixed chunks of capsule
// nodes; the kernels are in bell_kernels.hpp:
//   1. candidate pairs (r < r_cut) from the cell list (cells of edge r_cut/2), in cell-slot
//      order (scan_row);
//   2. mark i's bonds in a per-thread slot array indexed by substrate-local index;
//   3. one SIMD loop over the pairs (evaluate_pairs): each pair's bond, repulsion (eq. 3),
//      spring for a bond (eq. 2), the forces on i and on the substrate nodes, the energy, and
//      each bond's remaining hazard after this step's k_r(r) dt (eq. 4);
//   4. next bond list of i: bonds whose remaining hazard is still > 0 (partition_pairs);
//      ruptures are the rare exception; bonds stretched beyond r_cut (not a candidate pair)
//      take a scalar path (stretched_bonds);
//   5. unbonded pairs only: formation draws (batched CounterRng), a bound rejects almost all
//      of them before w_f (eqs. 5-6); a new bond draws its threshold E = -log u (form_bonds).
// Then, serially and in chunk order: add the substrate forces (at once, in the same order,
// when one thread runs the chunks), concatenate the next bond list, reduce energies and
// counters. Every draw is a pure function of (pair, step), so decisions never depend on the
// thread count; every sum runs in chunk order, so neither do the forces.
#include <capsim/adhesion/bell.hpp>

#include "bell_detail.hpp"
#include "bell_kernels.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/units.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace capsim::adhesion {

using bell_kernels::kLanes;
using bell_kernels::kSlack;

using bell_detail::grow_to;
using bell_detail::hazard_step_exact;
using bell_detail::kCellSubdivisions;
using bell_detail::kInitialThresholdStep;
using bell_detail::pair_entity;
using bell_detail::threshold;

namespace {
constexpr double k_boltzmann = 1.380649e-23; // J/K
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
    sc.choice("bond_reference", "paper", {"paper", "tether"},
              "paper: U = kappa/2 (r - l_eq)^2 from birth (eq. 2 as written); tether: born "
              "unstressed, rest length = its length at formation; force, energy and k_r use "
              "r - r_formed, k_f = k_on");
    sc.integer("max_bonds_per_node", 0, 0, 1000000, "bonds",
               "most bonds per capsule node and per substrate node (0: no limit); competing "
               "formations are granted earliest event time first");
    sc.integer("neighbour_interval", 1, 1, 1000000, "steps",
               "steps between candidate-pair searches (1: every step); in between unbonded "
               "pairs outside the list are not seen (bonds always act)");
    sc.real("neighbour_skin", 0.0, 0.0, inf, "dx",
            "with neighbour_interval > 1: the list holds pairs within r_cut + skin and is "
            "renewed early once a node moved > skin/2 (no pair missed); 0: frozen list");
    sc.integer("decision_interval", 1, 1, 1000000, "steps",
               "formation/rupture decided at steps t with t % N == 0: w_f = 1 - exp(-k_f N dt), "
               "rupture by the hazard integrated over the N steps; forces every step");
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
  b.bond_reference =
      p.text("bond_reference") == "tether" ? BondReference::tether : BondReference::paper;
  b.max_bonds_per_node = p.integer("max_bonds_per_node");
  b.neighbour_interval = p.integer("neighbour_interval");
  b.neighbour_skin = p.real("neighbour_skin");
  b.decision_interval = p.integer("decision_interval");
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
  put("bond_reference", std::string(bond_reference == BondReference::tether ? "tether" : "paper"));
  put("max_bonds_per_node", max_bonds_per_node);
  put("neighbour_interval", neighbour_interval);
  put("neighbour_skin", neighbour_skin);
  put("decision_interval", decision_interval);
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
    : params_((params.validate(key_path), params)), physics_(params_),
      rng_rupture_(seed, streams::bond_rupture), rng_formation_(seed, streams::bond_formation),
      key_path_(key_path) {}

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
         events.capacity() * sizeof(RuptureEvent) +
         (next_l0.capacity() + next_tau.capacity()) * sizeof(double) + next_fresh.capacity() +
         (nl_off.capacity() + nl_jb.capacity()) * sizeof(std::int32_t);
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
  check_ids(a, ia, a_local_of_);
  check_ids(b, b.adhesive_nodes(), b_local_of_);
  const PeriodicBox& box = period();
  const double skin = params_.neighbour_interval > 1 ? params_.neighbour_skin : 0.0;
  for (int d = 0; d < 3; ++d) {
    if (!box.periodic(d)) continue;
    const double half = 0.5 * box.length[d];
    if (!(params_.r_cut() <= half))
      throw ConfigError(key_path_ + ".r_cut_factor", fmt::format("{}", params_.r_cut_factor),
                        fmt::format("r_cut = r_cut_factor * l_eq <= {} (half the period)", half),
                        "1", "the periodic box is too small for a unique minimum image");
    if (!(params_.r_cut() + skin <= half))
      throw ConfigError(key_path_ + ".neighbour_skin", fmt::format("{}", skin),
                        fmt::format("r_cut + neighbour_skin <= {} (half the period)", half), "dx",
                        "the periodic box is too small for a unique minimum image");
  }
  // One copy of each site of B in a periodic box (pair_search.hpp: one_copy_per_site).
  const std::vector<std::int32_t> ib = one_copy_per_site(b.nodes(), b.adhesive_nodes(), box);
  check_ids(b, ib, b_local_of_);
  cells_.set_period(box);
  a_ = &a;
  b_ = &b;
  a_ids_.assign(ia.begin(), ia.end());
  b_ids_.assign(ib.begin(), ib.end());
  b_contiguous_ = detail::is_contiguous(b_ids_.data(), b_ids_.size());
  for (auto* v : {&bond_a_, &bond_b_, &bond_b_local_, &next_a_, &next_b_, &next_b_local_})
    v->clear();
  bond_h_.clear();
  next_h_.clear();
  bond_l0_.clear();
  next_l0_.clear();
  nl_step_ = -1;
  nl_ref_.clear();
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

  if (!(step.dt > 0) || !std::isfinite(step.dt))
    throw NumericalInstability(step.step, "adhesion", "bell", "StepInfo::dt", step.dt,
                               "time step must be positive and finite");
  if (!params_.paper_schedule()) { // model options: the scalar step (src/bell_options.cpp)
    compute_forces_options(step, nt);
    return;
  }
  build_cells(step.step, params_.r_cut());

  // Per-step bound on the formation probability, so that most unbonded pairs decide without
  // exp(): w_f <= w_f at the maximum of log k_f over r in [0, r_cut] (at r - l_eq = s/q,
  // clamped). Inflated by 1e-12 against rounding: a draw u >= bound can never satisfy
  // u < w_f(r), so the decision is exactly the same.
  log_dt_ = std::log(step.dt);
  const double rc = params_.r_cut();
  const double d_star = std::clamp(physics_.s / physics_.q, -params_.l_eq, rc - params_.l_eq);
  w_f_bound_ = std::min(
      1.0, step_probability(physics_.log_formation(params_.l_eq + d_star) + log_dt_) * (1 + 1e-12));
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
    bell_kernels::soa_to_aos(bn, b_ids_, b_contiguous_, b_force_.data());
  }
  for_each_chunk(a_ids_.size(), chunk_size, nt, [&](std::size_t k, std::size_t b, std::size_t e) {
    process_chunk(chunks_[k], b, e, step, scratch_[std::size_t(omp_get_thread_num())]);
  });
  if (direct_) bell_kernels::aos_to_soa(b_force_.data(), b_ids_, b_contiguous_, bn);

  // Serial reductions in chunk order (deterministic).
  throw_if_bad(step.step);
  const StepTotals tot = reduce_chunks();
  const std::size_t next_total = tot.next_total;
  const double cx = tot.cx, cy = tot.cy;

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
    queue_events(c, cx, cy);
  }
  CAPSIM_CHECK(pos == next_total, "adhesion 'bell': next bond list out of step");
  pending_formed_ = tot.formed;
  pending_broken_ = tot.broken;
  pending_ = true;
}

// The chunks' substrate forces (those not added directly) and sums, in chunk order; sets the
// step's energy, bond and pair counts and means.
BellAdhesion::StepTotals BellAdhesion::reduce_chunks() {
  NodeSet& bn = b_->nodes();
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
  return {formed, broken, next_total, bonds > 0 ? mx / double(bonds) : 0.0,
          bonds > 0 ? my / double(bonds) : 0.0};
}

void BellAdhesion::build_cells(std::int64_t step, double cutoff) {
  const std::int64_t bad = cells_.build(b_->nodes(), b_ids_, cutoff, kCellSubdivisions);
  if (bad >= 0)
    throw NumericalInstability(step, "adhesion", "bell",
                               fmt::format("{} node {}", b_->name(), b_ids_[std::size_t(bad)]),
                               std::numeric_limits<double>::quiet_NaN(), "non-finite position");
}

void BellAdhesion::throw_if_bad(std::int64_t step) const {
  for (const Chunk& c : chunks_)
    if (c.bad_a >= 0)
      throw NumericalInstability(step, "adhesion", "bell",
                                 c.bad_b >= 0
                                     ? fmt::format("bond {} node {} - {} node {}", a_->name(),
                                                   c.bad_a, b_->name(), c.bad_b)
                                     : fmt::format("{} node {}", a_->name(), c.bad_a),
                                 c.bad_value, "non-finite position or bond length");
}

void BellAdhesion::queue_events(const Chunk& c, double cx, double cy) {
  for (RuptureEvent ev : c.events) {
    ev.dx -= cx;
    ev.dy -= cy;
    ev.r = std::hypot(ev.dx, ev.dy);
    pending_events_.push_back(ev);
  }
}

// Sums of one chunk, in a fixed order of additions for a given chunk.
struct BellAdhesion::ChunkSums {
  double energy = 0, length = 0, mid_x = 0, mid_y = 0;
  std::int64_t bonds = 0;
};

// One capsule node's share of a step: where it is, its bonds [k0, k1) in the bond list, its
// candidate pairs (in the thread's scratch), the force on it and its next bonds.
struct BellAdhesion::NodeStep {
  Chunk& c;
  Scratch& scratch;
  const bell_kernels::PairLaw& law;
  ChunkSums& sums;
  std::int64_t step;
  std::size_t ia; // local index of the capsule node
  std::int32_t i; // its node id
  double px, py, pz;
  std::size_t k0, k1;
  std::size_t n = 0, n_pad = 0;  // candidate pairs, padded to a multiple of kLanes
  double fx = 0, fy = 0, fz = 0; // force on i
  // Next bond list of i (B local index, node, remaining hazard), written from index nb_begin.
  std::int32_t *next_jb = nullptr, *next_j = nullptr;
  double* next_h = nullptr;
  std::size_t nb_begin = 0, nb = 0;
  std::size_t nfree = 0; // unbonded pairs, indices in scratch.free_q
};

inline bell_kernels::PairArrays BellAdhesion::Scratch::pairs() {
  return {jb.data(), j.data(),  bond.data(), dx.data(),        dy.data(),
          dz.data(), r2.data(), h.data(),    cell_slot.data(), row_r2.data()};
}

// 1. Candidate pairs (r < r_cut) of capsule node i in visit order, padded with neutral pairs.
[[gnu::always_inline]] inline void BellAdhesion::find_candidates(NodeStep& ns) {
  Scratch& scratch = ns.scratch;
  const double rc = params_.r_cut();
  std::size_t n = 0;
  // (qx, qy, qz): i in the image of the scanned cells, so the pairs' distance vectors are
  // minimum images.
  cells_.for_each_row(
      ns.px, ns.py, ns.pz, [&](std::size_t s0, std::size_t s1, double qx, double qy, double qz) {
        if (n + (s1 - s0) + kLanes > scratch.capacity)
          scratch.reserve_pairs(n + (s1 - s0) + kLanes);
        n = bell_kernels::scan_row(cells_, qx, qy, qz, rc * rc, s0, s1, n, scratch.pairs());
      });
  ns.c.pairs += std::int64_t(n);
  ns.n = n;
  ns.n_pad = (n + kLanes - 1) / kLanes * kLanes;
  bell_kernels::pad_pairs(scratch.pairs(), n, ns.n_pad, static_cast<std::int32_t>(b_ids_.size()));
}

// 2.-3. i's bonds marked by substrate-local index; forces, energy and hazards of all pairs.
[[gnu::always_inline]] inline void BellAdhesion::pair_forces(NodeStep& ns) {
  Chunk& c = ns.c;
  std::int32_t* const slot = ns.scratch.slot.data();
  for (std::size_t k = ns.k0; k < ns.k1; ++k) // (reset in next_bonds)
    slot[bond_b_local_[k]] = static_cast<std::int32_t>(k - ns.k0);
  const std::size_t nbond = ns.k1 - ns.k0;
  if (c.nf + ns.n_pad + nbond > c.f_node.size()) c.reserve_forces(c.nf + ns.n_pad + nbond);
  const bell_kernels::PairArrays p = ns.scratch.pairs();
  // The force targets (node ids) are only read by the threads' serial pass; one thread adds
  // by local index (process_node).
  if (!direct_) std::copy_n(p.j, ns.n, c.f_node.data() + c.nf);
  const bell_kernels::PairTotals t = bell_kernels::evaluate_pairs(
      ns.law, slot, bond_h_.data() + ns.k0, p, ns.n_pad, static_cast<std::int32_t>(b_ids_.size()),
      c.f_x.data() + c.nf, c.f_y.data() + c.nf, c.f_z.data() + c.nf);
  ns.fx = t.fx;
  ns.fy = t.fy;
  ns.fz = t.fz;
  c.nf += ns.n;
  ns.sums.energy += t.energy;
  ns.sums.length += t.length;
}

// 4. Next bond list of i: matched bonds that survive (visit order), then the bonds stretched
// beyond r_cut (old order); new bonds follow in form_bonds(). One thread writes straight into
// the next bond list at the chunk's final position (chunks run in order; see compute_forces);
// threads fill per-chunk buffers, concatenated later.
[[gnu::always_inline]] inline void BellAdhesion::next_bonds(NodeStep& ns) {
  Chunk& c = ns.c;
  const std::size_t nbond = ns.k1 - ns.k0, n = ns.n;
  if (direct_) {
    // Grown by a little, not doubled: the lists shrink to the bond count every step and
    // resize() zero-fills what it adds (the capacity still grows geometrically).
    const std::size_t need = direct_pos_ + c.nb + nbond + n + kSlack;
    if (need > next_b_.size()) {
      for (auto* v : {&next_a_, &next_b_, &next_b_local_})
        v->resize(need + 256);
      next_h_.resize(need + 256);
    }
    ns.next_jb = next_b_local_.data() + direct_pos_;
    ns.next_j = next_b_.data() + direct_pos_;
    ns.next_h = next_h_.data() + direct_pos_;
  } else {
    if (c.nb + nbond + n + kSlack > c.next_b.size()) c.reserve_bonds(c.nb + nbond + n + kSlack);
    ns.next_jb = c.next_b_local.data();
    ns.next_j = c.next_b.data();
    ns.next_h = c.next_h.data();
  }
  ns.nb_begin = c.nb;
  const bell_kernels::PairArrays p = ns.scratch.pairs();
  // (Captures copies, not ns: its fields then stay in registers.)
  const auto rupture = [&c, p, step = ns.step, px = ns.px, py = ns.py, i = ns.i](std::size_t q) {
    ++c.broken;
    c.events.push_back(
        {step, px - 0.5 * p.dx[q], py - 0.5 * p.dy[q], 0.0, std::sqrt(p.r2[q]), i, p.j[q]});
  };
  const bell_kernels::Partition part = bell_kernels::partition_pairs(
      p, n, ns.n_pad, ns.px, ns.py, ns.next_jb + c.nb, ns.next_j + c.nb, ns.next_h + c.nb,
      ns.scratch.free_q.data(), rupture);
  ns.nb = c.nb + part.kept;
  ns.nfree = part.free;
  ns.sums.mid_x += part.mid_x;
  ns.sums.mid_y += part.mid_y;
  ns.sums.bonds += std::int64_t(part.matched);
  std::int32_t* const slot = ns.scratch.slot.data();
  if (part.matched < nbond) [[unlikely]] {
    for (std::size_t q = 0; q < n; ++q)
      if (p.bond[q] >= 0) slot[p.jb[q]] = -2; // matched
    stretched_bonds(ns);
  }
  for (std::size_t k = ns.k0; k < ns.k1; ++k)
    slot[bond_b_local_[k]] = -1;
}

// The bonds of i that are not candidate pairs (stretched beyond r_cut; slot not -2): their
// spring (eq. 2, no repulsion beyond r_cut) and hazard (eq. 4) one at a time.
[[gnu::always_inline]] inline void BellAdhesion::stretched_bonds(NodeStep& ns) {
  Chunk& c = ns.c;
  const NodeSet& bn = b_->nodes();
  const std::int32_t* const slot = ns.scratch.slot.data();
  const double kappa = params_.kappa, l_eq = params_.l_eq;
  for (std::size_t k = ns.k0; k < ns.k1; ++k) {
    const std::int32_t jb = bond_b_local_[k], j = bond_b_[k];
    if (slot[jb] == -2) continue;
    double dx = ns.px - bn.x[std::size_t(j)], dy = ns.py - bn.y[std::size_t(j)],
           dz = ns.pz - bn.z[std::size_t(j)];
    minimum_image(period(), dx, dy, dz);
    const double r2 = dx * dx + dy * dy + dz * dz;
    if (!std::isfinite(r2)) {
      c.bad_a = ns.i;
      c.bad_b = j;
      c.bad_value = r2;
      continue;
    }
    const double r = std::sqrt(r2), ext = r - l_eq;
    ns.sums.energy += 0.5 * kappa * ext * ext;
    ns.sums.length += r;
    const double mx = ns.px - 0.5 * dx, my = ns.py - 0.5 * dy;
    ns.sums.mid_x += mx;
    ns.sums.mid_y += my;
    ++ns.sums.bonds;
    const double g = -kappa * ext / r; // r >= r_cut > 0
    ns.fx += g * dx;
    ns.fy += g * dy;
    ns.fz += g * dz;
    c.f_node[c.nf] = j;
    c.f_x[c.nf] = -g * dx;
    c.f_y[c.nf] = -g * dy;
    c.f_z[c.nf] = -g * dz;
    ++c.nf;
    const double h = bond_h_[k] - hazard_step_exact(ns.law.log_kr_dt0 + ns.law.sens * ext);
    if (h > 0 && !params_.cut_at_r_cut) {
      ns.next_jb[ns.nb] = jb;
      ns.next_j[ns.nb] = j;
      ns.next_h[ns.nb] = h;
      ++ns.nb;
    } else {
      ++c.broken;
      c.events.push_back({ns.step, mx, my, 0.0, r, ns.i, j});
    }
  }
}

// 5. Formation (eqs. 5-6): draws for the unbonded pairs only; the per-step bound w_f_bound_
// decides almost all of them without evaluating w_f.
[[gnu::always_inline]] inline void BellAdhesion::form_bonds(NodeStep& ns) {
  if (!(w_f_bound_ > 0) || ns.nfree == 0) return; // (k_on = 0: no draw needed)
  Scratch& scratch = ns.scratch;
  const bell_kernels::PairArrays p = scratch.pairs();
  const std::int32_t* const fq = scratch.free_q.data();
  const auto st = static_cast<std::uint64_t>(ns.step);
  for (std::size_t m = 0; m < ns.nfree; ++m)
    scratch.free_j[m] = p.j[fq[m]];
  rng_formation_.uniform_batch(st, static_cast<std::uint32_t>(ns.i),
                               reinterpret_cast<const std::uint32_t*>(scratch.free_j.data()),
                               ns.nfree, scratch.free_u.data());
  for (std::size_t m = 0; m < ns.nfree; ++m) {
    const double u = scratch.free_u[m];
    if (!(u < w_f_bound_)) continue;
    const auto q = static_cast<std::size_t>(fq[m]);
    if (u < step_probability(physics_.log_formation(std::sqrt(p.r2[q])) + log_dt_)) {
      ++ns.c.formed;
      ns.next_jb[ns.nb] = p.jb[q];
      ns.next_j[ns.nb] = p.j[q];
      ns.next_h[ns.nb] = threshold(rng_rupture_, st, ns.i, p.j[q]);
      ++ns.nb;
    }
  }
}

void BellAdhesion::process_node(Chunk& c, Scratch& scratch, const bell_kernels::PairLaw& law,
                                ChunkSums& sums, std::int64_t step, std::size_t ia) {
  const std::int32_t i = a_ids_[ia];
  NodeSet& an = a_->nodes();
  const double px = an.x[std::size_t(i)], py = an.y[std::size_t(i)], pz = an.z[std::size_t(i)];
  next_count_[ia] = 0;
  if (!std::isfinite(px + py + pz)) {
    c.bad_a = i;
    c.bad_value = px + py + pz;
    return;
  }
  // (A local whose address never escapes: its fields stay in registers.)
  NodeStep ns{c,
              scratch,
              law,
              sums,
              step,
              ia,
              i,
              px,
              py,
              pz,
              std::size_t(off_[ia]),
              std::size_t(off_[ia + 1])};
  find_candidates(ns);
  pair_forces(ns);
  next_bonds(ns);
  form_bonds(ns);
  c.nb = ns.nb;
  if (direct_) { // (see compute_forces): the pairs [0, n), then bonds beyond r_cut
    bell_kernels::add_forces_aos(b_force_.data(), ns.scratch.jb.data(), c.f_x.data(), c.f_y.data(),
                                 c.f_z.data(), ns.n);
    for (std::size_t k = ns.n; k < c.nf; ++k) {
      double* a =
          b_force_.data() + 4 * static_cast<std::size_t>(b_local_of_[std::size_t(c.f_node[k])]);
      a[0] += c.f_x[k];
      a[1] += c.f_y[k];
      a[2] += c.f_z[k];
    }
    c.nf = 0;
  }
  an.fx[std::size_t(ns.i)] += ns.fx;
  an.fy[std::size_t(ns.i)] += ns.fy;
  an.fz[std::size_t(ns.i)] += ns.fz;
  const std::size_t added = ns.nb - ns.nb_begin;
  next_count_[ns.ia] = static_cast<std::int32_t>(added);
  if (direct_) std::fill_n(next_a_.data() + direct_pos_ + ns.nb_begin, added, ns.i);
}

void BellAdhesion::process_chunk(Chunk& c, std::size_t begin, std::size_t end, const StepInfo& step,
                                 Scratch& scratch) {
  c.reset();
  ChunkSums sums;
  const bell_kernels::PairLaw law(physics_, params_.repel_bonded, log_dt_);
  for (std::size_t ia = begin; ia < end; ++ia)
    process_node(c, scratch, law, sums, step.step, ia);
  if (direct_) direct_pos_ += c.nb;
  c.energy = sums.energy;
  // Sum of kappa (r - l_eq) over the chunk's bonds, from their lengths.
  c.tension = params_.kappa * (sums.length - double(sums.bonds) * params_.l_eq);
  c.length = sums.length;
  c.mid_x = sums.mid_x;
  c.mid_y = sums.mid_y;
  c.bonds = sums.bonds;
}

void BellAdhesion::apply_topology(const StepInfo&) {
  if (!pending_) return;
  bond_a_.swap(next_a_);
  bond_b_.swap(next_b_);
  bond_b_local_.swap(next_b_local_);
  bond_h_.swap(next_h_);
  bond_l0_.swap(next_l0_); // (tether only; both empty otherwise)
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
                             e += physics_.repulsion.energy(std::sqrt(r2));
                           });
  for (std::size_t k = 0; k < bond_a_.size(); ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    const double r = std::hypot(an.x[i] - bn.x[j], an.y[i] - bn.y[j], an.z[i] - bn.z[j]);
    const double rest = rest_length(k);
    e += 0.5 * params_.kappa * (r - rest) * (r - rest);
    if (!params_.repel_bonded)
      e -= physics_.repulsion.energy(r); // counted above with the pairs in range
    tension += params_.kappa * (r - rest);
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
                             std::span<const double> hazard_left,
                             std::span<const double> rest_length) {
  CAPSIM_CHECK(a_ && b_, "adhesion 'bell': set_bonds() before bind()");
  if (a_nodes.size() != b_nodes.size())
    throw Error(fmt::format("adhesion 'bell': set_bonds() got {} capsule and {} substrate ids",
                            a_nodes.size(), b_nodes.size()));
  const std::size_t n = a_nodes.size();
  const bool given_h = !hazard_left.empty();
  if (given_h && hazard_left.size() != n)
    throw Error(fmt::format("adhesion 'bell': set_bonds() got {} bonds but {} hazards", n,
                            hazard_left.size()));
  // Between two decisions (decision_interval > 1) a used-up hazard waits for the next one.
  const bool h_positive = params_.decision_interval == 1;
  for (std::size_t k = 0; given_h && k < n; ++k)
    if (!(hazard_left[k] > 0 || !h_positive) || !std::isfinite(hazard_left[k]))
      throw Error(fmt::format("adhesion 'bell': set_bonds() bond {} has remaining hazard {} "
                              "(must be {}finite)",
                              k, hazard_left[k], h_positive ? "positive and " : ""));
  const bool tether = params_.bond_reference == BondReference::tether;
  if (!rest_length.empty() && (!tether || rest_length.size() != n))
    throw Error(fmt::format("adhesion 'bell': set_bonds() got {} rest lengths for {} bonds{}",
                            rest_length.size(), n,
                            tether ? "" : " (only bond_reference tether has them)"));
  for (std::size_t k = 0; k < rest_length.size(); ++k)
    if (!(rest_length[k] >= 0) || !std::isfinite(rest_length[k]))
      throw Error(fmt::format("adhesion 'bell': set_bonds() bond {} has rest length {} (must "
                              "be finite and >= 0)",
                              k, rest_length[k]));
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
  bond_l0_.assign(tether ? n : 0, 0.0);
  const NodeSet& an = a_->nodes();
  const NodeSet& bn = b_->nodes();
  for (std::size_t k = 0; k < n; ++k) {
    const auto ia = std::size_t(a_local_of_[std::size_t(a_nodes[k])]);
    const auto p = std::size_t(count[ia]++);
    bond_a_[p] = a_nodes[k];
    bond_b_[p] = b_nodes[k];
    bond_b_local_[p] = b_local_of_[std::size_t(b_nodes[k])];
    bond_h_[p] = given_h ? hazard_left[k]
                         : threshold(rng_rupture_, kInitialThresholdStep, a_nodes[k], b_nodes[k]);
    if (tether) { // given, or born now at the present length
      const auto i = std::size_t(a_nodes[k]), j = std::size_t(b_nodes[k]);
      double dx = an.x[i] - bn.x[j], dy = an.y[i] - bn.y[j], dz = an.z[i] - bn.z[j];
      minimum_image(period(), dx, dy, dz);
      bond_l0_[p] = !rest_length.empty() ? rest_length[k] : std::hypot(dx, dy, dz);
    }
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
  if (params_.bond_reference == BondReference::tether) out.put("bond_rest_length", bond_l0_);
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
  save_options_state(out);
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
  std::vector<double> l0;
  if (params_.bond_reference == BondReference::tether) {
    l0.resize(a.size());
    in.get("bond_rest_length", l0);
  }
  try {
    set_bonds(a, b, h, l0); // validates nodes, duplicates, hazards and rest lengths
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
  load_options_state(in);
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
  const PeriodicBox& box = period();
  // The substrate node's image next to the capsule node (itself without a period).
  const auto anchor = [&](std::size_t i, std::size_t j, double& bx, double& by, double& bz) {
    bx = image_of(an.x[i], bn.x[j], box.length[0]);
    by = image_of(an.y[i], bn.y[j], box.length[1]);
    bz = image_of(an.z[i], bn.z[j], box.length[2]);
  };
  double cx = 0, cy = 0;
  for (std::size_t k = 0; k < nb; ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    double bx, by, bz;
    anchor(i, j, bx, by, bz);
    cx += 0.5 * (an.x[i] + bx);
    cy += 0.5 * (an.y[i] + by);
  }
  if (nb > 0) {
    cx /= double(nb);
    cy /= double(nb);
  }
  out.rows.reserve(nb * out.columns.size());
  for (std::size_t k = 0; k < nb; ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    double bx, by, bz;
    anchor(i, j, bx, by, bz);
    const double dx = 0.5 * (an.x[i] + bx) - cx, dy = 0.5 * (an.y[i] + by) - cy;
    const double len = std::sqrt((an.x[i] - bx) * (an.x[i] - bx) + (an.y[i] - by) * (an.y[i] - by) +
                                 (an.z[i] - bz) * (an.z[i] - bz));
    const double rest = rest_length(k); // (l_eq, or a tether's length at formation)
    const double log_kr_dt = physics_.log_k_off + physics_.s * (len - rest) + log_dt_; // eq. 4
    out.rows.insert(out.rows.end(),
                    {dx, dy, std::hypot(dx, dy), len, params_.kappa * (len - rest),
                     std::exp(log_kr_dt), step_probability(log_kr_dt), double(i), double(j)});
  }
}

BellContact BellAdhesion::contact() const {
  BellContact m;
  if (!a_ || !b_ || bond_a_.empty()) return m;
  const NodeSet& an = a_->nodes();
  const NodeSet& bn = b_->nodes();
  const std::size_t nb = bond_a_.size();
  const PeriodicBox& box = period();
  // Contact centre: mean substrate anchor (each bond once), the anchor's image next to its
  // capsule node (so that the centre follows the capsule across a periodic seam).
  for (std::size_t k = 0; k < nb; ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    m.cx += image_of(an.x[i], bn.x[j], box.length[0]);
    m.cy += image_of(an.y[i], bn.y[j], box.length[1]);
    m.cz += image_of(an.z[i], bn.z[j], box.length[2]);
  }
  m.bonds = std::int64_t(nb);
  m.cx /= double(nb);
  m.cy /= double(nb);
  m.cz /= double(nb);
  // Radius: the distinct bonded capsule nodes (bonds are grouped by capsule node).
  double sum2 = 0, max2 = 0;
  for (std::size_t ia = 0; ia < a_ids_.size(); ++ia) {
    if (off_[ia + 1] == off_[ia]) continue;
    const auto i = std::size_t(a_ids_[ia]);
    const double d2 = (an.x[i] - m.cx) * (an.x[i] - m.cx) + (an.y[i] - m.cy) * (an.y[i] - m.cy);
    sum2 += d2;
    max2 = std::max(max2, d2);
    ++m.bonded_nodes;
  }
  m.radius_rms = std::sqrt(sum2 / double(m.bonded_nodes));
  m.radius_max = std::sqrt(max2);
  // Tension moment about +y through the centre, stretch of the rear and front bonds.
  for (std::size_t k = 0; k < nb; ++k) {
    const auto i = std::size_t(bond_a_[k]), j = std::size_t(bond_b_[k]);
    double dx = an.x[i] - bn.x[j], dy = an.y[i] - bn.y[j], dz = an.z[i] - bn.z[j];
    minimum_image(box, dx, dy, dz);
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz), ext = r - rest_length(k);
    const double g = r > 0 ? -params_.kappa * ext / r : 0.0; // spring force on i along d
    m.tension_moment += (an.z[i] - m.cz) * (g * dx) - (an.x[i] - m.cx) * (g * dz);
    if (an.x[i] < m.cx) {
      ++m.rear;
      m.stretch_rear += ext;
    } else if (an.x[i] > m.cx) {
      ++m.front;
      m.stretch_front += ext;
    }
  }
  if (m.rear > 0) m.stretch_rear /= double(m.rear);
  if (m.front > 0) m.stretch_front /= double(m.front);
  return m;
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
  const BellContact m = contact();
  out.add("contact_x", "dx", m.cx);
  out.add("contact_y", "dx", m.cy);
  out.add("contact_z", "dx", m.cz);
  out.add("contact_radius_rms", "dx", m.radius_rms);
  out.add("contact_radius_max", "dx", m.radius_max);
  out.add("bonded_capsule_nodes", "1", double(m.bonded_nodes));
  out.add("tension_moment_y", "m*dx^2/dt^2", m.tension_moment);
  out.add("bonds_rear", "1", double(m.rear));
  out.add("bonds_front", "1", double(m.front));
  out.add("mean_stretch_rear", "dx", m.stretch_rear);
  out.add("mean_stretch_front", "dx", m.stretch_front);
}

std::size_t BellAdhesion::memory_bytes() const {
  std::size_t m = sizeof(*this) + cells_.memory_bytes();
  for (const auto* v : {&a_ids_, &b_ids_, &a_local_of_, &b_local_of_, &bond_a_, &bond_b_,
                        &bond_b_local_, &off_, &next_a_, &next_b_, &next_b_local_, &next_count_})
    m += v->capacity() * sizeof(std::int32_t);
  m += (bond_h_.capacity() + next_h_.capacity() + b_force_.capacity() + bond_l0_.capacity() +
        next_l0_.capacity() + nl_ref_.capacity()) *
       sizeof(double);
  m += (count_a_.capacity() + count_b_.capacity()) * sizeof(std::int32_t) +
       formations_.capacity() * sizeof(Formation);
  for (const Chunk& c : chunks_)
    m += c.memory_bytes();
  for (const Scratch& s : scratch_)
    m += s.memory_bytes();
  m += (events_.capacity() + pending_events_.capacity()) * sizeof(RuptureEvent);
  return m;
}

} // namespace capsim::adhesion
