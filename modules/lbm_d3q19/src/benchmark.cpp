// benchmark.cpp -- `capsim bench lbm`: D3Q19 update rate against a copy kernel.
//
// For each grid and thread count the same process measures, interleaved repetition by
// repetition (so that a load change on a shared machine hits all of them alike):
//   (a) a full fluid step (apply_boundaries + collide_stream) of the paper's shear cell
//       (walls on, top wall moving), nobody reading the fields: the update moves 19 + 19
//       doubles per cell and the fields are left to be computed on demand;
//   (b) the same with fields() read after every step (as the coupling does), so the update
//       also writes rho, ux, uy, uz: 19 + 23 doubles per cell;
//   (c) a pure copy over the same two-lattice layout: 19 streams read at the pull offsets and
//       19 streams written, per interior cell, with the same (z, y) row split and threads,
//       in two versions: plain (a vectorised loop, hardware prefetch only) and with the
//       kernel's software prefetching (same chunking and distances);
//   (d) the in-place copy bound (capsim/core/bandwidth.hpp): one array of 19 planes, every
//       cell's 19 doubles read and written back in place (304 B/cell), the least traffic a
//       single-lattice update can have; the fluid's rate over it is the target figure of an
//       in-place (AA-pattern) kernel.
// (c) moves the same population volume as (a) with no arithmetic; the reference copy rate is
// the faster of its two versions, so (a)/(c) says how close the kernel is to the
// memory-bandwidth bound. Each rate is the median of several repetitions; each ratio is the
// median of the per-repetition ratios (fluid block and copy block of the same repetition run
// back to back). The machine may be shared, so medians, not best times, are reported.
// Thread counts: --threads N measures N threads only; without it, 1 and 2 threads, at most
// OMP_NUM_THREADS when that is set (the kernels' num_threads clause would override it).
//   capsim bench lbm [--json] [--quick] [--steps N] [--reps N] [--threads N] [--size NXxNYxNZ]
#include <capsim/core/bandwidth.hpp>
#include <capsim/fluid/lbm_d3q19.hpp>

#include "d3q19_kernel.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ostream>
#include <string>
#include <vector>

// "No loop-carried dependence" for GCC's vectoriser; clang has no such pragma (its own
// vectoriser needs no hint here).
#if defined(__GNUC__) && !defined(__clang__)
#define CAPSIM_IVDEP _Pragma("GCC ivdep")
#else
#define CAPSIM_IVDEP
#endif

namespace capsim::lbm {

namespace {
namespace k = d3q19;
using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The copy kernel: dst[q][i] = src[q][i - off_q] for every interior cell i, all 19 q.
void copy_step(const double* src, double* dst, std::size_t block, int nx, int ny, int nz,
               int threads) {
  const int px = nx + 2, py = ny + 2;
  std::ptrdiff_t off[k::Q];
  for (int q = 0; q < k::Q; ++q)
    off[q] = k::C[q][0] + std::ptrdiff_t(px) * (k::C[q][1] + std::ptrdiff_t(py) * k::C[q][2]);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads) if (threads > 1)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const std::size_t i0 =
          std::size_t(1) + std::size_t(px) * (std::size_t(y + 1) + std::size_t(py) * (z + 1));
      const double* s[k::Q];
      double* d[k::Q];
      for (int q = 0; q < k::Q; ++q) {
        s[q] = src + q * block + i0 - off[q];
        d[q] = dst + q * block + i0;
      }
#pragma omp simd
      for (int x = 0; x < nx; ++x) {
        [&]<std::size_t... Q>(std::index_sequence<Q...>) {
          ((d[Q][x] = s[Q][x]), ...);
        }
        (std::make_index_sequence<k::Q>{});
      }
    }
}

