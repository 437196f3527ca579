// rasterise.cpp -- rasterisation and classification: the triangles of every moving body onto
// the 9 lattice line families (the crossings links are made from) and the columns of its
// bounding box (its solid cells); the fluid's region labels.
#include "state.hpp"

#include <capsim/core/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

namespace capsim::coupling::detail {

void update_wall_velocities(BodyState& body, bool average, bool first) {
  const NodeSet& nodes = body.elastic->nodes();
  CAPSIM_CHECK(nodes.size() == body.node_count,
               "bounce_back: a body changed its node count after bind");
  for (std::size_t i = 0; i < body.node_count; ++i) {
    const double v[3] = {nodes.vx[i], nodes.vy[i], nodes.vz[i]};
    for (int k = 0; k < 3; ++k) {
      double& wall = body.wall_velocity[3 * i + std::size_t(k)];
      const double previous = body.velocity_prev[3 * i + std::size_t(k)];
      wall = (average && !first) ? 0.5 * (v[k] + previous) : v[k];
      body.velocity_prev[3 * i + std::size_t(k)] = v[k];
    }
  }
  body.still = std::all_of(body.wall_velocity.begin(), body.wall_velocity.end(),
                           [](double x) { return x == 0.0; });
}

void load_triangles(BodyState& body) {
  const NodeSet& nodes = body.elastic->nodes();
  body.is_static = body.positions_known &&
                   std::equal(nodes.x.begin(), nodes.x.end(), body.last_x.begin()) &&
                   std::equal(nodes.y.begin(), nodes.y.end(), body.last_y.begin()) &&
                   std::equal(nodes.z.begin(), nodes.z.end(), body.last_z.begin());
  if (body.is_static) return;
  body.last_x = nodes.x;
  body.last_y = nodes.y;
  body.last_z = nodes.z;
  body.positions_known = true;
  const std::size_t nt = body.triangles.size();
  for (std::size_t t = 0; t < nt; ++t) {
    Tri& tri = body.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const std::int32_t id = body.triangle_nodes[3 * t + std::size_t(k)];
      tri.id[k] = id;
      tri.x[k] = nodes.x[std::size_t(id)];
      tri.y[k] = nodes.y[std::size_t(id)];
      tri.z[k] = nodes.z[std::size_t(id)];
    }
  }
}

