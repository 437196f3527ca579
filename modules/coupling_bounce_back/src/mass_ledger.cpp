// mass_ledger.cpp -- what moving surfaces do to the fluid's mass and momentum: covered cells
// give theirs to the bodies, uncovered cells start at equilibrium with the ledger's correction,
// and the outer fluid's remaining debt is spread over its cells (header: "Mass ledger",
// "Regions").
#include "state.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace capsim::coupling::detail {

namespace {

/// The nodes and barycentric weights of a solid record's crossing.
void record_nodes(const BounceBackState& state, const SolidRecord& r, std::int32_t* id,
                  double* lw) {
  const BodyState& body = state.bodies[r.body];
  for (int k = 0; k < 3; ++k)
    id[k] = body.triangle_nodes[3 * std::size_t(r.tri) + std::size_t(k)];
  lw[1] = r.l1;
  lw[2] = r.l2;
  lw[0] = 1.0 - lw[1] - lw[2];
}

} // namespace

void cover_cells(BounceBackState& state, BounceBackStats& stats, std::uint8_t* flags) {
  if (!state.first) {
    const FluidFields fields = state.fluid->fields();
    for (const SolidRecord& r : state.covered) {
      const std::size_t c = std::size_t(r.cell);
      const double rho = fields.rho[c];
      const double j[3] = {rho * fields.ux[c], rho * fields.uy[c], rho * fields.uz[c]};
      std::int32_t id[3];
      double lw[3];
      record_nodes(state, r, id, lw);
      BodyState& body = state.bodies[r.body];
      for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a)
          body.impulse[3 * std::size_t(id[k]) + std::size_t(a)] += lw[k] * j[a];
      body.impulse_pending = true;
      stats.mass_covered += rho;
      if (state.regions && state.regions[c]) {
        stats.mass_enclosed -= rho;
        --stats.enclosed_cells;
      }
    }
  }
  for (const SolidRecord& r : state.covered)
    flags[std::size_t(r.cell)] = cell_solid;
  stats.covered += state.first ? 0 : std::int64_t(state.covered.size());
}

void uncover_cells(BounceBackState& state, BounceBackStats& stats, const BounceBackParams& params,
                   const std::uint8_t* flags) {
  if (state.uncovered.empty()) return;
  const FluidFields fields = state.fluid->fields();
  const std::uint32_t epoch_uncovered = 2 * state.epoch + 1;
  state.reinit_cell.clear();
  state.reinit_rho.clear();
  state.reinit_ux.clear();
  state.reinit_uy.clear();
  state.reinit_uz.clear();
  // Ledger debt: what the (outer) fluid has lost so far; shared over the cells uncovered now
  // (those of the outer fluid).
  const double debt = -stats.outer_ledger();
  const double share = params.mass_correction ? debt / double(state.uncovered.size()) : 0.0;
  for (const SolidRecord& r : state.uncovered) {
    const std::int64_t c = r.cell;
    const int z = int(c / state.cells_per_layer),
              y = int((c % state.cells_per_layer) / state.extent.nx), x = int(c % state.extent.nx);
    double sum = 0;
    int n = 0, n_enclosed = 0;
    for (int q = 1; q < 19; ++q) {
      const int zz = z + state.c[q][2];
      if (state.beyond_wall(zz)) continue;
      const std::int64_t nb = state.wrap_cell(x + state.c[q][0], y + state.c[q][1], zz);
      if (flags[std::size_t(nb)] != cell_fluid ||
          state.cell_epoch[std::size_t(nb)] == epoch_uncovered)
        continue;
      sum += fields.rho[std::size_t(nb)];
      ++n;
      if (state.regions) n_enclosed += state.regions[nb] != 0;
    }
    double rho = n > 0 ? sum / n : stats.rho_ref;
    // The region of the fluid it joins: enclosed if all its fluid neighbours are; a cell
    // between both is a breach of the enclosing body (it joins the outer fluid).
    const bool enclosed = n_enclosed > 0 && n_enclosed == n;
    if (n_enclosed > 0 && n_enclosed < n) ++stats.region_breaches;
    if (state.regions) state.regions[c] = enclosed ? 1 : 0;
    if (!enclosed) {
      const double lim = params.mass_correction_limit * rho;
      rho += std::clamp(share, -lim, lim);
    }
    std::int32_t id[3];
    double lw[3];
    record_nodes(state, r, id, lw);
    BodyState& body = state.bodies[r.body];
    double u[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        u[a] += lw[k] * body.wall_velocity[3 * std::size_t(id[k]) + std::size_t(a)];
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        body.impulse[3 * std::size_t(id[k]) + std::size_t(a)] -= lw[k] * rho * u[a];
    body.impulse_pending = true;
    state.reinit_cell.push_back(c);
    state.reinit_rho.push_back(rho);
    state.reinit_ux.push_back(u[0]);
    state.reinit_uy.push_back(u[1]);
    state.reinit_uz.push_back(u[2]);
    stats.mass_uncovered += rho;
    if (enclosed) {
      stats.mass_enclosed += rho;
      ++stats.enclosed_cells;
    }
  }
  state.fluid->reinitialise(state.reinit_cell, state.reinit_rho, state.reinit_ux, state.reinit_uy,
                            state.reinit_uz);
  stats.uncovered += std::int64_t(state.uncovered.size());
}

void start_ledger(BounceBackState& state, BounceBackStats& stats, const std::uint8_t* flags) {
  double mass, px, py, pz;
  state.fluid->totals(mass, px, py, pz);
  stats.mass_initial = mass;
  const double nfluid = double(state.cell_count) - double(stats.solid_cells);
  stats.rho_ref = nfluid > 0 ? mass / nfluid : 1.0;
  if (state.regions) stats.enclosed_cells = label_regions(state, flags);
}

void spread_debt(BounceBackState& state, BounceBackStats& stats, const BounceBackParams& params) {
  // The outer fluid's debt the uncovered cells did not take (it is mostly the solid volume's
  // fluctuation on the lattice): spread over the outer fluid's cells at rest, momentum
  // unchanged.
  const double debt = -stats.outer_ledger();
  const double nfluid =
      double(state.cell_count) - double(stats.solid_cells) - double(stats.enclosed_cells);
  if (nfluid > 0 && std::abs(debt) > params.mass_tolerance * stats.mass_initial) {
    // deferred: the fluid's next update adds it (no pass of its own); region 1 (enclosed)
    // gets nothing
    const double drho[2] = {debt / nfluid, 0.0};
    state.fluid->add_density(std::span<const double>(drho, state.regions ? 2 : 1));
    stats.mass_spread += drho[0] * nfluid;
  }
}

} // namespace capsim::coupling::detail
