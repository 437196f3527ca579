// guards.cpp -- run-time guards of the geometry update: scenes that cannot work (first update),
// node positions the rasteriser must not see, a closed surface leaving the box, the wall Mach
// number, and the volume and breathing checks of the fluid a closed surface encloses.
#include "state.hpp"

#include <capsim/core/error.hpp>

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace capsim::coupling::detail {

std::string BounceBackState::cell_text(std::int64_t cell) const {
  return fmt::format("({}, {}, {})", cell % extent.nx, (cell % cells_per_layer) / extent.nx,
                     cell / cells_per_layer);
}

void check_node_range(const BounceBackState& state, const BodyState& body, const StepInfo& step) {
  // Plausible: finite; in a periodic direction far below the int range of the lattice indices,
  // in z with walls within one box height of the fluid; in every periodic direction an extent
  // at most one box length larger than at bind.
  constexpr double kCoordinateLimit = 1e8;
  const NodeSet& nodes = body.elastic->nodes();
  const double nz = state.extent.nz;
  const double zlo = state.z_periodic ? -kCoordinateLimit : -nz;
  const double zhi = state.z_periodic ? kCoordinateLimit : 2.0 * nz;
  const double inf = std::numeric_limits<double>::infinity();
  double lo[3] = {inf, inf, inf}, hi[3] = {-inf, -inf, -inf};
  std::size_t bad = body.node_count;
  for (std::size_t i = 0; i < body.node_count; ++i) {
    const double r[3] = {nodes.x[i], nodes.y[i], nodes.z[i]};
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], r[k]);
      hi[k] = std::max(hi[k], r[k]);
    }
    const bool plausible = std::abs(r[0]) <= kCoordinateLimit &&
                           std::abs(r[1]) <= kCoordinateLimit && r[2] >= zlo &&
                           r[2] <= zhi; // false for NaN
    if (!plausible && bad == body.node_count) bad = i;
  }
  const int periodic_axes = state.z_periodic ? 3 : 2;
  const int box[3] = {state.extent.nx, state.extent.ny, state.extent.nz};
  int grown = -1; // the first periodic axis whose extent grew by more than a box length
  for (int k = periodic_axes - 1; k >= 0; --k)
    if (hi[k] - lo[k] > body.extent0[k] + box[k]) grown = k;
  std::string why;
  double value = 0;
  if (bad < body.node_count) {
    why =
        state.z_periodic
            ? fmt::format("a node left the plausible range (finite, |x|, |y|, |z| <= {:g})",
                          kCoordinateLimit)
            : fmt::format("a node left the plausible range (finite, |x|, |y| <= {:g}, z in "
                          "[-{}, {}]: the fluid box is z in [-1/2, {} - 1/2])",
                          kCoordinateLimit, state.extent.nz, 2 * state.extent.nz, state.extent.nz);
    value = nodes.z[bad];
  } else if (grown >= 0) {
    const auto& coord = grown == 0 ? nodes.x : (grown == 1 ? nodes.y : nodes.z);
    for (std::size_t i = 0; i < body.node_count && bad == body.node_count; ++i)
      if (coord[i] == lo[grown]) bad = i;
    value = hi[grown] - lo[grown];
    why = fmt::format("the body's nodes spread over {:.4g} dx in {}, more than its extent at the "
                      "start ({:.4g}) plus the box length ({})",
                      value, "xyz"[grown], body.extent0[grown], box[grown]);
  } else {
    return;
  }
  throw NumericalInstability(
      step.step, "geometry_update", "bounce_back",
      fmt::format("{} node {} at ({}, {}, {})", body.elastic->name(), bad, nodes.x[bad],
                  nodes.y[bad], nodes.z[bad]),
      value,
      why + ": the body's integration blew up before the coupling rasterised it. Lower the "
            "time step or the parameters that drive the body (stiffness, damping, loads)");
}

