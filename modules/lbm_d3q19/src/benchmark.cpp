// benchmark.cpp -- `capsim bench lbm`: D3Q19 update rate against a copy kernel.
//
// For each grid and thread count the same process measures
//   (a) a full fluid step (apply_boundaries + collide_stream) of the paper's shear cell
//       (walls on, top wall moving), and
//   (b) a pure copy over the same two-lattice layout: 19 streams read at the pull offsets and
//       19 streams written, per interior cell, with the same (z, y) row split and threads.
// (b) moves the same population volume as (a) with no arithmetic, so MLUPS(a)/MLUPS(b) says
// how close the kernel is to the memory-bandwidth bound (the fluid additionally writes the 4
// macroscopic fields, about 10% more traffic). Each number is the median of several
// repetitions; the machine may be shared, so medians, not best times, are reported.
#include <capsim/fluid/lbm_d3q19.hpp>

#include "d3q19_kernel.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ostream>
#include <string>
#include <vector>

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
        }(std::make_index_sequence<k::Q>{});
      }
    }
}

struct Case {
  int nx, ny, nz, threads;
  double mlups = 0, copy_mlups = 0;
};

bool parse_int(const std::string& s, int& v) {
  char* end = nullptr;
  const long r = std::strtol(s.c_str(), &end, 10);
  if (!end || *end != '\0' || r < 1 || r > 1000000) return false;
  v = int(r);
  return true;
}
} // namespace

int run_benchmark(const std::vector<std::string>& args, std::ostream& out) {
  bool json = false, quick = false;
  int steps_override = 0, reps = 0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--json") json = true;
    else if (a == "--quick") quick = true;
    else if ((a == "--steps" || a == "--reps") && i + 1 < args.size()) {
      int v = 0;
      if (!parse_int(args[++i], v)) {
        out << "bench lbm: " << a << " needs a positive integer, got '" << args[i] << "'\n";
        return 2;
      }
      (a == "--steps" ? steps_override : reps) = v;
    } else {
      out << "bench lbm: unknown argument '" << a
          << "'\nusage: bench lbm [--json] [--quick] [--steps N] [--reps N]\n";
      return 2;
    }
  }
  if (reps == 0) reps = quick ? 3 : 7;

  std::vector<Case> cases = {{70, 40, 46, 1}, {70, 40, 46, 2}, {128, 128, 128, 1},
                             {128, 128, 128, 2}};
  for (std::size_t ci = 0; ci < cases.size();) {
    const int nx = cases[ci].nx, ny = cases[ci].ny, nz = cases[ci].nz;
    const double cells = double(nx) * ny * nz;
    // About 0.25 s (quick: 0.05 s) of work per repetition at ~30 MLUPS.
    const int steps = steps_override
                          ? steps_override
                          : std::max(2, int((quick ? 1.5e6 : 7.5e6) / cells));
    LbmD3Q19 fluid(LbmD3Q19Params{.nx = nx, .ny = ny, .nz = nz, .tau = 1.0,
                                  .top_wall_velocity = 1e-4});
    const std::size_t block = k::padded_block(nx, ny, nz);
    std::vector<double> a(std::size_t(k::Q) * block, 1.0), b(std::size_t(k::Q) * block, 0.0);
    for (; ci < cases.size() && cases[ci].nx == nx && cases[ci].ny == ny && cases[ci].nz == nz;
         ++ci) {
      Case& c = cases[ci];
      StepInfo info;
      info.threads = c.threads;
      std::vector<double> t_fluid, t_copy;
      for (int w = 0; w < 2; ++w) { // warm-up: page faults, thread pool
        fluid.apply_boundaries(info, nullptr);
        fluid.collide_stream(info);
        copy_step(a.data(), b.data(), block, nx, ny, nz, c.threads);
      }
      for (int r = 0; r < reps; ++r) {
        auto t0 = Clock::now();
        for (int s = 0; s < steps; ++s) {
          info.step = s;
          fluid.apply_boundaries(info, nullptr);
          fluid.collide_stream(info);
        }
        auto t1 = Clock::now();
        double* src = a.data();
        double* dst = b.data();
        for (int s = 0; s < steps; ++s) {
          copy_step(src, dst, block, nx, ny, nz, c.threads);
          std::swap(src, dst);
        }
        auto t2 = Clock::now();
        t_fluid.push_back(std::chrono::duration<double>(t1 - t0).count());
        t_copy.push_back(std::chrono::duration<double>(t2 - t1).count());
      }
      c.mlups = cells * steps / median(t_fluid) / 1e6;
      c.copy_mlups = cells * steps / median(t_copy) / 1e6;
    }
  }

  if (json) {
    out << "{\"benchmark\": \"lbm\", \"model\": \"lbm_d3q19\", \"reps\": " << reps
        << ", \"statistic\": \"median\", \"cases\": [";
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      out << (i ? ", " : "")
          << fmt::format("{{\"nx\": {}, \"ny\": {}, \"nz\": {}, \"precision\": \"double\", "
                         "\"threads\": {}, \"mlups\": {:.3f}, \"copy_mlups\": {:.3f}, "
                         "\"ratio\": {:.3f}}}",
                         c.nx, c.ny, c.nz, c.threads, c.mlups, c.copy_mlups,
                         c.mlups / c.copy_mlups);
    }
    out << "]}\n";
  } else {
    out << fmt::format("# lbm_d3q19: full step (boundaries + collide/stream) vs copy of 19+19 "
                       "doubles/cell; medians of {} repetitions\n",
                       reps);
    out << fmt::format("{:>12} {:>9} {:>7} {:>9} {:>11} {:>6}\n", "size", "precision", "threads",
                       "MLUPS", "copy_MLUPS", "ratio");
    for (const Case& c : cases)
      out << fmt::format("{:>12} {:>9} {:>7} {:>9.2f} {:>11.2f} {:>6.3f}\n",
                         fmt::format("{}x{}x{}", c.nx, c.ny, c.nz), "double", c.threads, c.mlups,
                         c.copy_mlups, c.mlups / c.copy_mlups);
  }
  return 0;
}

} // namespace capsim::lbm
