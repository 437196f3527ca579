// Bell adhesion with the model options the paper leaves open (bond_reference tether,
// max_bonds_per_node, neighbour_interval / neighbour_skin, decision_interval; see
// capsim/adhesion/bell.hpp and docs/modules/adhesion_bell.md, "Model options"). With every
// option at its default the step runs the vectorised pair loop of src/bell.cpp instead.
//
// One step (compute_forces_options), per capsule node in the same fixed chunks as src/bell.cpp:
//   0. serially: is this a decision step (t % decision_interval == 0); is the candidate-pair
//      list due (neighbour_interval steps since it was built, or a node moved more than
//      neighbour_skin/2 since then): then the cell list is built with r_cut + skin;
//   1. per chunk, when due: the list of each capsule node (substrate nodes within the reach);
//   2. the listed unbonded pairs within r_cut: repulsion (eq. 3); at a decision step, formation
//      with w_f = 1 - exp(-k_f N dt) (k_f of eq. 5, or k_on for a tether); a new bond draws its
//      threshold E and records its event time tau = -log(1 - u)/k_f in the decision window;
//   3. every bond of the node, listed or not: spring from its rest length (eq. 2), repulsion
//      within r_cut (with repel_bonded), hazard h -= k_r(stretch) dt every step (eq. 4); at a
//      decision step it breaks if h <= 0 (or, with cut_at_r_cut, r >= r_cut);
// then serially, in chunk order: the substrate forces, the sums, with max_bonds_per_node the
// formations granted in order of (tau, capsule node, substrate node) while both nodes are
// below the limit, and the next bond list. Random numbers are those of src/bell.cpp (pure
// functions of pair and step) and every sum runs in chunk order: results do not depend on the
// thread count.
#include <capsim/adhesion/bell.hpp>

#include "bell_detail.hpp"

#include <capsim/core/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace capsim::adhesion {

using bell_detail::grow_to;
using bell_detail::hazard_step_exact;
using bell_detail::pair_entity;
using bell_detail::threshold;

bool BellAdhesion::neighbours_stale(std::int64_t step) const {
  if (params_.neighbour_interval <= 1 || nl_step_ < 0 || step < nl_step_ ||
      step - nl_step_ >= params_.neighbour_interval)
    return true;
  if (!(params_.neighbour_skin > 0)) return false; // frozen until the next search
  // Verlet's rule: a pair beyond r_cut + skin at the search comes within r_cut only after one
  // of its nodes has moved more than skin/2.
  const double lim2 = 0.25 * params_.neighbour_skin * params_.neighbour_skin;
  const NodeSet& an = a_->nodes();
  const NodeSet& bn = b_->nodes();
  std::size_t k = 0;
  for (const auto& [nodes, ids] : {std::pair{&an, &a_ids_}, std::pair{&bn, &b_ids_}})
    for (const std::int32_t id : *ids) {
      const auto i = std::size_t(id);
      const double dx = nodes->x[i] - nl_ref_[k], dy = nodes->y[i] - nl_ref_[k + 1],
                   dz = nodes->z[i] - nl_ref_[k + 2];
      k += 3;
      if (!(dx * dx + dy * dy + dz * dz <= lim2)) return true; // (NaN: renew, then report)
    }
  return false;
}

void BellAdhesion::build_neighbours(Chunk& c, std::size_t begin, std::size_t end) {
  const NodeSet& an = a_->nodes();
  c.nl_off.assign(end - begin + 1, 0);
  c.nl_jb.clear();
  for (std::size_t ia = begin; ia < end; ++ia) {
    const auto i = std::size_t(a_ids_[ia]);
    if (std::isfinite(an.x[i] + an.y[i] + an.z[i]))
      cells_.for_each_within(
          an.x[i], an.y[i], an.z[i],
          [&](std::int32_t jb, double, double, double, double) { c.nl_jb.push_back(jb); });
    c.nl_off[ia - begin + 1] = static_cast<std::int32_t>(c.nl_jb.size());
  }
}