// The copy with the kernel's software prefetching: chunks of 8 cells, the 19 source lines
// k::kPrefetchRead doubles ahead and the 19 destination lines k::kPrefetchWrite ahead.
void copy_step_prefetch(const double* src, double* dst, std::size_t block, int nx, int ny, int nz,
                        int threads) {
  const int px = nx + 2, py = ny + 2;
  std::ptrdiff_t off[k::Q];
  for (int q = 0; q < k::Q; ++q)
    off[q] = k::C[q][0] + std::ptrdiff_t(px) * (k::C[q][1] + std::ptrdiff_t(py) * k::C[q][2]);
#define CAPSIM_LBM_ALL_Q(X)                                                                        \
  X(0)                                                                                             \
  X(1) X(2) X(3) X(4) X(5) X(6) X(7) X(8) X(9) X(10) X(11) X(12) X(13) X(14) X(15) X(16) X(17) X(18)
#define CAPSIM_LBM_PTR(q)                                                                          \
  const double* const s##q = src + q * block + i0 - off[q];                                        \
  double* const d##q = dst + q * block + i0;
#define CAPSIM_LBM_COPY(q) d##q[x] = s##q[x];
#define CAPSIM_LBM_PREFETCH(q)                                                                     \
  k::prefetch_ahead<false>(s##q + x0, k::kPrefetchRead);                                           \
  k::prefetch_ahead<true>(d##q + x0, k::kPrefetchWrite);
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads) if (threads > 1)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const std::size_t i0 =
          std::size_t(1) + std::size_t(px) * (std::size_t(y + 1) + std::size_t(py) * (z + 1));
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_PTR)
      int x0 = 0;
      for (; x0 + 8 <= nx; x0 += 8) {
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_PREFETCH)
        CAPSIM_IVDEP
        for (int x = x0; x < x0 + 8; ++x) {
          CAPSIM_LBM_ALL_Q(CAPSIM_LBM_COPY)
        }
      }
      CAPSIM_IVDEP
      for (int x = x0; x < nx; ++x) {
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_COPY)
      }
    }
#undef CAPSIM_LBM_PREFETCH
#undef CAPSIM_LBM_COPY
#undef CAPSIM_LBM_PTR
#undef CAPSIM_LBM_ALL_Q
}

struct Case {
  int nx, ny, nz, threads;
  double mlups = 0, fields_mlups = 0, copy_plain = 0, copy_prefetch = 0;
  double ratio = 0, fields_ratio = 0;    // medians of per-repetition ratios
  double inplace = 0, inplace_ratio = 0; // the in-place copy bound and fluid / bound
  double copy() const { return std::max(copy_plain, copy_prefetch); }
};

bool parse_int(const std::string& s, int& v) {
  char* end = nullptr;
  const long r = std::strtol(s.c_str(), &end, 10);
  if (!end || *end != '\0' || r < 1 || r > 1000000) return false;
  v = int(r);
  return true;
}

// "70x40x46" -> {70, 40, 46}.
bool parse_size(const std::string& s, std::array<int, 3>& n) {
  std::size_t a = 0;
  for (int d = 0; d < 3; ++d) {
    const std::size_t b = d < 2 ? s.find('x', a) : s.size();
    if (b == std::string::npos || !parse_int(s.substr(a, b - a), n[std::size_t(d)]) ||
        n[std::size_t(d)] > 1024)
      return false;
    a = b + 1;
  }
  return true;
}

constexpr const char* kUsage = "usage: capsim bench lbm [--json] [--quick] [--steps N] [--reps N] "
                               "[--threads N] [--size NXxNYxNZ]\n"
                               "  --threads N   measure N threads only (default: 1 and 2, at "
                               "most OMP_NUM_THREADS when set)\n"
                               "  --size        one grid instead of 70x40x46 and 128x128x128\n";

struct Options {
  bool json = false, quick = false;
  int steps = 0, reps = 0, threads = 0; // 0: the default
  std::array<int, 3> size{0, 0, 0};     // 0: both default grids
};

// Reads the arguments; returns -1 to go on, else the exit code (help printed, or an error).
int parse_options(const std::vector<std::string>& args, Options& o, std::ostream& out) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--json")
      o.json = true;
    else if (a == "--quick")
      o.quick = true;
    else if (a == "--help" || a == "-h") {
      out << kUsage;
      return 0;
    } else if ((a == "--steps" || a == "--reps" || a == "--threads") && i + 1 < args.size()) {
      int v = 0;
      if (!parse_int(args[++i], v) || (a == "--threads" && v > 1024)) {
        out << "bench lbm: " << a << " needs a positive integer, got '" << args[i] << "'\n";
        return 2;
      }
      (a == "--steps" ? o.steps : a == "--reps" ? o.reps : o.threads) = v;
    } else if (a == "--size" && i + 1 < args.size()) {
      if (!parse_size(args[++i], o.size)) {
        out << "bench lbm: --size needs NXxNYxNZ (each 1 to 1024), got '" << args[i] << "'\n";
        return 2;
      }
    } else {
      out << "bench lbm: unknown argument '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  if (o.reps == 0) o.reps = o.quick ? 3 : 7;
  return -1;
}

// --threads N, or 1 and 2 threads capped by OMP_NUM_THREADS ("4" or "4,2": the first level).
std::vector<int> thread_counts(const Options& o) {
  if (o.threads > 0) return {o.threads};
  int cap = 2;
  if (const char* env = std::getenv("OMP_NUM_THREADS"); env && *env) {
    int v = 0;
    const std::string first = std::string(env).substr(0, std::string(env).find(','));
    if (parse_int(first, v)) cap = std::min(cap, v);
  }
  std::vector<int> counts;
  for (int t = 1; t <= cap; ++t)
    counts.push_back(t);
  return counts;
}