namespace {

/// Columns of a body's classification: the integer (X, Y) inside its nodes' x-y bounding box.
struct Columns {
  int X0 = 0, X1 = -1, Y0 = 0, Y1 = -1, ncx = 0;
  bool empty() const { return X0 > X1 || Y0 > Y1; }
};

Columns body_columns(const BodyState& body) {
  const auto& nodes = body.elastic->nodes();
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (std::size_t i = 0; i < body.node_count; ++i) {
    xmin = std::min(xmin, nodes.x[i]);
    xmax = std::max(xmax, nodes.x[i]);
    ymin = std::min(ymin, nodes.y[i]);
    ymax = std::max(ymax, nodes.y[i]);
  }
  Columns c;
  if (body.triangles.empty() || !(xmax >= xmin)) return c;
  c.X0 = int(std::ceil(xmin));
  c.X1 = int(std::floor(xmax));
  c.Y0 = int(std::ceil(ymin));
  c.Y1 = int(std::floor(ymax));
  c.ncx = c.X1 - c.X0 + 1;
  return c;
}

/// Records a z-family crossing of column (U, V) at height z for the column classification. k is
/// the highest cell on the far side (walking down, below the crossing); normal up (side +1):
/// walking down we enter the solid (sign +1), normal down: we leave it.
[[gnu::always_inline]] inline void add_column_crossing(Pool<ColumnCrossing>& out,
                                                       const Columns& cols, int U, int V,
                                                       std::int32_t tri, double z, double l1,
                                                       double l2, int side, int k) {
  ColumnCrossing c;
  c.column = (U - cols.X0) + cols.ncx * (V - cols.Y0);
  c.tri = tri;
  c.z = z;
  c.l1 = float(l1);
  c.l2 = float(l2);
  c.sign = side > 0 ? 1 : -1;
  c.k = k;
  out.append(c);
}

[[gnu::always_inline]] inline void append_crossing(Pool<Crossing>& out, std::int64_t cell_fluid,
                                                   std::int64_t cell_solid, std::int32_t t, int q,
                                                   int family, double l0, double l1, double l2) {
  Crossing r;
  r.cell_fluid = cell_fluid;
  r.cell_solid = cell_solid;
  r.tri = t;
  r.q = std::int8_t(q);
  r.family = std::int8_t(family);
  r.w[0] = l0;
  r.w[1] = l1;
  r.w[2] = l2;
  out.append(r);
}

/// Where the rasteriser's hits go: the family's link list, the column crossings (z family,
/// nullptr: no classification) and the directions +d and -d of every family.
struct HitTarget {
  Pool<Crossing>* out; // indexed by family
  Pool<ColumnCrossing>* columns;
  const Columns& cols;
  int q_plus[9], q_minus[9];
};

/// The one place a hit of line (U, V) of `family` with triangle t becomes a lattice segment:
/// the segment (S0 - 1, S0) holds the crossing, S0 = first lattice point above it; the cell on
/// the normal's side is the fluid end. Hits whose ends leave the z range are the flat walls'.
/// `family` and `f` are compile-time constants where the caller's are.
[[gnu::always_inline]] inline void record_hit(const BounceBackState& state, const HitTarget& to,
                                              const Family& f, int family, const Tri& tri,
                                              std::int32_t t, int U, int V, int side, double l0,
                                              double l1, double l2, double s) {
  const int S0 = first_above(s, side, tri);
  // The far side (below) is z < the first lattice point above the crossing.
  if (family == 2 && to.columns)
    add_column_crossing(*to.columns, to.cols, U, V, t, s, l1, l2, side, S0 - 1);
  int Ss, Sf, q;
  if (side > 0) { // fluid at larger s
    Sf = S0;
    Ss = S0 - 1;
    q = to.q_minus[family];
  } else {
    Ss = S0;
    Sf = S0 - 1;
    q = to.q_plus[family];
  }
  auto coord = [&](int S, int k) { return U * f.alpha[k] + V * f.beta[k] + S * f.d[k]; };
  const int zf = coord(Sf, 2), zs = coord(Ss, 2);
  if (state.beyond_wall(zf) || state.beyond_wall(zs)) return; // the flat walls take it
  append_crossing(to.out[family], state.wrap_cell(coord(Sf, 0), coord(Sf, 1), zf),
                  state.wrap_cell(coord(Ss, 0), coord(Ss, 1), zs), t, q, family, l0, l1, l2);
}

/// The crossings of family F with triangle t (scalar rasteriser).
template <int F>
[[gnu::always_inline]] inline void tri_family(const BounceBackState& state, const HitTarget& to,
                                              const Tri& tri, std::int32_t t) {
  rasterise<F>(tri, [&](const Hit& h) {
    record_hit(state, to, kFamilies[F], F, tri, t, h.U, h.V, h.side, h.l0, h.l1, h.l2, h.s);
  });
}

#ifdef CAPSIM_RASTER_AVX512
/// A hit whose lattice segment the vector lanes worked out (LinkAt): the same records as
/// record_hit makes.
[[gnu::always_inline]] inline void record_lane_hit(const HitTarget& to, const LinkAt& a, int family,
                                                   std::int32_t t, int U, int V, int side,
                                                   double l0, double l1, double l2, double s) {
  if (family == 2 && to.columns)
    add_column_crossing(*to.columns, to.cols, U, V, t, s, l1, l2, side, a.k);
  if (!a.inz) return;
  append_crossing(to.out[family], a.cf, a.cs, t, a.q, family, l0, l1, l2);
}

/// Families 0-7 one per vector lane (rasterise8), family 8 for eight triangles at a time
/// (rasterise_f8), the cases they leave to the scalar path (exact zeros of an edge function,
/// large bounding boxes) by rasterise<F> in their place. Each family has its own list, so the
/// lists hold the same sequences as the scalar path's.
template <std::size_t... F>
void raster_range_vector(const BounceBackState& state, const BodyState& body, std::size_t t0,
                         std::size_t t1, const HitTarget& to, std::index_sequence<F...>) {
  const int nx = state.extent.nx, ny = state.extent.ny, nz = state.extent.nz;
  // The hits' lattice segments are worked out in the vector lanes (LaneGeo) where they can be,
  // for families 0-7 in lanes 0-7 (rasterise8) and family 8 in all lanes (rasterise_f8).
  const int fam8[8] = {0, 1, 2, 3, 4, 5, 6, 7}, fam_f8[8] = {8, 8, 8, 8, 8, 8, 8, 8};
  const bool zp = state.z_periodic;
  const auto geo8 = raster_impl::make_lane_geo(fam8, to.q_plus, to.q_minus, nx, ny, nz, zp);
  const auto geo_f8 = raster_impl::make_lane_geo(fam_f8, to.q_plus, to.q_minus, nx, ny, nz, zp);
  auto emit = [&](const Tri& tri, std::int32_t t, int family, int U, int V, int side, double l0,
                  double l1, double l2, double s, const LinkAt* a) {
    if (a)
      record_lane_hit(to, *a, family, t, U, V, side, l0, l1, l2, s);
    else
      record_hit(state, to, kFamilies[family], family, tri, t, U, V, side, l0, l1, l2, s);
  };
  raster_impl::Lanes8Out o;
  for (std::size_t t = t0; t < t1; ++t) {
    const Tri& tri = body.triangles[t];
    const auto ti = std::int32_t(t);
    const unsigned rest = rasterise8(
        tri, o, geo8,
        [&](int family, int U, int V, int side, double l0, double l1, double l2, double s,
            const LinkAt* a) { emit(tri, ti, family, U, V, side, l0, l1, l2, s, a); });
    if (rest) [[unlikely]]
      ((rest >> F & 1 ? tri_family<int(F)>(state, to, tri, ti) : void()), ...);
  }
  // family 8, eight triangles at a time
  for (std::size_t g = t0; g < t1; g += 8) {
    const int n = int(std::min<std::size_t>(8, t1 - g));
    const Tri* tp[8];
    for (int l = 0; l < n; ++l)
      tp[l] = &body.triangles[g + std::size_t(l)];
    rasterise_f8(
        tp, n, o, geo_f8,
        [&](int l, int U, int V, int side, double l0, double l1, double l2, double s,
            const LinkAt* a) {
          emit(*tp[l], std::int32_t(g) + l, 8, U, V, side, l0, l1, l2, s, a);
        },
        [&](int l) { tri_family<8>(state, to, *tp[l], std::int32_t(g) + l); });
  }
}
#endif

/// One pass over the triangles [t0, t1) for all 9 families (each triangle's vertices loaded
/// once).
template <std::size_t... F>
void raster_range(const BounceBackState& state, const BodyState& body, std::size_t t0,
                  std::size_t t1, const HitTarget& to, std::index_sequence<F...> families) {
#ifdef CAPSIM_RASTER_AVX512
  raster_range_vector(state, body, t0, t1, to, families);
#else
  (void)families;
  for (std::size_t t = t0; t < t1; ++t)
    (tri_family<int(F)>(state, to, body.triangles[t], std::int32_t(t)), ...);
#endif
}

/// Rasterises a body (all families, and the z crossings for the classification) on `threads`
/// threads: the triangles are split into contiguous chunks, one per thread, each with its own
/// lists; read in chunk order they are the single-thread sequence.
void raster_body(const BounceBackState& state, BodyState& body, int threads, const Columns& cols) {
  const std::size_t nt = body.triangles.size();
  const int nch = (threads > 1 && nt >= 256) ? threads : 1;
  if (body.chunks != nch) {
    body.crossings.resize(std::size_t(nch) * 9);
    body.column_crossings.resize(std::size_t(nch));
    body.chunks = nch;
  }
  HitTarget to{nullptr, nullptr, cols, {}, {}};
  for (int f = 0; f < 9; ++f) {
    const int* d = kFamilies[f].d;
    to.q_plus[f] = state.direction_index[d[0] + 1][d[1] + 1][d[2] + 1];
    to.q_minus[f] = state.direction_index[1 - d[0]][1 - d[1]][1 - d[2]];
  }
  Pool<ColumnCrossing>* columns = cols.empty() ? nullptr : body.column_crossings.data();
  auto run = [&](int c) {
    for (int F = 0; F < 9; ++F)
      body.crossings[std::size_t(c) * 9 + std::size_t(F)].n = 0;
    body.column_crossings[std::size_t(c)].n = 0;
    const std::size_t t0 = nt * std::size_t(c) / std::size_t(nch);
    const std::size_t t1 = nt * std::size_t(c + 1) / std::size_t(nch);
    HitTarget chunk = to;
    chunk.out = &body.crossings[std::size_t(c) * 9];
    chunk.columns = columns ? columns + c : nullptr;
    raster_range(state, body, t0, t1, chunk, std::make_index_sequence<9>{});
  };
  if (nch == 1) {
    run(0);
    return;
  }
#pragma omp parallel for schedule(static, 1) num_threads(nch)
  for (int c = 0; c < nch; ++c)
    run(c);
}

/// The column crossings of all chunks sorted by column (a counting sort, stable: chunks in
/// order, each in triangle order) into body.sorted_crossings, column i at
/// [column_start[i], column_start[i + 1]).
void sort_by_column(BodyState& body, std::size_t columns) {
  body.column_start.assign(columns + 1, 0);
  std::size_t total = 0;
  for (int c = 0; c < body.chunks; ++c) {
    for (const ColumnCrossing& z : body.column_crossings[std::size_t(c)])
      body.column_start[std::size_t(z.column) + 1]++;
    total += body.column_crossings[std::size_t(c)].n;
  }
  for (std::size_t i = 0; i < columns; ++i)
    body.column_start[i + 1] += body.column_start[i];
  body.sorted_crossings.resize(total);
  // column_start[i] is used as a cursor, then restored.
  for (int c = 0; c < body.chunks; ++c)
    for (const ColumnCrossing& z : body.column_crossings[std::size_t(c)])
      body.sorted_crossings[std::size_t(body.column_start[std::size_t(z.column)]++)] = z;
  for (std::size_t i = columns; i > 0; --i)
    body.column_start[i] = body.column_start[i - 1];
  body.column_start[0] = 0;
}

/// An open surface must cover every column of the periodic box, or cells beside its edge would
/// face solid cells through no surface (checked once).
void check_open_surface_spans_box(const BounceBackState& state, BodyState& body,
                                  const Columns& cols) {
  if (body.closed || body.open_surface_checked) return;
  std::vector<std::uint8_t> seen(std::size_t(state.cells_per_layer), 0);
  for (int Y = cols.Y0; Y <= cols.Y1; ++Y)
    for (int X = cols.X0; X <= cols.X1; ++X) {
      const std::size_t col =
          std::size_t(X - cols.X0) + std::size_t(cols.ncx) * std::size_t(Y - cols.Y0);
      if (body.column_start[col + 1] > body.column_start[col])
        seen[std::size_t(state.wrap_cell(X, Y, 0))] = 1;
    }
  const auto missing = std::count(seen.begin(), seen.end(), std::uint8_t(0));
  if (missing > 0)
    throw ConfigError(body.elastic->name() + ".surfaces",
                      fmt::format("{} uncovered columns", missing),
                      fmt::format("an open surface spanning all {} x {} columns of the box",
                                  state.extent.nx, state.extent.ny),
                      "",
                      "a surface with an edge (not closed) must span the periodic box "
                      "(a substrate); close it or enlarge it");
  body.open_surface_checked = true;
}

/// Classification of one body from its z crossings, column by column: walking down from above,
/// depth + 1 at a crossing entering solid, - 1 at one leaving it; cells at depth > 0 are solid
/// (body.raw_solid, before deduplication against other bodies), each with the crossing nearest
/// to it in its column. The same walk over the crossings of the surfaces that face outward
/// alone (not a compartment's) counts the cells inside the body's outer surface
/// (body.outer_cells: its solid cells and the fluid it encloses).
void classify_body(const BounceBackState& state, BodyState& body, std::uint16_t body_index,
                   const Columns& cols) {
  body.raw_solid.clear();
  body.outer_cells = 0;
  if (cols.empty()) return;
  std::array<bool, 256> inward{}; // surfaces whose fluid side is the fluid they enclose
  for (const Compartment& c : body.compartments)
    inward[c.surface] = true;
  const int ncy = cols.Y1 - cols.Y0 + 1;
  sort_by_column(body, std::size_t(cols.ncx) * std::size_t(ncy));
  check_open_surface_spans_box(state, body, cols);
  const int nz = state.extent.nz;
  for (int Y = cols.Y0; Y <= cols.Y1; ++Y)
    for (int X = cols.X0; X <= cols.X1; ++X) {
      const std::size_t col =
          std::size_t(X - cols.X0) + std::size_t(cols.ncx) * std::size_t(Y - cols.Y0);
      const int b = body.column_start[col], e = body.column_start[col + 1];
      if (b == e) continue;
      ColumnCrossing* z = body.sorted_crossings.data() + b;
      const int n = e - b;
      for (int i = 1; i < n; ++i) // insertion sort, descending k then z (a handful per column)
        for (int j = i;
             j > 0 && (z[j].k > z[j - 1].k || (z[j].k == z[j - 1].k && z[j].z > z[j - 1].z)); --j)
          std::swap(z[j], z[j - 1]);
      int depth = 0;
      // highest cell not yet assigned (z-periodic: any height, the cells wrap into the box)
      int top = state.z_periodic ? std::numeric_limits<int>::max() : nz - 1;
      const ColumnCrossing* above = nullptr;
      auto emit = [&](int lo, int hi, const ColumnCrossing* below) {
        if (!state.z_periodic) {
          lo = std::max(lo, 0);
          hi = std::min(hi, nz - 1);
        }
        for (int zc = hi; zc >= lo; --zc) {
          const ColumnCrossing* near = above;
          if (!near || (below && std::abs(below->z - zc) < std::abs(above->z - zc))) near = below;
          body.raw_solid.push_back(
              {state.wrap_cell(X, Y, zc), near->tri, body_index, near->l1, near->l2});
        }
      };
      int outer_depth = 0, outer_top = top;
      auto count = [&](int lo, int hi) {
        if (!state.z_periodic) {
          lo = std::max(lo, 0);
          hi = std::min(hi, nz - 1);
        }
        if (hi >= lo) body.outer_cells += hi - lo + 1;
      };
      for (int i = 0; i < n; ++i) {
        if (depth > 0 && z[i].k < top) emit(z[i].k + 1, top, &z[i]);
        top = std::min(top, z[i].k);
        depth += z[i].sign;
        above = &z[i];
        if (inward[body.tri_surface[std::size_t(z[i].tri)]]) continue;
        if (outer_depth > 0 && z[i].k < outer_top) count(z[i].k + 1, outer_top);
        outer_top = std::min(outer_top, z[i].k);
        outer_depth += z[i].sign;
      }
      if (depth > 0) emit(0, top, nullptr);
      if (outer_depth > 0) count(0, outer_top);
    }
}

} // namespace