void BellAdhesion::compute_forces_options(const StepInfo& step, int threads) {
  const std::int64_t t = step.step;
  const BellParams& p = params_;
  decide_ = t % p.decision_interval == 0;
  log_dt_ = std::log(step.dt);
  log_decision_dt_ = std::log(double(p.decision_interval) * step.dt);
  renew_ = neighbours_stale(t);
  if (renew_) {
    const bool listed = p.neighbour_interval > 1;
    build_cells(t, p.r_cut() + (listed ? p.neighbour_skin : 0.0));
    nl_step_ = t;
    nl_ref_.clear();
    if (listed && p.neighbour_skin > 0)
      for (const auto& [nodes, ids] :
           {std::pair{&a_->nodes(), &a_ids_}, std::pair{&b_->nodes(), &b_ids_}})
        for (const std::int32_t id : *ids)
          nl_ref_.insert(nl_ref_.end(), {nodes->x[std::size_t(id)], nodes->y[std::size_t(id)],
                                         nodes->z[std::size_t(id)]});
  }
  direct_ = false;
  for_each_chunk(
      a_ids_.size(), chunk_size, threads, [&](std::size_t k, std::size_t b, std::size_t e) {
        process_chunk_options(chunks_[k], b, e, t, scratch_[std::size_t(omp_get_thread_num())]);
      });
  throw_if_bad(t);
  if (p.max_bonds_per_node > 0 && decide_) refuse_over_limit();

  // Serial pass in chunk order: substrate forces, sums, the next bond list.
  const StepTotals tot = reduce_chunks();

  const bool tether = p.bond_reference == BondReference::tether;
  next_a_.resize(tot.next_total);
  next_b_.resize(tot.next_total);
  next_b_local_.resize(tot.next_total);
  next_h_.resize(tot.next_total);
  next_l0_.resize(tether ? tot.next_total : 0);
  pending_events_.clear();
  std::size_t pos = 0;
  for (std::size_t k = 0; k < chunks_.size(); ++k) {
    const Chunk& c = chunks_[k];
    const std::size_t b = k * chunk_size, e = std::min(a_ids_.size(), b + chunk_size);
    std::size_t q = 0;
    for (std::size_t ia = b; ia < e; ++ia) {
      const std::int32_t n = next_count_[ia];
      for (std::int32_t m = 0; m < n; ++m, ++q) {
        if (c.next_fresh[q] == 2) { // refused by max_bonds_per_node
          --next_count_[ia];
          continue;
        }
        next_a_[pos] = a_ids_[ia];
        next_b_[pos] = c.next_b[q];
        next_b_local_[pos] = c.next_b_local[q];
        next_h_[pos] = c.next_h[q];
        if (tether) next_l0_[pos] = c.next_l0[q];
        ++pos;
      }
    }
    queue_events(c, tot.cx, tot.cy);
  }
  next_a_.resize(pos);
  next_b_.resize(pos);
  next_b_local_.resize(pos);
  next_h_.resize(pos);
  next_l0_.resize(tether ? pos : 0);
  pending_formed_ = tot.formed - std::int64_t(tot.next_total - pos); // (refused: not formed)
  pending_broken_ = tot.broken;
  pending_ = true;
}