void check_closed_in_box(const BounceBackState& state, const BodyState& body,
                         const StepInfo& step) {
  if (!body.closed || state.z_periodic) return;
  const NodeSet& nodes = body.elastic->nodes();
  const int nz = state.extent.nz;
  for (std::size_t i = 0; i < body.node_count; ++i) {
    if (nodes.z[i] >= -0.5 && nodes.z[i] <= nz - 0.5) continue;
    const std::string& name = body.elastic->name();
    const std::string why =
        fmt::format("a closed surface left the box z in [-1/2, {} - 1/2] (it touches or "
                    "crosses a flat wall); move the body inward or enlarge nz",
                    nz);
    if (state.first)
      throw ConfigError(name + ".center", fmt::format("z = {}", nodes.z[i]),
                        fmt::format("nodes within [-0.5, {}]", nz - 0.5), "dx", why);
    throw NumericalInstability(step.step, "geometry_update", "bounce_back",
                               fmt::format("{} node {} at z = {}", name, i, nodes.z[i]), nodes.z[i],
                               why);
  }
}

void check_initial_overlaps(const BounceBackState& state) {
  if (state.bodies.size() < 2) return;
  // owner[c]: the body whose solid cell c is (several claims by one body are its periodic
  // images and are fine).
  constexpr std::uint16_t none = 0xffff;
  std::vector<std::uint16_t> owner(std::size_t(state.cell_count), none);
  // bi is the later body; `what` says where they meet.
  auto refuse = [&](std::size_t bi, std::size_t other, const std::string& what) {
    const std::string& name = state.bodies[bi].elastic->name();
    const std::string& other_name = state.bodies[other].elastic->name();
    throw ConfigError(fmt::format("bodies[{}]", bi), what,
                      fmt::format("apart from body '{}' (bodies[{}])", other_name, other), "",
                      fmt::format("bodies '{}' and '{}' overlap at the start: one starts inside "
                                  "the other (each lattice cell may be solid in one body only). "
                                  "Move one of them (e.g. its center) so that their surfaces "
                                  "are apart",
                                  other_name, name));
  };
  for (std::size_t bi = 0; bi < state.bodies.size(); ++bi)
    for (const SolidRecord& r : state.bodies[bi].raw_solid) {
      std::uint16_t& o = owner[std::size_t(r.cell)];
      if (o == none)
        o = std::uint16_t(bi);
      else if (o != bi)
        refuse(bi, o, "cell " + state.cell_text(r.cell) + " solid in both");
    }
  // A node deep inside another body's solid: its nearest cell and that cell's six neighbours
  // (within the box) are the other body's.
  for (std::size_t bi = 0; bi < state.bodies.size(); ++bi) {
    const BodyState& body = state.bodies[bi];
    const NodeSet& nodes = body.elastic->nodes();
    for (std::size_t i = 0; i < body.node_count; ++i) {
      const int x = int(std::lround(nodes.x[i])), y = int(std::lround(nodes.y[i])),
                z = int(std::lround(nodes.z[i]));
      if (state.beyond_wall(z)) continue;
      const std::uint16_t o = owner[std::size_t(state.wrap_cell(x, y, z))];
      if (o == none || o == bi) continue;
      bool deep = true;
      constexpr int kFaces[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                    {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
      for (const auto& d : kFaces) {
        const int zz = z + d[2];
        if (state.beyond_wall(zz)) continue;
        deep = deep && owner[std::size_t(state.wrap_cell(x + d[0], y + d[1], zz))] == o;
      }
      if (deep)
        refuse(bi, o,
               fmt::format("node {} of '{}' at ({}, {}, {}) inside the other", i,
                           body.elastic->name(), nodes.x[i], nodes.y[i], nodes.z[i]));
    }
  }
}

void check_fluid_left(const BounceBackState& state, std::size_t solid_cells) {
  if (std::int64_t(solid_cells) < state.cell_count) return;
  std::size_t widest = 0;
  for (std::size_t bi = 1; bi < state.bodies.size(); ++bi)
    if (state.bodies[bi].solid.size() > state.bodies[widest].solid.size()) widest = bi;
  const BodyState& body = state.bodies[widest];
  throw ConfigError(
      fmt::format("bodies[{}]", widest), "0 fluid cells", "at least one fluid cell", "",
      fmt::format("the bodies' solid cells fill all {} cells of the {} x {} x {} box (body '{}' "
                  "{} of them): a substrate as tall as the box or taller? Lower it or enlarge "
                  "the fluid's nz",
                  state.cell_count, state.extent.nx, state.extent.ny, state.extent.nz,
                  body.elastic->name(), body.solid.size()));
}

void check_wall_mach(const BounceBackState& state, const BoundaryLinks& links,
                     std::size_t fastest_link, const BounceBackParams& params,
                     const StepInfo& step) {
  const double ma = state.max_wall_speed / std::sqrt(kCs2);
  if (!(ma > params.max_wall_mach)) return;
  std::uint16_t body_index = 0;
  for (const LinkRun& run : state.runs)
    if (fastest_link >= run.l0 && fastest_link < run.l1) body_index = run.body;
  const std::string& name = state.bodies[body_index].elastic->name();
  throw NumericalInstability(
      step.step, "geometry_update", "bounce_back",
      fmt::format("{} link at cell {}", name, state.cell_text(links.cell[fastest_link])), ma,
      fmt::format("wall Mach number |u_w|/c_s = {:.3g} exceeds max_wall_mach = {}: the "
                  "bounce-back populations go negative and BGK is unstable; lower the body "
                  "velocity (rescale time) or raise coupling.max_wall_mach knowingly. If the "
                  "imposed flow is much slower, body '{}' itself is ringing (a soft substrate "
                  "under bond events, or a soft fluid-filled shell's breathing mode): damp it "
                  "(lattice-spring bodies: bodies.{}.damping; a shell without dragging its "
                  "rigid motion: bodies.{}.internal_damping)",
                  ma, params.max_wall_mach, name, name, name));
}

void check_enclosed_volumes(BounceBackState& state, const BounceBackParams& params,
                            const StepInfo& step) {
  if (params.max_volume_change <= 0 && params.breathing_window <= 0) return;
  for (BodyState& body : state.bodies)
    for (auto& c : body.compartments) {
      const double change = volume_change(body, c);
      const std::string& name = body.elastic->name();
      auto where = [&] {
        return fmt::format("fluid enclosed by {} surface '{}'", name,
                           body.elastic->surfaces()[c.surface].name);
      };
      if (params.breathing_window > 0 && c.watch.add(change)) {
        throw NumericalInstability(
            step.step, "geometry_update", "bounce_back", where(), c.watch.run_rise(),
            fmt::format(
                "the enclosed fluid's volume oscillates with a growing amplitude: the energy "
                "of its second difference rose in each of the last {} windows of {} steps, "
                "steadily (exponential growth), by a factor {:.3g} (limit "
                "coupling.breathing_rise = {}; energy growth rate {:.3g} "
                "per step, an e-fold of the amplitude every {:.0f} steps). This is the "
                "breathing mode of a soft, heavy fluid-filled shell (lsm_shell: small k, "
                "large mass; the paper's shell with the neutrally buoyant mass below "
                "s ~ 20), which grows from round-off into garbage, or a body ringing that "
                "drives it. Damp the shell's deformation without dragging its rigid motion "
                "(bodies.{}.internal_damping; 0.05 holds the paper's shell), stiffen or "
                "lighten it, damp a ringing substrate (bodies.<substrate>.damping), or set "
                "coupling.breathing_window: 0 knowingly (docs/modules/"
                "coupling_bounce_back.md, \"Soft shells\")",
                c.watch.run_windows(), c.watch.window(), c.watch.run_rise(), params.breathing_rise,
                c.watch.growth_rate(), 2.0 / c.watch.growth_rate(), name));
      }
      if (params.max_volume_change > 0 && !(std::abs(change) <= params.max_volume_change)) {
        throw NumericalInstability(
            step.step, "geometry_update", "bounce_back", where(), change,
            fmt::format(
                "the enclosed fluid's volume changed by {:+.3g} % since the start (limit "
                "coupling.max_volume_change = {}). The fluid inside is nearly incompressible, "
                "so this is a leak of the enclosed fluid, a growing breathing mode of a soft "
                "heavy shell (lsm_shell: small k, large mass) or loads that crush the shell. "
                "Damp the shell's deformation without dragging its rigid motion "
                "(bodies.{}.internal_damping; 0.05 holds the paper's shell), stiffen or "
                "lighten it, lower the loads, or raise coupling.max_volume_change knowingly "
                "(docs/modules/coupling_bounce_back.md, \"Soft shells\")",
                100.0 * change, params.max_volume_change, name));
      }
    }
}

} // namespace capsim::coupling::detail
