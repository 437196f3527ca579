// The in-place copy reference: see capsim/core/bandwidth.hpp.
#include <capsim/core/bandwidth.hpp>

#include <capsim/core/error.hpp>

#include <algorithm>
#include <chrono>

namespace capsim {

namespace {
// Cells per block: 512 cells of 19 planes are 76 KiB, inside a core's L2 cache.
constexpr std::size_t kBlock = 512;

void sweep_block(double* a, std::size_t n, int q, std::size_t i0, std::size_t i1) {
  for (int k = 0; k < q / 2; ++k) {
    double* lo = a + std::size_t(k) * n;
    double* hi = a + std::size_t(q - 1 - k) * n;
#pragma omp simd
    for (std::size_t i = i0; i < i1; ++i) {
      const double t = lo[i];
      lo[i] = -hi[i];
      hi[i] = -t;
    }
  }
  if (q % 2) {
    double* mid = a + std::size_t(q / 2) * n;
#pragma omp simd
    for (std::size_t i = i0; i < i1; ++i)
      mid[i] = -mid[i];
  }
}
} // namespace

InPlaceCopy::InPlaceCopy(std::size_t cells, int q, int threads)
    : cells_(cells), q_(q), threads_(std::max(1, threads)) {
  CAPSIM_CHECK(cells > 0 && q > 0, "InPlaceCopy: empty lattice");
  a_.resize(cells_ * std::size_t(q_)); // value-initialised; the loop below places the pages
  double* a = a_.data();
  const auto blocks = std::int64_t((cells_ + kBlock - 1) / kBlock);
  const std::size_t n = cells_;
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (std::int64_t b = 0; b < blocks; ++b) {
    const std::size_t i0 = std::size_t(b) * kBlock, i1 = std::min(n, i0 + kBlock);
    for (int k = 0; k < q; ++k)
      for (std::size_t i = i0; i < i1; ++i)
        a[std::size_t(k) * n + i] = double(k + 1) + 1e-3 * double(i % 97);
  }
}

void InPlaceCopy::sweep() {
  double* a = a_.data();
  const std::size_t n = cells_;
  const int q = q_;
  const auto blocks = std::int64_t((cells_ + kBlock - 1) / kBlock);
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (std::int64_t b = 0; b < blocks; ++b) {
    const std::size_t i0 = std::size_t(b) * kBlock;
    sweep_block(a, n, q, i0, std::min(n, i0 + kBlock));
  }
}

double InPlaceCopy::time(int sweeps) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < sweeps; ++s)
    sweep();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace capsim
