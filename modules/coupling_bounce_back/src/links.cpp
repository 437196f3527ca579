// links.cpp -- the links of a geometry update: every crossing whose fluid-side end is a fluid
// cell and whose other end is solid, deduplicated, with the static bodies' links replayed from
// their caches; the thin-wall check, verify_links' fallback links and the wall velocities.
#include "state.hpp"

#include <capsim/core/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <tuple>

namespace capsim::coupling::detail {

namespace {

constexpr std::uint8_t kMultiTouch = 255;
std::uint8_t touch_id(std::size_t body_index) {
  return body_index < 254 ? std::uint8_t(body_index + 1) : kMultiTouch;
}

/// The flag tests on the crossings of one body, in family order (chunks in order): links,
/// thin-wall candidates. The links' nodes and weights go to body.link_nodes/link_weights (from
/// index 0), their count to body.links. Returns whether one of the links it made is a segment
/// (cell, q) of another static body's crossings (which the deduplication by link bits would
/// then drop there).
bool find_links(BounceBackState& state, BodyState& body, std::uint16_t body_index,
                BoundaryLinks& links, const std::uint8_t* flags) {
  const std::uint8_t own = touch_id(body_index);
  const std::uint8_t* touch = state.touch.data();
  const std::uint32_t* touch_directions = state.touch_directions.data();
  // Every crossing can be one link: size the node and weight arrays for that (they only grow,
  // with head-room) and write them through indices.
  std::size_t bound = 0;
  for (const auto& v : body.crossings)
    bound += v.n;
  if (body.link_nodes.size() < 3 * bound) {
    body.link_nodes.resize(3 * (bound + bound / 8));
    body.link_weights.resize(3 * (bound + bound / 8));
  }
  std::int32_t* ln = body.link_nodes.data();
  double* lw = body.link_weights.data();
  std::size_t k = 0;
  bool foreign = false;
  for (int F = 0; F < 9; ++F)
    for (int c = 0; c < body.chunks; ++c)
      for (const Crossing& r : body.crossings[std::size_t(c) * 9 + std::size_t(F)]) {
        const bool fluid_f = flags[r.cell_fluid] == cell_fluid;
        const bool fluid_s = flags[r.cell_solid] == cell_fluid;
        if (!fluid_f) continue;
        if (fluid_s) { // crossed twice within one segment: decided after all surfaces
          state.thin_candidates.push_back(
              {std::min(r.cell_fluid, r.cell_solid), std::max(r.cell_fluid, r.cell_solid), r.family,
               (std::uint32_t(body_index) << 8) | body.tri_surface[std::size_t(r.tri)]});
          continue;
        }
        std::uint32_t& bits = state.link_bits[std::size_t(r.cell_fluid)];
        if (bits & (1u << r.q)) continue; // another surface already links this segment
        bits |= 1u << r.q;
        links.cell.push_back(r.cell_fluid);
        links.q.push_back(r.q);
        const std::int32_t* id = &body.triangle_nodes[3 * std::size_t(r.tri)];
        ln[3 * k] = id[0];
        ln[3 * k + 1] = id[1];
        ln[3 * k + 2] = id[2];
        lw[3 * k] = r.w[0];
        lw[3 * k + 1] = r.w[1];
        lw[3 * k + 2] = r.w[2];
        ++k;
        if (touch_directions[std::size_t(r.cell_fluid)] >> r.q & 1u) [[unlikely]]
          foreign |= touch[std::size_t(r.cell_fluid)] != own || own == kMultiTouch;
      }
  body.links = k;
  return foreign;
}

/// Marks the cells of the static bodies' crossings (BounceBackState::touch) when the set of
/// static bodies changed; returns whether it did (the link caches are then stale).
bool update_touch(BounceBackState& state) {
  bool changed = false;
  for (const BodyState& body : state.bodies)
    changed |= body.touch_marked != body.is_static;
  if (!changed) return false;
  for (BodyState& body : state.bodies) {
    for (const std::int64_t c : body.touch_cells) {
      state.touch[std::size_t(c)] = 0;
      state.touch_directions[std::size_t(c)] = 0;
    }
    body.touch_cells.clear();
    body.touch_marked = false;
    body.link_cache.valid = false;
  }
  for (std::size_t bi = 0; bi < state.bodies.size(); ++bi) {
    BodyState& body = state.bodies[bi];
    if (!body.is_static) continue;
    const std::uint8_t id = touch_id(bi);
    for (int F = 0; F < 9; ++F)
      for (int c = 0; c < body.chunks; ++c)
        for (const Crossing& r : body.crossings[std::size_t(c) * 9 + std::size_t(F)]) {
          state.touch_directions[std::size_t(r.cell_fluid)] |= 1u << r.q;
          for (const std::int64_t cell : {r.cell_fluid, r.cell_solid}) {
            std::uint8_t& t = state.touch[std::size_t(cell)];
            if (t == id) continue;
            t = t == 0 ? id : kMultiTouch;
            body.touch_cells.push_back(cell);
          }
        }
    body.touch_marked = true;
  }
  return true;
}

/// A cached body's links again: the same links, candidates and link bits as find_links (the
/// nodes and weights are still in body.link_nodes/link_weights from the run that built the
/// cache).
void replay_links(BounceBackState& state, BodyState& body, BoundaryLinks& links) {
  const LinkCache& cache = body.link_cache;
  links.cell.insert(links.cell.end(), cache.cell.begin(), cache.cell.end());
  links.q.insert(links.q.end(), cache.q.begin(), cache.q.end());
  state.thin_candidates.insert(state.thin_candidates.end(), cache.candidates.begin(),
                               cache.candidates.end());
  for (std::size_t l = 0; l < cache.cell.size(); ++l)
    state.link_bits[std::size_t(cache.cell[l])] |= 1u << cache.q[l];
  body.links = cache.links;
}

} // namespace

void build_links(BounceBackState& state, BoundaryLinks& links, const std::uint8_t* flags) {
  for (std::size_t l = 0; l < links.size(); ++l)
    state.link_bits[std::size_t(links.cell[l])] = 0;
  // ux, uy, uz keep their length (overwritten by set_wall_velocities), and so do px, py, pz:
  // the fluid's boundary phase writes every link's momentum (Fluid::apply_boundaries fills
  // links->p*) before hydrodynamic_forces reads it, so they are not cleared (0.75 MB per step).
  links.cell.clear();
  links.q.clear();
  state.runs.clear();
  state.extra_link_nodes.clear();
  state.extra_link_weights.clear();
  state.thin_candidates.clear();
  {
    // Head-room: every crossing can be one link (verify_links may add a few more).
    std::size_t bound = 0;
    for (const BodyState& body : state.bodies)
      for (const auto& v : body.crossings)
        bound += v.n;
    bound += bound / 8;
    links.cell.reserve(bound);
    links.q.reserve(bound);
  }
  // Static link caches: stale when the static set changed or a cell at an end of a static
  // body's crossings changed its flag (covered or uncovered); a body's cache is not used (and
  // not built) when an earlier body made a link on one of its segments (cell, q).
  bool stale = update_touch(state);
  for (const auto* v : {&state.covered, &state.uncovered})
    for (const SolidRecord& r : *v)
      stale |= state.touch[std::size_t(r.cell)] != 0;
  bool foreign = false; // an earlier body made a link on a marked segment
  for (std::size_t bi = 0; bi < state.bodies.size(); ++bi) {
    BodyState& body = state.bodies[bi];
    LinkCache& cache = body.link_cache;
    if (stale) cache.valid = false;
    const bool usable = body.touch_marked && !foreign && touch_id(bi) != kMultiTouch;
    const std::size_t n0 = links.cell.size();
    if (cache.valid && usable) {
      replay_links(state, body, links);
      if (links.cell.size() > n0)
        state.runs.push_back({n0, links.cell.size(), 0, std::uint16_t(bi), false});
      foreign |= cache.conflict;
      continue;
    }
    const std::size_t c0 = state.thin_candidates.size();
    const bool conflict = find_links(state, body, std::uint16_t(bi), links, flags);
    if (body.links > 0) state.runs.push_back({n0, links.cell.size(), 0, std::uint16_t(bi), false});
    foreign |= conflict;
    cache.valid = usable;
    if (usable) {
      cache.cell.assign(links.cell.begin() + std::ptrdiff_t(n0), links.cell.end());
      cache.q.assign(links.q.begin() + std::ptrdiff_t(n0), links.q.end());
      cache.candidates.assign(state.thin_candidates.begin() + std::ptrdiff_t(c0),
                              state.thin_candidates.end());
      cache.links = body.links;
      cache.conflict = conflict;
    }
  }
}

void check_thin_walls(BounceBackState& state, const StepInfo& step) {
  if (state.thin_candidates.empty()) return;
  auto& cand = state.thin_candidates;
  auto less = [](const auto& a, const auto& b) {
    return std::tie(a.lo, a.hi, a.family, a.surface) < std::tie(b.lo, b.hi, b.family, b.surface);
  };
  std::sort(cand.begin(), cand.end(), less);
  std::int64_t pierced = 0, pierced_cell = -1;
  for (std::size_t i = 1; i < cand.size(); ++i) {
    const auto &a = cand[i - 1], &b = cand[i];
    if (a.lo == b.lo && a.hi == b.hi && a.family == b.family && a.surface != b.surface)
      if (pierced++ == 0) pierced_cell = a.lo;
  }
  if (pierced == 0) return;
  throw NumericalInstability(
      step.step, "geometry_update", "bounce_back", "cell " + state.cell_text(pierced_cell),
      double(pierced),
      fmt::format("{} lattice links cross a body surface with fluid on both ends: the solid "
                  "between two surfaces became thinner than a lattice link (a shell folded or "
                  "was crushed). Stiffen the shell or lower the driving",
                  pierced));
}

std::size_t add_missed_links(BounceBackState& state, BoundaryLinks& links,
                             const std::uint8_t* flags) {
  std::size_t added = 0;
  const std::size_t nruns = state.runs.size();
  for (std::size_t ri = 0; ri < nruns; ++ri) {
    const auto run = state.runs[ri]; // a copy: fallback runs are appended to state.runs
    for (std::size_t l = run.l0; l < run.l1; ++l) {
      const std::int64_t c = links.cell[l];
      std::uint32_t& bits = state.link_bits[std::size_t(c)];
      if (bits & (1u << 31)) continue;
      bits |= 1u << 31;
      const int z = int(c / state.cells_per_layer),
                y = int((c % state.cells_per_layer) / state.extent.nx),
                x = int(c % state.extent.nx);
      for (int q = 1; q < 19; ++q) {
        const int zz = z + state.c[q][2];
        if (state.beyond_wall(zz) || (bits & (1u << q))) continue;
        const std::int64_t nb = state.wrap_cell(x + state.c[q][0], y + state.c[q][1], zz);
        if (flags[nb] == cell_fluid) continue;
        // A missed link: the crossing of this cell's first link stands in for it (its nodes
        // and weights copied to extra_link_nodes/weights, in runs of one body like the others).
        bits |= 1u << q;
        const std::size_t nl = links.cell.size();
        links.cell.push_back(c);
        links.q.push_back(std::int8_t(q));
        const std::int32_t* id = state.run_nodes(run) + 3 * (l - run.l0);
        const double* w = state.run_weights(run) + 3 * (l - run.l0);
        const std::int32_t id3[3] = {id[0], id[1], id[2]}; // (the array may move when it grows)
        const double w3[3] = {w[0], w[1], w[2]};
        state.extra_link_nodes.insert(state.extra_link_nodes.end(), id3, id3 + 3);
        state.extra_link_weights.insert(state.extra_link_weights.end(), w3, w3 + 3);
        auto& last = state.runs.back();
        if (state.runs.size() > nruns && last.body == run.body)
          last.l1 = nl + 1;
        else
          state.runs.push_back({nl, nl + 1, state.extra_link_nodes.size() / 3 - 1, run.body, true});
        ++state.bodies[run.body].links;
        ++added;
      }
    }
  }
  return added;
}

std::size_t set_wall_velocities(BounceBackState& state, BoundaryLinks& links) {
  const std::size_t n = links.cell.size();
  state.link_count = n;
  links.ux.resize(n);
  links.uy.resize(n);
  links.uz.resize(n);
  links.px.resize(n); // filled by the fluid's boundary phase
  links.py.resize(n);
  links.pz.resize(n);
  double umax2 = 0;
  std::size_t fastest = 0;
  for (const auto& run : state.runs) {
    const BodyState& body = state.bodies[run.body];
    const std::size_t l0 = run.l0, e = run.l1;
    if (body.still) { // every wall velocity is exactly +0: sum of lambda_k * (+-0)
      std::fill(links.ux.begin() + std::ptrdiff_t(l0), links.ux.begin() + std::ptrdiff_t(e), 0.0);
      std::fill(links.uy.begin() + std::ptrdiff_t(l0), links.uy.begin() + std::ptrdiff_t(e), 0.0);
      std::fill(links.uz.begin() + std::ptrdiff_t(l0), links.uz.begin() + std::ptrdiff_t(e), 0.0);
      continue;
    }
    const double* wall = body.wall_velocity.data();
    const std::int32_t* ids = state.run_nodes(run);
    const double* lws = state.run_weights(run);
    for (std::size_t l = l0; l < e; ++l) {
      const std::int32_t* id = ids + 3 * (l - l0);
      const double* lw = lws + 3 * (l - l0);
      double u[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k) {
        const double* v = wall + 3 * std::size_t(id[k]);
        u[0] += lw[k] * v[0];
        u[1] += lw[k] * v[1];
        u[2] += lw[k] * v[2];
      }
      links.ux[l] = u[0];
      links.uy[l] = u[1];
      links.uz[l] = u[2];
      const double u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
      if (u2 > umax2) {
        umax2 = u2;
        fastest = l;
      }
    }
  }
  state.max_wall_speed = std::sqrt(umax2);
  return fastest;
}

} // namespace capsim::coupling::detail
