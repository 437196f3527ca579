// state.hpp -- internal: the coupling's state between steps and the steps of one geometry
// update, one declaration per concern (each defined in the source file named beside it).
//
// Cost model. Per step every phase touches only the surface: the triangles of every body
// (rasterised onto the lattice lines that pierce each one, found from the triangle's own
// bounding box), the solid cells of each body (the columns of the body's bounding box), and
// the links. Box-sized arrays exist (an epoch per cell to compare the solid sets of two steps
// without clearing, a 19-bit link mask per cell to drop duplicate links) but are never scanned:
// every entry written is reset through the lists that wrote it. All work arrays keep their
// capacity, so after the first steps nothing is allocated.
#pragma once

#include <capsim/coupling/bounce_back.hpp>

#include "raster.hpp"

#include <capsim/core/growth_watch.hpp>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace capsim::coupling::detail {

inline constexpr double kCs2 = 1.0 / 3.0;

/// The key path of parameter `name` of this coupling ("coupling.name").
std::string key(const BounceBackParams& params, const char* name);

/// A segment with fluid at both ends that crosses a surface. A line grazing a convex surface
/// crosses it twice within one segment (legitimate); crossings of two different surfaces within
/// one segment mean the solid between them is thinner than a link (a leak).
struct ThinWallCandidate {
  std::int64_t lo, hi;
  std::int32_t family;
  std::uint32_t surface; // body << 8 | surface index
};

/// A solid cell of one body and the surface crossing nearest to it in its column.
struct SolidRecord {
  std::int64_t cell;
  std::int32_t tri;
  std::uint16_t body;
  float l1, l2;
};

/// A crossing of a vertical lattice line (z family) for the column classification.
struct ColumnCrossing {
  std::int32_t column;
  std::int32_t tri;
  double z;
  float l1, l2;
  int k;    // highest cell index on the far side of this crossing (walking down)
  int sign; // +1 enters solid walking down (normal up), -1 leaves it
};

/// A crossing of a lattice segment with a triangle, before the flag test (kept for bodies
/// whose nodes did not move since the last update).
struct Crossing {
  std::int64_t cell_fluid, cell_solid; // cell on the fluid side, cell on the solid side
  std::int32_t tri;
  std::int8_t q, family;
  double w[3];
};

/// A list that grows without shrinking: v.size() is the capacity (cached in cap: v.size()
/// divides by sizeof(T)), n the length (appending is a store, the growth out of line).
template <class T>
struct Pool {
  std::vector<T> v;
  std::size_t n = 0, cap = 0;
  [[gnu::noinline]] void grow() {
    v.resize(std::max<std::size_t>(64, 2 * v.size()));
    cap = v.size();
  }
  [[gnu::always_inline]] void append(const T& x) {
    if (n == cap) [[unlikely]]
      grow();
    v.data()[n++] = x;
  }
  const T* begin() const { return v.data(); }
  const T* end() const { return v.data() + n; }
};

/// The links one static body made at its last full pass, replayed while nothing they depend
/// on changed (BodyState::link_cache).
struct LinkCache {
  bool valid = false;
  bool conflict = false; // one of its links lies on another static body's segment
  std::vector<std::int64_t> cell;
  std::vector<std::int8_t> q;
  std::vector<ThinWallCandidate> candidates;
  std::size_t links = 0;
};

/// A closed surface whose fluid-side normals point into the region it encloses (negative
/// signed volume at bind: a capsule's inner layer). The fluid inside is nearly incompressible,
/// so the enclosed volume is an invariant (max_volume_change).
struct Compartment {
  std::uint8_t surface = 0;
  std::size_t t0 = 0, t1 = 0; // its triangles [t0, t1) of BodyState::triangle_nodes
  double volume0 = 0;         // enclosed volume at bind [dx^3]
  // V/V0 at every geometry update, watched for an oscillation that keeps growing (the
  // breathing mode of a soft heavy shell; breathing_window, breathing_rise)
  GrowthWatch watch{1, 2.0};
};

