// capsim/adhesion/pair_search.hpp -- machinery shared by the adhesion models (not a model).
//
// What it provides
//  - CellList: a uniform-grid binning of one body's adhesive nodes (body B, the substrate),
//    rebuilt every step in O(n) by a counting sort, with the binned coordinates copied into
//    cell order for cache locality. for_each_within() visits every binned node closer than
//    the cut-off to a query point (body A's node) by scanning at most (2m+1)^3 cells. Cells
//    have an edge >= cut-off/m (m = `subdivisions`, 1 by default), so the scan is exact; the
//    test compares it with all pairs. Finer cells (m = 2) test fewer nodes per query.
//  - for_each_chunk(): a deterministic parallel loop. [0, n) is cut into chunks of a FIXED
//    size (independent of the thread count); each chunk writes only its own buffers; the
//    caller then concatenates / reduces the buffers in chunk order. Every floating-point sum
//    is therefore done in the same order for 1 or N threads: bit-identical results.
//  - ForceBuffer + scatter(): per-pair forces on body B's nodes are recorded per chunk and
//    added serially in chunk order (a node of B is touched by many chunks).
//  - ExpRepulsion: the paper's non-specific repulsion U_s(r) = u_s exp(-r/l_s) (eq. 3),
//    truncated at r_cut with the energy shifted so that U_s(r_cut) = 0 (energy continuous;
//    the force jumps from (u_s/l_s) exp(-r_cut/l_s) to 0 at r_cut).
//
//  - Periodic images (PeriodicBox, from Adhesion::period()): along a periodic axis of period
//    L the CellList bins body B's nodes by their wrapped coordinate x - L floor(x / L), its
//    cells tile [0, L) exactly and a query scans them with wrap-around; the callbacks get the
//    query point shifted into the scanned image, so p' - x_j is the minimum-image displacement
//    (exact when L >= 2 cut-off: then at most one image of a node lies within the cut-off;
//    build() throws Error otherwise). minimum_image() and image_of() give the same image for a
//    pair found otherwise (a bond). one_copy_per_site() keeps one copy of each site of a body
//    wider than the period (the paper's substrate, 72x42 nodes over the 70x40 box, repeats its
//    edge rows): along each periodic axis the nodes whose coordinate at bind lies in
//    [c_min, c_min + L - 1e-9 dx). The other nodes keep their elasticity but no adhesion.
//    Without a period (every length 0) nothing is wrapped and distances are plain, bit for bit
//    as the non-periodic code.
//
// Buffers only grow (std::vector::clear keeps capacity): after the first steps no allocation.
#pragma once

#include <capsim/core/error.hpp>
#include <capsim/interfaces/adhesion.hpp>
#include <capsim/interfaces/elastic_body.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <omp.h>