void BellAdhesion::refuse_over_limit() {
  const auto limit = static_cast<std::int32_t>(
      std::min<std::int64_t>(params_.max_bonds_per_node, std::numeric_limits<std::int32_t>::max()));
  count_a_.assign(a_ids_.size(), 0);
  count_b_.assign(b_ids_.size(), 0);
  formations_.clear();
  for (std::size_t k = 0; k < chunks_.size(); ++k) {
    const Chunk& c = chunks_[k];
    const std::size_t b = k * chunk_size, e = std::min(a_ids_.size(), b + chunk_size);
    std::size_t q = 0;
    for (std::size_t ia = b; ia < e; ++ia)
      for (std::int32_t m = 0; m < next_count_[ia]; ++m, ++q) {
        if (c.next_fresh[q] == 0) { // a surviving bond holds its place
          ++count_a_[ia];
          ++count_b_[std::size_t(c.next_b_local[q])];
        } else {
          formations_.push_back({c.next_tau[q], static_cast<std::int32_t>(ia), c.next_b_local[q],
                                 static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(q)});
        }
      }
  }
  // Earliest event first; ties (equal tau) by node ids: a total order, so the result is the
  // same for any thread count.
  std::sort(formations_.begin(), formations_.end(), [&](const Formation& x, const Formation& y) {
    if (x.tau != y.tau) return x.tau < y.tau;
    const std::int32_t xa = a_ids_[std::size_t(x.a)], ya = a_ids_[std::size_t(y.a)];
    if (xa != ya) return xa < ya;
    return b_ids_[std::size_t(x.b)] < b_ids_[std::size_t(y.b)];
  });
  for (const Formation& f : formations_) {
    std::int32_t& na = count_a_[std::size_t(f.a)];
    std::int32_t& nb = count_b_[std::size_t(f.b)];
    if (na < limit && nb < limit) {
      ++na;
      ++nb;
    } else {
      chunks_[f.chunk].next_fresh[f.index] = 2;
    }
  }
}