struct BodyState {
  ElasticBody* elastic = nullptr;
  std::size_t node_count = 0;
  // Surfaces as triangles (quads split along their 0-2 diagonal).
  std::vector<std::int32_t> triangle_nodes; // 3 node indices per triangle
  std::vector<std::uint8_t> tri_surface;    // index of the surface each triangle belongs to
  bool closed = true;                       // every surface closed (each edge shared by two faces)
  bool open_surface_checked = false;        // an open surface was found to span the box
  std::vector<Compartment> compartments;
  // Node extent along x, y, z at bind (the plausibility guard allows it to grow by one box
  // length in every periodic direction).
  double extent0[3] = {0, 0, 0};

  // Static-body cache: positions of the last update; when they are bitwise the same
  // (`is_static`), the body's classification records (raw_solid) and crossings are reused and
  // only the flag tests are redone.
  std::vector<double> last_x, last_y, last_z;
  bool positions_known = false, is_static = false;
  bool was_static = false; // `is_static` at the last update (the static set of the transitions)

  // Rasterisation: list [c * 9 + F] holds family F of triangle chunk c (triangles split into
  // `chunks` contiguous ranges, one per thread); read in family order, chunks in order, they
  // are the same sequence for any chunk count.
  std::vector<Tri> triangles;
  std::vector<Pool<Crossing>> crossings;
  int chunks = 0;
  std::vector<Pool<ColumnCrossing>> column_crossings; // z crossings per chunk
  std::vector<ColumnCrossing> sorted_crossings;       // by column (classification work array)
  std::vector<std::int32_t> column_start;             // first sorted crossing of each column

  // Solid cells.
  std::vector<SolidRecord> raw_solid;    // classification output, before deduplication
  std::vector<SolidRecord> solid;        // this body's solid cells after the last update
  std::vector<SolidRecord> next_solid;   // work array of the transitions
  std::vector<SolidRecord> static_solid; // raw_solid deduplicated among the static bodies
  std::int64_t outer_cells = 0;          // cells inside the outer surface (classification)
  bool solid_is_static_solid = false;    // `solid` holds exactly `static_solid`

  // Forces and wall velocities: 3 per node, xyz interleaved.
  std::vector<double> force_prev, force_now; // raw link forces of the last and this step
  std::vector<double> velocity_prev;         // node velocities of the last update
  std::vector<double> wall_velocity;         // the velocities the walls move with this step
  std::vector<double> impulse;               // momentum of covered and uncovered cells
  bool impulse_pending = false;
  bool still = false; // every wall_velocity component is zero (wall velocities are exactly zero)
  std::array<double, 3> force{};
  std::size_t links = 0;

  // Static link cache: while the body is static, its link output (the links and thin-wall
  // candidates find_links made from its crossings) depends only on the cell flags at the two
  // ends of its crossings and on the links earlier bodies made at those cells. Its crossings'
  // cells are marked in BounceBackState::touch (touch_marked); the output is kept
  // (link_cache) and replayed while no covered or uncovered cell and no other body's link lies
  // on a marked cell. The cached nodes and weights are link_nodes/link_weights themselves (a
  // replay leaves them as they are).
  bool touch_marked = false;
  std::vector<std::int64_t> touch_cells;
  LinkCache link_cache;
  // Nodes and weights (3 per link) of the links find_links made from this body's crossings at
  // its last run, in link order (their capacity only grows: written through indices).
  std::vector<std::int32_t> link_nodes;
  std::vector<double> link_weights;

  CouplingStability stability;
};

/// A run of links of one body and where their nodes and weights are.
struct LinkRun {
  std::size_t l0, l1; // links [l0, l1)
  std::size_t offset; // index, in links, of the run's first link in its node/weight array
  std::uint16_t body;
  bool extra; // in extra_link_nodes/extra_link_weights (else the body's link_nodes/weights)
};

struct BounceBackState {
  Fluid* fluid = nullptr;
  GridExtent extent;
  std::int64_t cells_per_layer = 0, cell_count = 0;
  int direction_index[3][3][3]{}; // q of the lattice vector (dx, dy, dz), indexed by d + 1
  int c[19][3]{};                 // lattice vectors c_q
  double w[19]{};                 // lattice weights w_q
  std::vector<BodyState> bodies;
  bool first = true; // the next geometry update is the first