namespace capsim::adhesion {

namespace detail {
/// Whether id[j] == id[0] + j for every j (the nodes are one contiguous range: the loops
/// below then read the coordinates with unit stride instead of gathering them).
inline bool is_contiguous(const std::int32_t* id, std::size_t n) {
  if (n == 0) return true;
  const std::int64_t first = id[0];
  int ok = 1;
#pragma omp simd reduction(min : ok)
  for (std::size_t j = 0; j < n; ++j)
    ok = std::min(ok, std::int64_t(id[j]) == first + std::int64_t(j) ? 1 : 0);
  return ok != 0;
}
/// Node index of local index j: id[j], or first + j for a contiguous range.
template <bool Contiguous>
inline std::size_t node_of(const std::int32_t* id, std::size_t first, std::size_t j) {
  if constexpr (Contiguous)
    return first + j;
  else
    return static_cast<std::size_t>(id[j]);
}
/// Bounding box of the nodes x[id[j]] in one SIMD loop; false if some coordinate sum is not
/// finite (x - x == 0 exactly when x is finite); lo/hi are then meaningless.
template <bool Contiguous = false>
inline bool bounding_box(const double* nx, const double* ny, const double* nz,
                         const std::int32_t* id, std::size_t n, double lo[3], double hi[3]) {
  double lx = std::numeric_limits<double>::max(), ly = lx, lz = lx;
  double hx = std::numeric_limits<double>::lowest(), hy = hx, hz = hx;
  int finite = 1;
  const std::size_t first = n > 0 ? static_cast<std::size_t>(id[0]) : 0;
#pragma omp simd reduction(min : lx, ly, lz, finite) reduction(max : hx, hy, hz)
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = node_of<Contiguous>(id, first, j);
    const double x = nx[i], y = ny[i], z = nz[i], sum = x + y + z;
    finite = std::min(finite, (sum - sum == 0.0) ? 1 : 0);
    lx = std::min(lx, x);
    ly = std::min(ly, y);
    lz = std::min(lz, z);
    hx = std::max(hx, x);
    hy = std::max(hy, y);
    hz = std::max(hz, z);
  }
  lo[0] = lx, lo[1] = ly, lo[2] = lz;
  hi[0] = hx, hi[1] = hy, hi[2] = hz;
  return finite != 0;
}
/// Flat cell index (x fastest) of every node in one SIMD loop: per axis
/// clamp(int((x - origin) * inv), 0, dim - 1). Cell ids are int32.
template <bool Contiguous = false>
inline void cell_ids(const double* nx, const double* ny, const double* nz, const std::int32_t* id,
                     std::size_t n, const double origin[3], const double inv[3], const int dim[3],
                     std::int32_t* cell) {
  const double o0 = origin[0], o1 = origin[1], o2 = origin[2];
  const double i0 = inv[0], i1 = inv[1], i2 = inv[2];
  const int m0 = dim[0] - 1, m1 = dim[1] - 1, m2 = dim[2] - 1, d0 = dim[0], d1 = dim[1];
  const std::size_t first = n > 0 ? static_cast<std::size_t>(id[0]) : 0;
#pragma omp simd
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = node_of<Contiguous>(id, first, j);
    const int cx = std::clamp(static_cast<int>((nx[i] - o0) * i0), 0, m0);
    const int cy = std::clamp(static_cast<int>((ny[i] - o1) * i1), 0, m1);
    const int cz = std::clamp(static_cast<int>((nz[i] - o2) * i2), 0, m2);
    cell[j] = (cz * d1 + cy) * d0 + cx;
  }
}
} // namespace detail

/// The image of coordinate xb (body B) nearest to xa along an axis of period L (0: xb itself):
/// xb + L round((xa - xb) / L). Exactly xb when |xa - xb| < L/2.
inline double image_of(double xa, double xb, double L) {
  return L > 0 ? xb + L * std::nearbyint((xa - xb) / L) : xb;
}

/// The minimum image of a displacement d along an axis of period L (0: d itself):
/// d - L round(d / L). Exactly d when |d| < L/2.
inline double minimum_image(double d, double L) {
  return L > 0 ? d - L * std::nearbyint(d / L) : d;
}

/// Minimum image of (dx, dy, dz) in `box`, in place.
inline void minimum_image(const PeriodicBox& box, double& dx, double& dy, double& dz) {
  dx = minimum_image(dx, box.length[0]);
  dy = minimum_image(dy, box.length[1]);
  dz = minimum_image(dz, box.length[2]);
}

/// Sites of one body wider than the period repeat (a node and its image one period away):
/// returns the ids whose coordinate lies in [c_min, c_min + L - tol) along every periodic axis
/// of `box`, c_min the smallest coordinate of `ids` along it, tol = 1e-9 dx (nodes on a lattice
/// exactly one period apart are the same site; the lower one is kept). Order is kept.
inline std::vector<std::int32_t>
one_copy_per_site(const NodeSet& nodes, std::span<const std::int32_t> ids, const PeriodicBox& box) {
  constexpr double tol = 1e-9;
  std::vector<std::int32_t> out(ids.begin(), ids.end());
  const std::vector<double>* coord[3] = {&nodes.x, &nodes.y, &nodes.z};
  for (int d = 0; d < 3; ++d) {
    if (!box.periodic(d) || out.empty()) continue;
    const std::vector<double>& c = *coord[d];
    double lo = std::numeric_limits<double>::infinity();
    for (std::int32_t i : out)
      lo = std::min(lo, c[std::size_t(i)]);
    const double end = lo + box.length[d] - tol;
    std::erase_if(out, [&](std::int32_t i) { return !(c[std::size_t(i)] < end); });
  }
  return out;
}

/// Uniform-grid cell list over a subset (`ids`) of a NodeSet's nodes.
class CellList {
public:
  /// Bins nodes.{x,y,z}[ids[j]] (j: local index). Cells have an edge >= `cutoff` /
  /// `subdivisions` along every axis with more than one cell; a query scans `subdivisions`
  /// cells on either side. Returns -1, or the local index of the first node with a non-finite
  /// coordinate (nothing is binned then).
  /// The periodic box used by the next build() and by the queries (default: none).
  void set_period(const PeriodicBox& box) {
    period_ = box;
    sorted_ = false;
  }
  const PeriodicBox& period() const { return period_; }

