// Bell adhesion: small helpers shared by the step (src/bell.cpp) and the step with model
// options (src/bell_options.cpp). Internal to the module.
#pragma once

#include <capsim/core/rng.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace capsim::adhesion::bell_detail {

inline std::uint64_t pair_entity(std::int32_t a_node, std::int32_t b_node) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a_node)) << 32) |
         static_cast<std::uint64_t>(static_cast<std::uint32_t>(b_node));
}

// k dt = exp(log_k_dt) with std::exp (scalar paths; inf for a huge stretch, 0 for NaN).
inline double hazard_step_exact(double log_k_dt) {
  return std::isnan(log_k_dt) ? 0.0 : std::exp(log_k_dt);
}

// The rupture threshold E ~ Exp(1) of a bond formed at `step` (u in (0, 1): E in (0, 37.5]).
// Bonds set from outside without hazard state use step 2^64 - 1, never a simulation step.
inline constexpr std::uint64_t kInitialThresholdStep = ~std::uint64_t(0);
inline double threshold(const CounterRng& rupture, std::uint64_t step, std::int32_t a_node,
                        std::int32_t b_node) {
  return -std::log(rupture.uniform(step, pair_entity(a_node, b_node)));
}

// Grows v to at least n elements (never shrinks; no allocation once large enough).
template <class T>
inline void grow_to(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(std::max(n, 2 * v.size()));
}

// Cell-list cells of edge >= r_cut / 2, a query scans 5 cells along each axis: ~1/3 fewer
// distance tests than r_cut-sized cells on a flat substrate.
inline constexpr int kCellSubdivisions = 2;

} // namespace capsim::adhesion::bell_detail