  // Solid sets of two steps compared without clearing: cell_epoch[c] == 2 epoch: solid now;
  // 2 epoch + 1: uncovered now.
  std::vector<std::uint32_t> cell_epoch;
  std::uint32_t epoch = 0;
  // The fluid's region labels (Fluid::cell_regions, written here; mass_regions): 0 the outer
  // fluid, 1 fluid enclosed by closed bodies. Null without mass_regions.
  std::uint16_t* regions = nullptr;
  std::vector<std::uint32_t> link_bits; // bit q: link (cell, q) exists; bit 31: cell verified

  std::vector<SolidRecord> covered, uncovered;
  // Static bodies (positions unchanged since the last update): static_cell[c] = 1 for the cells
  // of their deduplicated solid records (static_solid). Rebuilt when the static set changes.
  std::vector<std::uint8_t> static_cell;
  // The uncovered cells' new state for Fluid::reinitialise.
  std::vector<std::int64_t> reinit_cell;
  std::vector<double> reinit_rho, reinit_ux, reinit_uy, reinit_uz;

  // Per-link data besides BoundaryLinks: body, nodes and weights of the crossing. The links
  // come in runs of one body; a run's nodes and weights are the body's own
  // link_nodes/link_weights (find_links writes them there, and a replayed static body keeps
  // last update's, so ~0.5 MB per step are not copied) or, for verify_links' fallback links
  // and the links of a loaded checkpoint, extra_link_nodes/extra_link_weights.
  std::vector<LinkRun> runs;
  std::vector<std::int32_t> extra_link_nodes; // 3 per link
  std::vector<double> extra_link_weights;     // 3 per link
  std::size_t link_count = 0;
  const std::int32_t* run_nodes(const LinkRun& r) const {
    return (r.extra ? extra_link_nodes.data() : bodies[r.body].link_nodes.data()) + 3 * r.offset;
  }
  const double* run_weights(const LinkRun& r) const {
    return (r.extra ? extra_link_weights.data() : bodies[r.body].link_weights.data()) +
           3 * r.offset;
  }
  std::vector<ThinWallCandidate> thin_candidates;
  // touch[c]: 1 + index of the static body whose crossings have an end at cell c (kMultiTouch:
  // several, or a body index >= 254); 0: none. touch_directions[c] bit q: a crossing of such a
  // body has its fluid-side end at c and direction q. See BodyState::link_cache.
  std::vector<std::uint8_t> touch;
  std::vector<std::uint32_t> touch_directions;
  double max_wall_speed = 0;

  // The fluid is periodic in z too (Fluid::periodic_z): cells wrap in z as in x and y, and no
  // lattice position lies beyond a wall.
  bool z_periodic = false;

  /// The cell of lattice position (x, y, z), every periodic coordinate wrapped into the box
  /// (a body's nodes are unwrapped: it may sit across any periodic seam). z must lie inside
  /// the box unless the fluid is z-periodic (beyond_wall).
  std::int64_t wrap_cell(int x, int y, int z) const {
    auto wrap = [](int& v, int n) {
      if (unsigned(v) >= unsigned(n)) {
        v %= n;
        if (v < 0) v += n;
      }
    };
    wrap(x, extent.nx);
    wrap(y, extent.ny);
    if (z_periodic) wrap(z, extent.nz);
    return x + std::int64_t(extent.nx) * (y + std::int64_t(extent.ny) * z);
  }
  /// Whether height z lies beyond a flat wall (outside the box of a fluid with walls; never in
  /// a z-periodic one): links and neighbours there are the walls'.
  bool beyond_wall(int z) const { return !z_periodic && unsigned(z) >= unsigned(extent.nz); }
  /// "(x, y, z)" of a cell index.
  std::string cell_text(std::int64_t cell) const;
};

// --- surfaces (bounce_back.cpp) ------------------------------------------------------------
/// Signed volume enclosed by triangles [t0, t1) of `tris` (3 node indices each), positive when
/// their normals (right-handed) point outward.
double signed_volume(const NodeSet& nodes, const std::int32_t* tris, std::size_t t0,
                     std::size_t t1);
/// V/V0 - 1 of a compartment of `body`.
double volume_change(const BodyState& body, const Compartment& compartment);