  std::int64_t build(const NodeSet& nodes, std::span<const std::int32_t> ids, double cutoff,
                     int subdivisions = 1) {
    const std::size_t n = ids.size();
    cutoff_ = cutoff;
    reach_ = std::max(1, subdivisions);
    // Bounding box and finiteness in one SIMD loop (x - x == 0 exactly when x is finite);
    // the first bad node is searched only when there is one.
    const double* const nx = nodes.x.data();
    const double* const ny = nodes.y.data();
    const double* const nz = nodes.z.data();
    const std::int32_t* const id = ids.data();
    double lo[3], hi[3];
    const bool contiguous = detail::is_contiguous(id, n);
    const bool finite = contiguous ? detail::bounding_box<true>(nx, ny, nz, id, n, lo, hi)
                                   : detail::bounding_box<false>(nx, ny, nz, id, n, lo, hi);
    if (!finite) {
      for (std::size_t j = 0; j < n; ++j) {
        const auto i = static_cast<std::size_t>(id[j]);
        if (!std::isfinite(nx[i] + ny[i] + nz[i])) {
          clear_cells();
          return static_cast<std::int64_t>(j);
        }
      }
    }
    if (n == 0) {
      clear_cells();
      return -1;
    }
    for (int d = 0; d < 3; ++d)
      if (period_.periodic(d) && !(period_.length[d] >= 2 * cutoff))
        throw Error("adhesion pair search: period " + std::to_string(period_.length[d]) +
                    " dx along axis " + std::to_string(d) + " is shorter than twice the cut-off " +
                    std::to_string(cutoff) + " dx (the minimum image would not be unique)");
    if (period_.any()) wrap_coordinates(nodes, ids, lo, hi);
    // Cell counts: floor(extent / (cutoff / reach)) per axis, capped so that the grid never
    // has many more cells than nodes (a sparse cloud spread over a large region).
    double edge = cutoff / reach_;
    const double max_cells = 64.0 + 8.0 * static_cast<double>(n);
    for (;;) {
      double total = 1;
      for (int d = 0; d < 3; ++d)
        total *= std::max(1.0, std::floor((hi[d] - lo[d]) / edge));
      if (total <= max_cells) break;
      edge *= 1.5;
    }
    for (int d = 0; d < 3; ++d) {
      // A periodic axis: cells tile [0, L) (wrapped coordinates, lo = 0, hi = L).
      origin_[d] = lo[d];
      const double len = hi[d] - lo[d];
      dim_[d] = static_cast<int>(std::max(1.0, std::floor(len / edge)));
      // One cell along an axis: every node is in it and any query scans it (inv = 0).
      inv_[d] = dim_[d] > 1 ? static_cast<double>(dim_[d]) / len : 0.0;
    }
    const std::size_t ncell = std::size_t(dim_[0]) * std::size_t(dim_[1]) * std::size_t(dim_[2]);
    cell_new_.resize(n);
    if (period_.any()) {
      const std::int32_t* const seq = seq_.data(); // 0, 1, ..., n-1: wrapped copies in order
      detail::cell_ids<true>(wx_.data(), wy_.data(), wz_.data(), seq, n, origin_, inv_, dim_,
                             cell_new_.data());
    } else if (contiguous)
      detail::cell_ids<true>(nx, ny, nz, id, n, origin_, inv_, dim_, cell_new_.data());
    else
      detail::cell_ids<false>(nx, ny, nz, id, n, origin_, inv_, dim_, cell_new_.data());
    // Every node in the same cell of the same grid as in the previous build: the counting sort
    // would give the same slots again (it depends on the cell ids only), so the slot order
    // local_ and the cell starts are kept and only node ids and coordinates are refreshed.
    const bool same_cells = sorted_ && ncell + 1 == start_.size() && cell_of_.size() == n &&
                            std::equal(cell_new_.begin(), cell_new_.end(), cell_of_.begin());
    cell_of_.swap(cell_new_);
    local_.resize(n);
    node_.resize(n);
    xs_.resize(n);
    ys_.resize(n);
    zs_.resize(n);
    if (!same_cells) {
      start_.assign(ncell + 1, 0);
      for (std::size_t j = 0; j < n; ++j)
        ++start_[std::size_t(cell_of_[j]) + 1];
      for (std::size_t c = 0; c < ncell; ++c)
        start_[c + 1] += start_[c];
      fill_.assign(start_.begin(), start_.end() - 1);
      for (std::size_t j = 0; j < n; ++j)
        local_[static_cast<std::size_t>(fill_[std::size_t(cell_of_[j])]++)] =
            static_cast<std::int32_t>(j);
      sorted_ = true;
    }
    const std::int32_t* __restrict loc = local_.data();
    std::int32_t* __restrict nd = node_.data();
    double* __restrict xs = xs_.data();
    double* __restrict ys = ys_.data();
    double* __restrict zs = zs_.data();
    if (period_.any()) {
      for (std::size_t s = 0; s < n; ++s) {
        const auto l = std::size_t(loc[s]);
        nd[s] = id[l];
        xs[s] = wx_[l];
        ys[s] = wy_[l];
        zs[s] = wz_[l];
      }
      return -1;
    }
    for (std::size_t s = 0; s < n; ++s) {
      const auto i = static_cast<std::size_t>(id[std::size_t(loc[s])]);
      nd[s] = static_cast<std::int32_t>(i);
      xs[s] = nx[i];
      ys[s] = ny[i];
      zs[s] = nz[i];
    }
    return -1;
  }

