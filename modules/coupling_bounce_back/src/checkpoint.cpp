// checkpoint.cpp -- the coupling's checkpoint state.
//
// Saved: what one step carries to the next -- per body the two-step buffers (force_prev,
// velocity_prev), pending impulses, the solid records of the last update (the next update
// compares against them), force, link count and stability estimate; the nodes and weights of
// every link (the next force phase spreads with them); the ledger and counters. Not saved: the
// static-body caches, epochs and link bits, which are rebuilt by the next update; the static
// shortcuts give exactly the links and cells of a full recomputation (test_geometry), so the
// continued run is bit-identical.
#include "state.hpp"

#include <capsim/core/error.hpp>

#include <fmt/format.h>

#include <cstring>

namespace capsim::coupling {

using detail::BodyState;
using detail::SolidRecord;

namespace {
void put_records(StateWriter& out, const std::vector<SolidRecord>& v) {
  std::vector<std::int64_t> cell(v.size());
  std::vector<std::int32_t> tri(v.size());
  std::vector<std::uint32_t> body(v.size()), l1(v.size()), l2(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    cell[i] = v[i].cell;
    tri[i] = v[i].tri;
    body[i] = v[i].body;
    std::memcpy(&l1[i], &v[i].l1, 4);
    std::memcpy(&l2[i], &v[i].l2, 4);
  }
  out.put("solid_cell", cell);
  out.put("solid_tri", tri);
  out.put("solid_body", body);
  out.put("solid_l1_bits", l1);
  out.put("solid_l2_bits", l2);
}
} // namespace

void BounceBack::save_state(StateWriter& out) const {
  const auto& state = *impl_;
  out.put_value<std::uint64_t>("bodies", state.bodies.size());
  for (const BodyState& body : state.bodies) {
    out.put("f_prev", body.force_prev);
    out.put("v_prev", body.velocity_prev);
    out.put("imp", body.impulse);
    out.put_bool("imp_pending", body.impulse_pending);
    out.put("force", std::span<const double>(body.force));
    out.put_value<std::uint64_t>("links", body.links);
    out.put_value<std::int64_t>("outer_cells", body.outer_cells);
    const double st[7] = {body.stability.alpha_max, double(body.stability.node),
                          body.stability.mass,      body.stability.ratio,
                          body.stability.limit,     body.stability.min_mass,
                          body.stability.alpha_body};
    out.put("stability", std::span<const double>(st));
    put_records(out, body.solid);
    std::vector<double> watch;
    for (const auto& c : body.compartments) {
      const auto w = c.watch.state();
      watch.insert(watch.end(), w.begin(), w.end());
    }
    out.put("breathing_watch", watch);
  }
  {
    // the links' bodies, nodes and weights in link order (gathered from the runs)
    std::vector<std::uint32_t> lbody;
    std::vector<std::int32_t> ln;
    std::vector<double> lw;
    for (const auto& run : state.runs) {
      const std::size_t k = 3 * (run.l1 - run.l0);
      lbody.insert(lbody.end(), run.l1 - run.l0, run.body);
      ln.insert(ln.end(), state.run_nodes(run), state.run_nodes(run) + k);
      lw.insert(lw.end(), state.run_weights(run), state.run_weights(run) + k);
    }
    out.put("link_body", lbody);
    out.put("link_nodes", ln);
    out.put("link_weights", lw);
  }
  out.put_bool("first", state.first);
  out.put_value("max_wall_speed", state.max_wall_speed);
  const std::uint64_t counts[3] = {stats_.links, stats_.solid_cells, stats_.fallback_links};
  out.put("counts", std::span<const std::uint64_t>(counts));
  const std::int64_t moves[2] = {stats_.covered, stats_.uncovered};
  out.put("moves", std::span<const std::int64_t>(moves));
  const double ledger[6] = {stats_.mass_covered, stats_.mass_uncovered, stats_.mass_wall,
                            stats_.mass_initial, stats_.rho_ref,        stats_.mass_spread};
  out.put("ledger", std::span<const double>(ledger));
  out.put_value("mass_enclosed", stats_.mass_enclosed);
  const std::int64_t enclosed[2] = {stats_.enclosed_cells, stats_.region_breaches};
  out.put("enclosed", std::span<const std::int64_t>(enclosed));
}

void BounceBack::load_state(StateReader& in) {
  auto& state = *impl_;
  CAPSIM_CHECK(state.fluid, "bounce_back: load_state before bind");
  const auto nb = in.get_value<std::uint64_t>("bodies");
  if (nb != state.bodies.size())
    in.fail(fmt::format("bounce_back couples {} bodies in the checkpoint, {} in the scene", nb,
                        state.bodies.size()));
  for (std::size_t bi = 0; bi < state.bodies.size(); ++bi) {
    BodyState& body = state.bodies[bi];
    in.get("f_prev", body.force_prev);
    in.get("v_prev", body.velocity_prev);
    in.get("imp", body.impulse);
    body.impulse_pending = in.get_bool("imp_pending");
    in.get("force", std::span<double>(body.force));
    body.links = std::size_t(in.get_value<std::uint64_t>("links"));
    body.outer_cells = in.get_value<std::int64_t>("outer_cells");
    double st[7];
    in.get("stability", std::span<double>(st));
    CouplingStability& cs = body.stability;
    cs.alpha_max = st[0], cs.node = std::int64_t(st[1]), cs.mass = st[2], cs.ratio = st[3];
    cs.limit = st[4], cs.min_mass = st[5], cs.alpha_body = st[6];
    // the motion kind is the body's own (the same scene), and with it whether a criterion applied
    cs.motion = body.elastic->motion();
    cs.checked =
        cs.alpha_max > 0 && (cs.motion == BodyMotion::deformable || cs.motion == BodyMotion::free);
    std::vector<std::int64_t> cell;
    std::vector<std::int32_t> tri;
    std::vector<std::uint32_t> owner, l1, l2;
    in.get_resize("solid_cell", cell, std::size_t(state.cell_count));
    const std::size_t n = cell.size();
    tri.resize(n);
    owner.resize(n);
    l1.resize(n);
    l2.resize(n);
    in.get("solid_tri", tri);
    in.get("solid_body", owner);
    in.get("solid_l1_bits", l1);
    in.get("solid_l2_bits", l2);
    const auto ntri = std::int32_t(body.triangle_nodes.size() / 3);
    body.solid.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (cell[i] < 0 || cell[i] >= state.cell_count || tri[i] < 0 || tri[i] >= ntri ||
          owner[i] != bi)
        in.fail(fmt::format("bounce_back: solid record {} of body {} (cell {}, triangle {}, body "
                            "{}) out of range",
                            i, bi, cell[i], tri[i], owner[i]));
      SolidRecord& r = body.solid[i];
      r.cell = cell[i];
      r.tri = tri[i];
      r.body = std::uint16_t(owner[i]);
      std::memcpy(&r.l1, &l1[i], 4);
      std::memcpy(&r.l2, &l2[i], 4);
    }
    constexpr std::size_t nw = GrowthWatch::state_size;
    std::vector<double> watch(nw * body.compartments.size());
    in.get("breathing_watch", watch);
    for (std::size_t k = 0; k < body.compartments.size(); ++k) {
      std::array<double, nw> w;
      std::copy_n(watch.begin() + std::ptrdiff_t(nw * k), nw, w.begin());
      body.compartments[k].watch.set_state(w);
    }
    // Caches of the static-body shortcuts: rebuilt by the next update.
    body.positions_known = body.is_static = body.was_static = body.solid_is_static_solid = false;
    body.static_solid.clear();
    body.touch_marked = body.link_cache.valid = false;
    body.touch_cells.clear();
    // the wall velocities of the loaded links are not known to be zero (hydrodynamic_forces)
    body.still = false;
  }
  std::vector<std::uint32_t> lbody;
  const std::size_t max_links = std::size_t(state.cell_count) * 19;
  in.get_resize("link_body", lbody, max_links);
  const std::size_t nl = lbody.size();
  // The loaded links' nodes and weights go to extra_link_nodes/extra_link_weights (the next update
  // rebuilds the bodies' own arrays), in runs of one body.
  state.extra_link_nodes.resize(3 * nl);
  state.extra_link_weights.resize(3 * nl);
  in.get("link_nodes", state.extra_link_nodes);
  in.get("link_weights", state.extra_link_weights);
  state.runs.clear();
  for (std::size_t l = 0; l < nl; ++l) {
    if (lbody[l] >= state.bodies.size())
      in.fail(fmt::format("bounce_back: link {} belongs to body {} of {}", l, lbody[l],
                          state.bodies.size()));
    for (int k = 0; k < 3; ++k) {
      const std::int32_t id = state.extra_link_nodes[3 * l + std::size_t(k)];
      if (id < 0 || std::size_t(id) >= state.bodies[lbody[l]].node_count)
        in.fail(fmt::format("bounce_back: link {} names node {} of a body with {} nodes", l, id,
                            state.bodies[lbody[l]].node_count));
    }
    if (!state.runs.empty() && state.runs.back().body == lbody[l])
      state.runs.back().l1 = l + 1;
    else
      state.runs.push_back({l, l + 1, l, std::uint16_t(lbody[l]), true});
  }
  state.link_count = nl;
  state.first = in.get_bool("first");
  state.max_wall_speed = in.get_value<double>("max_wall_speed");
  std::uint64_t counts[3];
  in.get("counts", std::span<std::uint64_t>(counts));
  stats_.links = std::size_t(counts[0]);
  stats_.solid_cells = std::size_t(counts[1]);
  stats_.fallback_links = std::size_t(counts[2]);
  std::int64_t moves[2];
  in.get("moves", std::span<std::int64_t>(moves));
  stats_.covered = moves[0];
  stats_.uncovered = moves[1];
  double ledger[6];
  in.get("ledger", std::span<double>(ledger));
  stats_.mass_covered = ledger[0];
  stats_.mass_uncovered = ledger[1];
  stats_.mass_wall = ledger[2];
  stats_.mass_initial = ledger[3];
  stats_.rho_ref = ledger[4];
  stats_.mass_spread = ledger[5];
  stats_.mass_enclosed = in.get_value<double>("mass_enclosed");
  std::int64_t enclosed[2];
  in.get("enclosed", std::span<std::int64_t>(enclosed));
  stats_.enclosed_cells = enclosed[0];
  stats_.region_breaches = enclosed[1];
  std::fill(state.cell_epoch.begin(), state.cell_epoch.end(), 0u);
  std::fill(state.static_cell.begin(), state.static_cell.end(), std::uint8_t(0));
  std::fill(state.touch.begin(), state.touch.end(), std::uint8_t(0));
  std::fill(state.touch_directions.begin(), state.touch_directions.end(), 0u);
  std::fill(state.link_bits.begin(), state.link_bits.end(), 0u);
  state.epoch = 0;
}

} // namespace capsim::coupling