void BellAdhesion::process_chunk_options(Chunk& c, std::size_t begin, std::size_t end,
                                         std::int64_t step, Scratch& scratch) {
  c.reset();
  if (renew_) build_neighbours(c, begin, end);
  const BellParams& p = params_;
  NodeSet& an = a_->nodes();
  const NodeSet& bn = b_->nodes();
  const bool tether = p.bond_reference == BondReference::tether;
  const bool decide = decide_;
  const double rc = p.r_cut(), rc2 = rc * rc, kappa = p.kappa;
  const double rep_w = p.repel_bonded ? 1.0 : 0.0;
  const ExpRepulsion& rep = physics_.repulsion;
  const double log_kr_dt0 = physics_.log_k_off + log_dt_;
  const auto st = static_cast<std::uint64_t>(step);
  std::int32_t* const slot = scratch.slot.data();
  double energy = 0, length = 0, stretch = 0, mid_x = 0, mid_y = 0;
  std::int64_t bonds = 0;
  std::size_t nb = 0;
  for (std::size_t ia = begin; ia < end; ++ia) {
    const std::int32_t i = a_ids_[ia];
    const double px = an.x[std::size_t(i)], py = an.y[std::size_t(i)], pz = an.z[std::size_t(i)];
    next_count_[ia] = 0;
    if (!std::isfinite(px + py + pz)) {
      c.bad_a = i;
      c.bad_value = px + py + pz;
      continue;
    }
    const auto k0 = std::size_t(off_[ia]), k1 = std::size_t(off_[ia + 1]);
    const auto l0 = std::size_t(c.nl_off[ia - begin]), l1 = std::size_t(c.nl_off[ia - begin + 1]);
    // Room for every bond and listed pair of this node (arrays only grow).
    const std::size_t room = (k1 - k0) + (l1 - l0);
    if (c.nf + room > c.f_node.size()) c.reserve_forces(c.nf + room);
    if (nb + room > c.next_b.size()) c.reserve_bonds(nb + room);
    for (auto* v : {&c.next_l0, &c.next_tau})
      grow_to(*v, c.next_b.size());
    grow_to(c.next_fresh, c.next_b.size());
    for (std::size_t k = k0; k < k1; ++k)
      slot[bond_b_local_[k]] = 0; // bonded: not a formation candidate
    double fx = 0, fy = 0, fz = 0;
    auto push_force = [&](std::int32_t j, double gx, double gy, double gz) {
      fx += gx;
      fy += gy;
      fz += gz;
      c.f_node[c.nf] = j;
      c.f_x[c.nf] = -gx;
      c.f_y[c.nf] = -gy;
      c.f_z[c.nf] = -gz;
      ++c.nf;
    };
    // x_i - x_j and its square; false (and the pair recorded for the error) when not finite.
    double dx = 0, dy = 0, dz = 0, r2 = 0;
    auto separation = [&](std::int32_t j) {
      dx = px - bn.x[std::size_t(j)];
      dy = py - bn.y[std::size_t(j)];
      dz = pz - bn.z[std::size_t(j)];
      minimum_image(period(), dx, dy, dz);
      r2 = dx * dx + dy * dy + dz * dz;
      if (std::isfinite(r2)) return true;
      c.bad_a = i;
      c.bad_b = j;
      c.bad_value = r2;
      return false;
    };
    const std::size_t nb_node = nb;
    // Every bond of i: spring from its rest length, repulsion within r_cut, hazard.
    for (std::size_t k = k0; k < k1; ++k) {
      const std::int32_t j = bond_b_[k];
      if (!separation(j)) continue;
      const double r = std::sqrt(r2), rest = tether ? bond_l0_[k] : p.l_eq, ext = r - rest;
      double f = -kappa * ext;
      energy += 0.5 * kappa * ext * ext;
      if (r2 < rc2) {
        ++c.pairs;
        double u = 0, fr = 0;
        rep.eval_inside(r, u, fr);
        f += rep_w * fr;
        energy += rep_w * u;
      }
      const double g = r2 > 0 ? f / r : 0.0;
      push_force(j, g * dx, g * dy, g * dz);
      length += r;
      stretch += ext;
      const double mx = px - 0.5 * dx, my = py - 0.5 * dy;
      mid_x += mx;
      mid_y += my;
      ++bonds;
      const double h = bond_h_[k] - hazard_step_exact(log_kr_dt0 + physics_.s * ext); // eq. 4
      if (decide && (!(h > 0) || (p.cut_at_r_cut && !(r2 < rc2)))) {
        ++c.broken;
        c.events.push_back({step, mx, my, 0.0, r, i, j});
        continue;
      }
      c.next_b_local[nb] = bond_b_local_[k];
      c.next_b[nb] = j;
      c.next_h[nb] = h;
      c.next_l0[nb] = rest;
      c.next_fresh[nb] = 0;
      ++nb;
    }
    // The listed unbonded pairs within r_cut: repulsion; formation at a decision step.
    for (std::size_t q = l0; q < l1; ++q) {
      const std::int32_t jb = c.nl_jb[q];
      if (slot[jb] == 0) continue;
      const std::int32_t j = b_ids_[std::size_t(jb)];
      if (!separation(j)) continue;
      if (!(r2 < rc2)) continue;
      ++c.pairs;
      const double r = std::sqrt(r2);
      double u_s = 0, f_s = 0;
      rep.eval_inside(r, u_s, f_s);
      energy += u_s;
      const double g = r2 > 0 ? f_s / r : 0.0;
      push_force(j, g * dx, g * dy, g * dz);
      if (!decide || !(physics_.log_k_on > -std::numeric_limits<double>::infinity())) continue;
      // Eq. 5 (paper), or k_on: a tether is born unstressed (U_b = 0, stretch 0).
      const double log_kf = tether ? physics_.log_k_on : physics_.log_formation(r);
      const double u = rng_formation_.uniform(st, pair_entity(i, j));
      if (!(u < step_probability(log_kf + log_decision_dt_))) continue; // eq. 6 over N dt
      ++c.formed;
      c.next_b_local[nb] = jb;
      c.next_b[nb] = j;
      c.next_h[nb] = threshold(rng_rupture_, st, i, j);
      c.next_l0[nb] = tether ? r : p.l_eq;
      c.next_fresh[nb] = 1;
      // The first event time of a rate-k_f process with this draw, log tau = log(-log(1 - u))
      // - log k_f (u < w, so tau < N dt): the order in which max_bonds_per_node grants them.
      c.next_tau[nb] = std::log(-std::log1p(-u)) - log_kf;
      ++nb;
    }
    for (std::size_t k = k0; k < k1; ++k)
      slot[bond_b_local_[k]] = -1;
    an.fx[std::size_t(i)] += fx;
    an.fy[std::size_t(i)] += fy;
    an.fz[std::size_t(i)] += fz;
    next_count_[ia] = static_cast<std::int32_t>(nb - nb_node);
  }
  c.nb = nb;
  c.energy = energy;
  c.tension = kappa * stretch;
  c.length = length;
  c.mid_x = mid_x;
  c.mid_y = mid_y;
  c.bonds = bonds;
}