  /// Calls f(j, dx, dy, dz, r2) for every binned node j (local index) with r2 < cutoff^2,
  /// where (dx, dy, dz) = p - x_j (the minimum image in a periodic box). Visit order depends
  /// only on the binned positions.
  template <class F>
  void for_each_within(double px, double py, double pz, F&& f) const {
    const double rc2 = cutoff_ * cutoff_;
    for_each_row(px, py, pz, [&](std::size_t s0, std::size_t s1, double qx, double qy, double qz) {
      for (std::size_t s = s0; s < s1; ++s) {
        const double dx = qx - xs_[s], dy = qy - ys_[s], dz = qz - zs_[s];
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < rc2) f(local_[s], dx, dy, dz, r2);
      }
    });
  }

  /// Calls f(s0, s1, qx, qy, qz) for the ranges [s0, s1) of cell-order slots that
  /// for_each_within() scans around p, in the same order (one range per (y, z) row of at most
  /// 2m+1 cells; a row that wraps around a periodic x is cut in two). (qx, qy, qz) is p in the
  /// image of the range: q - x_s is the displacement to use (p itself without a period, or
  /// while p and the range lie in the same image). A caller with its own (e.g. vectorised)
  /// distance test reads the slots through xs(), ys(), zs(), local().
  template <class F>
  void for_each_row(double px, double py, double pz, F&& f) const {
    if (start_.size() < 2) return;
    int lo[3], hi[3];
    double q[3] = {px, py, pz};
    for (int d = 0; d < 3; ++d) {
      if (period_.periodic(d)) { // wrapped query, cells c - m .. c + m taken modulo dim
        const double L = period_.length[d];
        q[d] -= L * std::floor(q[d] / L);
        const int c = std::clamp(static_cast<int>(q[d] * inv_[d]), 0, dim_[d] - 1);
        lo[d] = c - reach_;
        hi[d] = c + reach_;
        continue;
      }
      const int c = query_coord(q[d], d);
      lo[d] = std::max(0, c - reach_);
      hi[d] = std::min(dim_[d] - 1, c + reach_);
      if (lo[d] > hi[d]) return;
    }
    for (int uz = lo[2]; uz <= hi[2]; ++uz) {
      int cz;
      const double qz = q[2] - image(2, uz, cz);
      for (int uy = lo[1]; uy <= hi[1]; ++uy) {
        int cy;
        const double qy = q[1] - image(1, uy, cy);
        // Cells along x are contiguous: one range per (y, z) row and image.
        for (int ux = lo[0]; ux <= hi[0];) {
          int cx0;
          const double qx = q[0] - image(0, ux, cx0);
          const int run = std::min(hi[0] - ux, dim_[0] - 1 - cx0); // cells after cx0 in the image
          const std::size_t c0 = flat(cx0, cy, cz), c1 = flat(cx0 + run, cy, cz);
          const auto s0 = static_cast<std::size_t>(start_[c0]);
          const auto s1 = static_cast<std::size_t>(start_[c1 + 1]);
          if (s1 > s0) f(s0, s1, qx, qy, qz);
          ux += run + 1;
        }
      }
    }
  }

  /// Binned coordinates, local indices and node ids (ids[local]) in cell order (slot s),
  /// valid until the next build.
  const double* xs() const { return xs_.data(); }
  const double* ys() const { return ys_.data(); }
  const double* zs() const { return zs_.data(); }
  const std::int32_t* local() const { return local_.data(); }
  const std::int32_t* node() const { return node_.data(); }

  double cutoff() const { return cutoff_; }
  std::size_t cell_count() const { return start_.empty() ? 0 : start_.size() - 1; }
  std::size_t memory_bytes() const {
    return (start_.capacity() + fill_.capacity() + cell_of_.capacity() + cell_new_.capacity() +
            local_.capacity() + node_.capacity() + seq_.capacity()) *
               sizeof(std::int32_t) +
           (xs_.capacity() + ys_.capacity() + zs_.capacity() + wx_.capacity() + wy_.capacity() +
            wz_.capacity()) *
               sizeof(double);
  }

