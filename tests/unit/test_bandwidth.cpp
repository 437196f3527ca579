// The in-place copy reference of the benchmarks (capsim/core/bandwidth.hpp): one sweep moves
// direction k of every cell to direction q-1-k with its sign flipped, two sweeps restore the
// array bit for bit, at any thread count; the traffic model is 2 * 8 * q bytes per cell.
#include <capsim/core/bandwidth.hpp>

#include <catch2/catch.hpp>

#include <vector>

TEST_CASE("in-place copy: a sweep reverses the directions of every cell, two restore them",
          "[bandwidth]") {
  for (int threads : {1, 2}) {
    for (int q : {19, 4}) {
      const std::size_t n = 1237; // not a multiple of the block
      capsim::InPlaceCopy c(n, q, threads);
      std::vector<double> before(n * std::size_t(q));
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < q; ++k)
          before[std::size_t(k) * n + i] = c.value(i, k);
      c.sweep();
      bool reversed = true;
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < q; ++k)
          reversed = reversed && c.value(i, k) == -before[std::size_t(q - 1 - k) * n + i];
      CHECK(reversed);
      c.sweep();
      bool restored = true;
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < q; ++k)
          restored = restored && c.value(i, k) == before[std::size_t(k) * n + i];
      CHECK(restored);
      CHECK(c.bytes_per_sweep() == 16.0 * q * double(n));
      CHECK(c.time(3) >= 0.0);
    }
  }
}