void BellAdhesion::save_options_state(StateWriter& out) const {
  if (params_.neighbour_interval <= 1) return; // (the list is renewed every step: no state)
  out.put_value("neighbour_step", nl_step_);
  std::vector<std::int32_t> count(a_ids_.size(), 0), nodes;
  if (nl_step_ >= 0)
    for (std::size_t k = 0; k < chunks_.size(); ++k) {
      const Chunk& c = chunks_[k];
      const std::size_t b = k * chunk_size, e = std::min(a_ids_.size(), b + chunk_size);
      for (std::size_t ia = b; ia < e; ++ia) {
        count[ia] = c.nl_off[ia - b + 1] - c.nl_off[ia - b];
        for (std::int32_t q = c.nl_off[ia - b]; q < c.nl_off[ia - b + 1]; ++q)
          nodes.push_back(b_ids_[std::size_t(c.nl_jb[std::size_t(q)])]);
      }
    }
  out.put("neighbour_count", count);
  out.put("neighbour_nodes", nodes);
  out.put("neighbour_reference", nl_ref_);
}

void BellAdhesion::load_options_state(StateReader& in) {
  if (params_.neighbour_interval <= 1) return;
  nl_step_ = in.get_value<std::int64_t>("neighbour_step");
  std::vector<std::int32_t> count(a_ids_.size()), nodes;
  in.get("neighbour_count", count);
  in.get_resize("neighbour_nodes", nodes, a_ids_.size() * b_ids_.size());
  std::size_t total = 0;
  for (const std::int32_t n : count) {
    if (n < 0) in.fail(fmt::format("adhesion 'bell': negative candidate-pair count {}", n));
    total += std::size_t(n);
  }
  if (total != nodes.size())
    in.fail(fmt::format("adhesion 'bell': {} candidate pairs counted but {} listed", total,
                        nodes.size()));
  std::size_t q = 0;
  for (std::size_t k = 0; k < chunks_.size(); ++k) {
    Chunk& c = chunks_[k];
    const std::size_t b = k * chunk_size, e = std::min(a_ids_.size(), b + chunk_size);
    c.nl_off.assign(e - b + 1, 0);
    c.nl_jb.clear();
    for (std::size_t ia = b; ia < e; ++ia) {
      for (std::int32_t m = 0; m < count[ia]; ++m, ++q) {
        const std::int32_t j = nodes[q];
        if (j < 0 || std::size_t(j) >= b_local_of_.size() || b_local_of_[std::size_t(j)] < 0)
          in.fail(fmt::format("adhesion 'bell': candidate pair with substrate node {}, not an "
                              "adhesive node of '{}'",
                              j, b_->name()));
        c.nl_jb.push_back(b_local_of_[std::size_t(j)]);
      }
      c.nl_off[ia - b + 1] = static_cast<std::int32_t>(c.nl_jb.size());
    }
  }
  const std::size_t nref = 3 * (a_ids_.size() + b_ids_.size());
  in.get_resize("neighbour_reference", nl_ref_, nref);
  if (!nl_ref_.empty() && nl_ref_.size() != nref)
    in.fail(fmt::format("adhesion 'bell': {} reference coordinates for {} adhesive nodes",
                        nl_ref_.size(), nref / 3));
  if (nl_ref_.empty() && params_.neighbour_skin > 0 && nl_step_ >= 0)
    in.fail("adhesion 'bell': candidate-pair list with a skin but no reference positions");
}

} // namespace capsim::adhesion