private:
  // Cell index u along axis d of the scan (unwrapped on a periodic axis) -> the cell (u modulo
  // dim) and the shift of its image (floor(u / dim) L, subtracted from the query point).
  double image(int d, int u, int& cell) const {
    if (!period_.periodic(d)) {
      cell = u;
      return 0.0;
    }
    const int k = (u >= 0 ? u : u - dim_[d] + 1) / dim_[d]; // floor(u / dim)
    cell = u - k * dim_[d];
    return k * period_.length[d];
  }
  // Wrapped coordinates of the nodes (local order) into wx_, wy_, wz_; lo/hi of a periodic
  // axis become 0 and L.
  void wrap_coordinates(const NodeSet& nodes, std::span<const std::int32_t> ids, double lo[3],
                        double hi[3]) {
    const std::size_t n = ids.size();
    wx_.resize(n);
    wy_.resize(n);
    wz_.resize(n);
    seq_.resize(n);
    const std::vector<double>* src[3] = {&nodes.x, &nodes.y, &nodes.z};
    std::vector<double>* dst[3] = {&wx_, &wy_, &wz_};
    for (int d = 0; d < 3; ++d) {
      const double* const x = src[d]->data();
      double* const w = dst[d]->data();
      const double L = period_.length[d];
      if (!period_.periodic(d)) {
        for (std::size_t j = 0; j < n; ++j)
          w[j] = x[std::size_t(ids[j])];
        continue;
      }
      for (std::size_t j = 0; j < n; ++j) {
        const double v = x[std::size_t(ids[j])];
        w[j] = v - L * std::floor(v / L); // in [0, L] (L itself only by rounding)
      }
      lo[d] = 0;
      hi[d] = L;
    }
    for (std::size_t j = 0; j < n; ++j)
      seq_[j] = static_cast<std::int32_t>(j);
  }
  void clear_cells() {
    sorted_ = false;
    start_.clear();
    local_.clear();
    node_.clear();
  }
  // A query point may lie outside the box: clamp in floating point first (no int overflow);
  // -reach..-1 and dim..dim+reach-1 are "just outside", whose neighbour range still touches
  // the border cells; -reach-1 and dim+reach touch none.
  int query_coord(double v, int d) const {
    const double c = std::floor((v - origin_[d]) * inv_[d]);
    return static_cast<int>(std::clamp(c, -1.0 - reach_, static_cast<double>(dim_[d] + reach_)));
  }
  std::size_t flat(int cx, int cy, int cz) const {
    return (std::size_t(cz) * std::size_t(dim_[1]) + std::size_t(cy)) * std::size_t(dim_[0]) +
           std::size_t(cx);
  }

  double cutoff_ = 0;
  int reach_ = 1; // cells scanned on either side of the query's cell
  double origin_[3] = {0, 0, 0};
  double inv_[3] = {0, 0, 0};
  int dim_[3] = {1, 1, 1};
  bool sorted_ = false; // start_, local_ hold the counting sort of cell_of_
  std::vector<std::int32_t> start_, fill_, cell_of_, cell_new_, local_, node_;
  std::vector<double> xs_, ys_, zs_;
  PeriodicBox period_;
  std::vector<double> wx_, wy_, wz_; // wrapped coordinates, local order (periodic box only)
  std::vector<std::int32_t> seq_;    // 0 .. n-1 (periodic box only)
};