void rasterise_moving_bodies(BounceBackState& state, int threads) {
  for (std::size_t bi = 0; bi < state.bodies.size(); ++bi) {
    BodyState& body = state.bodies[bi];
    if (body.is_static) continue;
    const Columns cols = body_columns(body);
    raster_body(state, body, std::max(1, threads), cols);
    classify_body(state, body, std::uint16_t(bi), cols);
  }
}

std::int64_t label_regions(const BounceBackState& state, const std::uint8_t* flags) {
  // Runs once, in initialise(), so its work arrays are not kept.
  const std::size_t n = std::size_t(state.cell_count);
  constexpr std::int32_t unseen = -1;
  std::vector<std::int32_t> component(n, unseen);
  std::vector<std::int64_t> size, queue;
  queue.reserve(n);
  for (std::size_t c0 = 0; c0 < n; ++c0) {
    if (flags[c0] != cell_fluid || component[c0] != unseen) continue;
    const auto id = std::int32_t(size.size());
    std::int64_t count = 0;
    queue.clear();
    queue.push_back(std::int64_t(c0));
    component[c0] = id;
    for (std::size_t h = 0; h < queue.size(); ++h) {
      const std::int64_t c = queue[h];
      ++count;
      const int z = int(c / state.cells_per_layer),
                y = int((c % state.cells_per_layer) / state.extent.nx),
                x = int(c % state.extent.nx);
      for (int q = 1; q < 19; ++q) {
        const int zz = z + state.c[q][2];
        if (state.beyond_wall(zz)) continue;
        const std::int64_t nb = state.wrap_cell(x + state.c[q][0], y + state.c[q][1], zz);
        if (flags[std::size_t(nb)] != cell_fluid || component[std::size_t(nb)] != unseen) continue;
        component[std::size_t(nb)] = id;
        queue.push_back(nb);
      }
    }
    size.push_back(count);
  }
  const auto outer = std::int32_t(std::max_element(size.begin(), size.end()) - size.begin());
  std::int64_t enclosed = 0;
  for (std::size_t c = 0; c < n; ++c) {
    const bool in = component[c] != unseen && component[c] != outer;
    state.regions[c] = in ? 1 : 0;
    enclosed += in;
  }
  return enclosed;
}

} // namespace capsim::coupling::detail