// Measures one case: `steps` fluid steps without and with field reads, and the two copies,
// `reps` times each, back to back.
void measure(Case& c, LbmD3Q19& fluid, LbmD3Q19& fluid_read, std::vector<double>& a,
             std::vector<double>& b, int steps, int reps, std::ostream& out) {
  const int nx = c.nx, ny = c.ny, nz = c.nz;
  const double cells = double(nx) * ny * nz;
  const std::size_t block = k::padded_block(nx, ny, nz);
  StepInfo info;
  info.threads = c.threads;
  double checksum = 0; // keeps the field reads observable
  std::vector<double> t_fluid, t_read, t_copy, t_copy_pf, t_inplace;
  // The in-place bound (capsim/core/bandwidth.hpp): one array, 19 doubles read and written
  // back per cell, the traffic of a single-lattice update.
  InPlaceCopy inplace(std::size_t(nx) * std::size_t(ny) * std::size_t(nz), k::Q, c.threads);
  inplace.sweep();
  for (int w = 0; w < 2; ++w) { // warm-up: page faults, thread pool
    fluid.apply_boundaries(info, nullptr);
    fluid.collide_stream(info);
    fluid_read.apply_boundaries(info, nullptr);
    fluid_read.collide_stream(info);
    checksum += fluid_read.fields().ux[0];
    copy_step(a.data(), b.data(), block, nx, ny, nz, c.threads);
    copy_step_prefetch(a.data(), b.data(), block, nx, ny, nz, c.threads);
  }
  auto seconds = [](Clock::time_point t0, Clock::time_point t1) {
    return std::chrono::duration<double>(t1 - t0).count();
  };
  for (int r = 0; r < reps; ++r) {
    auto t0 = Clock::now();
    for (int s = 0; s < steps; ++s) {
      info.step = s;
      fluid.apply_boundaries(info, nullptr);
      fluid.collide_stream(info);
    }
    auto t1 = Clock::now();
    for (int s = 0; s < steps; ++s) {
      info.step = s;
      fluid_read.apply_boundaries(info, nullptr);
      fluid_read.collide_stream(info);
      checksum += fluid_read.fields().ux[0];
    }
    auto t2 = Clock::now();
    double* src = a.data();
    double* dst = b.data();
    for (int s = 0; s < steps; ++s) {
      copy_step(src, dst, block, nx, ny, nz, c.threads);
      std::swap(src, dst);
    }
    auto t3 = Clock::now();
    for (int s = 0; s < steps; ++s) {
      copy_step_prefetch(src, dst, block, nx, ny, nz, c.threads);
      std::swap(src, dst);
    }
    auto t4 = Clock::now();
    t_inplace.push_back(inplace.time(steps));
    t_fluid.push_back(seconds(t0, t1));
    t_read.push_back(seconds(t1, t2));
    t_copy.push_back(seconds(t2, t3));
    t_copy_pf.push_back(seconds(t3, t4));
  }
  if (!std::isfinite(checksum)) out << "# warning: non-finite fields\n";
  c.mlups = cells * steps / median(t_fluid) / 1e6;
  c.fields_mlups = cells * steps / median(t_read) / 1e6;
  c.copy_plain = cells * steps / median(t_copy) / 1e6;
  c.copy_prefetch = cells * steps / median(t_copy_pf) / 1e6;
  // Ratios from the repetitions in pairs (each fluid block against the reference copy block
  // run right after it), median over the repetitions: a load change between repetitions then
  // cancels instead of skewing one side.
  const std::vector<double>& t_ref = c.copy_prefetch > c.copy_plain ? t_copy_pf : t_copy;
  std::vector<double> q_fluid, q_read;
  for (int r = 0; r < reps; ++r) {
    q_fluid.push_back(t_ref[std::size_t(r)] / t_fluid[std::size_t(r)]);
    q_read.push_back(t_ref[std::size_t(r)] / t_read[std::size_t(r)]);
  }
  c.ratio = median(q_fluid);
  c.fields_ratio = median(q_read);
  c.inplace = cells * steps / median(t_inplace) / 1e6;
  std::vector<double> q_inplace;
  for (int r = 0; r < reps; ++r)
    q_inplace.push_back(t_inplace[std::size_t(r)] / t_fluid[std::size_t(r)]);
  c.inplace_ratio = median(q_inplace);
}