/// Number of chunks of size `chunk` that cover [0, n).
inline std::size_t chunk_count(std::size_t n, std::size_t chunk) {
  return chunk == 0 ? 0 : (n + chunk - 1) / chunk;
}

/// Runs body(chunk, begin, end) for the chunks [k*chunk, min(n, (k+1)*chunk)) of [0, n), in
/// parallel on `threads` OpenMP threads (dynamic schedule: the contact region is a small part
/// of a capsule). Chunk boundaries never depend on the thread count. The first exception a
/// chunk throws is rethrown after the loop.
template <class Body>
void for_each_chunk(std::size_t n, std::size_t chunk, int threads, Body&& body) {
  const std::size_t nchunks = chunk_count(n, chunk);
  std::exception_ptr error;
  const int nt = std::max(1, threads);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(nchunks); ++k) {
    try {
      const std::size_t b = std::size_t(k) * chunk;
      body(std::size_t(k), b, std::min(n, b + chunk));
    } catch (...) {
#pragma omp critical(capsim_adhesion_chunk_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

/// Forces on body B's nodes recorded by one chunk, added later in chunk order.
struct ForceBuffer {
  std::vector<std::int32_t> node;
  std::vector<double> fx, fy, fz;
  void clear() {
    node.clear();
    fx.clear();
    fy.clear();
    fz.clear();
  }
  void push(std::int32_t i, double x, double y, double z) {
    node.push_back(i);
    fx.push_back(x);
    fy.push_back(y);
    fz.push_back(z);
  }
  std::size_t size() const { return node.size(); }
  /// Appends n entries to be filled by the caller (a batch); returns the first new index.
  std::size_t grow(std::size_t n) {
    const std::size_t at = node.size();
    node.resize(at + n);
    fx.resize(at + n);
    fy.resize(at + n);
    fz.resize(at + n);
    return at;
  }
  /// Drops the entries from index `n` on (undoes the unused part of grow()).
  void truncate(std::size_t n) {
    node.resize(n);
    fx.resize(n);
    fy.resize(n);
    fz.resize(n);
  }
  std::size_t memory_bytes() const {
    return node.capacity() * sizeof(std::int32_t) +
           (fx.capacity() + fy.capacity() + fz.capacity()) * sizeof(double);
  }
  /// Adds the recorded forces to out.f* (node indices are NodeSet indices).
  void scatter(NodeSet& out) const {
    for (std::size_t k = 0; k < node.size(); ++k) {
      const auto i = static_cast<std::size_t>(node[k]);
      out.fx[i] += fx[k];
      out.fy[i] += fy[k];
      out.fz[i] += fz[k];
    }
  }
};

/// The paper's non-specific repulsion, eq. 3: U_s(r) = u_s exp(-r/l_s), for r < r_cut, with
/// the energy shifted by -U_s(r_cut) so that it is continuous at r_cut. The force is not
/// shifted (it is the paper's force inside the cut-off, zero beyond).
struct ExpRepulsion {
  double u_s = 0;   ///< strength [m dx^2/dt^2]
  double l_s = 1;   ///< decay length [dx]
  double r_cut = 0; ///< cut-off [dx]

  double shift() const { return u_s * std::exp(-r_cut / l_s); }
  double energy(double r) const { return r < r_cut ? u_s * std::exp(-r / l_s) - shift() : 0.0; }
  /// -dU/dr [m dx/dt^2] (positive: pushes the nodes apart), for r < r_cut.
  double force(double r) const { return r < r_cut ? (u_s / l_s) * std::exp(-r / l_s) : 0.0; }
  /// Energy and force of one pair inside r_cut with a single exp() (the hot path).
  void eval_inside(double r, double& energy_out, double& force_out) const {
    const double e = std::exp(-r / l_s);
    energy_out = u_s * e - cached_shift;
    force_out = (u_s / l_s) * e;
  }
  /// Call once after setting the fields (caches U_s(r_cut) for eval_inside).
  void prepare() { cached_shift = shift(); }
  /// Size of the force jump at r_cut (the documented cut-off treatment).
  double force_jump() const { return (u_s / l_s) * std::exp(-r_cut / l_s); }

  double cached_shift = 0; ///< U_s(r_cut), set by prepare()
};

/// Threads a phase should use: StepInfo::threads, or OpenMP's default when it is <= 0.
inline int resolve_threads(int threads) {
  return threads > 0 ? threads : omp_get_max_threads();
}

} // namespace capsim::adhesion