// --- rasterisation and classification (rasterise.cpp) -------------------------------------
/// Node velocities the walls move with (averaged over two steps with `average`, not at the
/// first update) and whether they are all zero (BodyState::still).
void update_wall_velocities(BodyState& body, bool average, bool first);
/// Marks a body static when its nodes are bitwise where they were at the last update, else
/// loads its triangles' vertices for the rasteriser.
void load_triangles(BodyState& body);
/// Crossings of every moving body (one pass per triangle: the 9 line families and the z
/// crossings of the classification), its solid cells (raw_solid).
void rasterise_moving_bodies(BounceBackState& state, int threads);
// Region labels of the fluid cells (mass_regions), at the first geometry update: connected
// components over the 18 lattice links; the largest is the outer fluid (0), all others are
// enclosed (1). Returns the number of enclosed cells.
std::int64_t label_regions(const BounceBackState& state, const std::uint8_t* flags);

// --- solid cells and their transitions (solid_cells.cpp) ----------------------------------
/// The solid set of this update against the last one: flags of uncovered cells set to fluid,
/// state.covered / state.uncovered filled, each body's `solid` replaced. Covered cells keep
/// their fluid flag (the mass ledger takes their content first).
void update_solid_set(BounceBackState& state, std::uint8_t* flags);

// --- links (links.cpp) --------------------------------------------------------------------
/// The links of this update into `links` (cells and directions) and state.runs (nodes and
/// weights); thin-wall candidates into state.thin_candidates.
void build_links(BounceBackState& state, BoundaryLinks& links, const std::uint8_t* flags);
/// NumericalInstability where two different surfaces cross one fluid-fluid segment.
void check_thin_walls(BounceBackState& state, const StepInfo& step);
/// verify_links: adds the links a fluid cell next to solid lacks; returns how many.
std::size_t add_missed_links(BounceBackState& state, BoundaryLinks& links,
                             const std::uint8_t* flags);
/// Sizes the links' velocity and momentum arrays, writes the wall velocities u_w of every link
/// and state.max_wall_speed; returns the link where |u_w| is largest.
std::size_t set_wall_velocities(BounceBackState& state, BoundaryLinks& links);

// --- mass ledger (mass_ledger.cpp) --------------------------------------------------------
/// Covered cells: their momentum to the bodies, their mass out of the ledger; flags to solid.
void cover_cells(BounceBackState& state, BounceBackStats& stats, std::uint8_t* flags);
/// Uncovered cells: equilibrium at the wall velocity with the ledger's correction.
void uncover_cells(BounceBackState& state, BounceBackStats& stats, const BounceBackParams& params,
                   const std::uint8_t* flags);
/// First update: the ledger's reference (initial mass, rho_ref) and the region labels.
void start_ledger(BounceBackState& state, BounceBackStats& stats, const std::uint8_t* flags);
/// Later updates: the outer fluid's debt the uncovered cells did not take, over the outer
/// fluid's cells.
void spread_debt(BounceBackState& state, BounceBackStats& stats, const BounceBackParams& params);

// --- run-time guards (guards.cpp) ---------------------------------------------------------
/// Before rasterising: nodes finite and within a plausible range of the lattice.
void check_node_range(const BounceBackState& state, const BodyState& body, const StepInfo& step);
/// A closed surface must stay between the flat walls.
void check_closed_in_box(const BounceBackState& state, const BodyState& body, const StepInfo& step);
/// First update of a scene at step 0: bodies overlapping (a cell solid in two bodies, or a
/// node deep in another body's solid cells).
void check_initial_overlaps(const BounceBackState& state);
/// First update: at least one fluid cell.
void check_fluid_left(const BounceBackState& state, std::size_t solid_cells);
void check_wall_mach(const BounceBackState& state, const BoundaryLinks& links,
                     std::size_t fastest_link, const BounceBackParams& params,
                     const StepInfo& step);
/// The volume and breathing checks of every compartment.
void check_enclosed_volumes(BounceBackState& state, const BounceBackParams& params,
                            const StepInfo& step);

// --- first-step stability analysis (stability.cpp) ----------------------------------------
void analyse_stability(BounceBackState& state, const BoundaryLinks& links,
                       const BounceBackParams& params, double rho_ref, double dt, double limit);

} // namespace capsim::coupling::detail