void print_json(const std::vector<Case>& cases, int reps, std::ostream& out) {
  out << "{\"benchmark\": \"lbm\", \"model\": \"lbm_d3q19\", \"reps\": " << reps
      << ", \"statistic\": \"median\", \"cases\": [";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    out << (i ? ", " : "")
        << fmt::format("{{\"nx\": {}, \"ny\": {}, \"nz\": {}, \"precision\": \"double\", "
                       "\"threads\": {}, \"mlups\": {:.3f}, \"copy_mlups\": {:.3f}, "
                       "\"ratio\": {:.3f}, \"fields_each_step_mlups\": {:.3f}, "
                       "\"fields_each_step_ratio\": {:.3f}, \"copy_plain_mlups\": {:.3f}, "
                       "\"copy_prefetch_mlups\": {:.3f}, \"inplace_copy_mlups\": {:.3f}, "
                       "\"inplace_ratio\": {:.3f}}}",
                       c.nx, c.ny, c.nz, c.threads, c.mlups, c.copy(), c.ratio, c.fields_mlups,
                       c.fields_ratio, c.copy_plain, c.copy_prefetch, c.inplace, c.inplace_ratio);
  }
  out << "]}\n";
}

void print_table(const std::vector<Case>& cases, int reps, std::ostream& out) {
  out << fmt::format("# lbm_d3q19: full step (boundaries + collide/stream) vs copy of 19+19 "
                     "doubles/cell; medians of {} repetitions\n",
                     reps);
  out << "# MLUPS: fields not read; +fields: fields() after every step; copy_MLUPS: the faster\n"
         "# of copy_plain (hardware prefetch) and copy_pf (the kernel's software prefetch);\n"
         "# ratio: median over repetitions of copy time / fluid time, each pair run back to "
         "back;\n"
         "# inplace: the in-place copy bound (one array, 19 doubles read and written back per "
         "cell,\n# 304 B/cell: a single-lattice update's traffic) and the fluid's fraction of it\n";
  out << fmt::format("{:>12} {:>9} {:>7} {:>9} {:>11} {:>6} {:>9} {:>6} {:>10} {:>9} {:>8} "
                     "{:>6}\n",
                     "size", "precision", "threads", "MLUPS", "copy_MLUPS", "ratio", "+fields",
                     "ratio", "copy_plain", "copy_pf", "inplace", "ratio");
  for (const Case& c : cases)
    out << fmt::format(
        "{:>12} {:>9} {:>7} {:>9.2f} {:>11.2f} {:>6.3f} {:>9.2f} {:>6.3f} {:>10.2f} {:>9.2f} "
        "{:>8.2f} {:>6.3f}\n",
        fmt::format("{}x{}x{}", c.nx, c.ny, c.nz), "double", c.threads, c.mlups, c.copy(), c.ratio,
        c.fields_mlups, c.fields_ratio, c.copy_plain, c.copy_prefetch, c.inplace, c.inplace_ratio);
}
} // namespace

int run_benchmark(const std::vector<std::string>& args, std::ostream& out) {
  Options o;
  if (const int rc = parse_options(args, o, out); rc >= 0) return rc;
  std::vector<std::array<int, 3>> grids = {{70, 40, 46}, {128, 128, 128}};
  if (o.size[0] > 0) grids = {o.size};
  std::vector<Case> cases;
  for (const auto& g : grids)
    for (const int t : thread_counts(o))
      cases.push_back({g[0], g[1], g[2], t});
  // One pair of fluids and copy buffers per grid, shared by its thread counts.
  for (std::size_t ci = 0; ci < cases.size();) {
    const int nx = cases[ci].nx, ny = cases[ci].ny, nz = cases[ci].nz;
    const double cells = double(nx) * ny * nz;
    // About 0.25 s (quick: 0.05 s) of work per repetition at ~30 MLUPS.
    const int steps = o.steps ? o.steps : std::max(2, int((o.quick ? 1.5e6 : 7.5e6) / cells));
    const LbmD3Q19Params params{
        .nx = nx, .ny = ny, .nz = nz, .tau = 1.0, .top_wall_velocity = 1e-4};
    LbmD3Q19 fluid(params);      // (a) nobody reads the fields
    LbmD3Q19 fluid_read(params); // (b) fields() after every step
    const std::size_t block = k::padded_block(nx, ny, nz);
    std::vector<double> a(std::size_t(k::Q) * block, 1.0), b(std::size_t(k::Q) * block, 0.0);
    for (; ci < cases.size() && cases[ci].nx == nx && cases[ci].ny == ny && cases[ci].nz == nz;
         ++ci)
      measure(cases[ci], fluid, fluid_read, a, b, steps, o.reps, out);
  }
  if (o.json)
    print_json(cases, o.reps, out);
  else
    print_table(cases, o.reps, out);
  return 0;
}

} // namespace capsim::lbm
