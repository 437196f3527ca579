// capsim/core/rng.hpp -- counter-based random numbers (Philox4x32-10, from Random123).
//
// A draw is a pure function of (seed, stream, step, entity, k): no state, no sequence. So the
// same bond gets the same random number for any thread count, after a restart, and two
// adhesion models given the same stream compare on equal terms. Streams are named constants
// (below) so that two consumers never share numbers by accident.
// Reference: Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC'11.
#pragma once

#include <Random123/philox.h>

#include <cstdint>

namespace capsim {

/// Registered stream ids. Add new ones at the end; never renumber (restarts depend on them).
namespace streams {
inline constexpr std::uint32_t bond_rupture = 1;
inline constexpr std::uint32_t bond_formation = 2;
inline constexpr std::uint32_t thermal_noise = 3;
inline constexpr std::uint32_t initial_conditions = 4;
inline constexpr std::uint32_t user = 1000; ///< first id free for user modules
} // namespace streams

class CounterRng {
public:
  using Philox = r123::Philox4x32;
  CounterRng(std::uint64_t seed, std::uint32_t stream) {
    key_[0] =
        static_cast<std::uint32_t>(seed) ^ (static_cast<std::uint32_t>(seed >> 32) * 0x9E3779B9u);
    key_[1] = stream;
  }

  /// Four independent 32-bit words for (step, entity, k).
  Philox::ctr_type bits(std::uint64_t step, std::uint64_t entity, std::uint32_t k = 0) const {
    Philox::ctr_type c = {{static_cast<std::uint32_t>(step), static_cast<std::uint32_t>(step >> 32),
                           static_cast<std::uint32_t>(entity),
                           static_cast<std::uint32_t>(entity >> 32) ^ (k << 16)}};
    return Philox()(c, key_);
  }

  /// Uniform double in the open interval (0, 1), 53 random bits.
  double uniform(std::uint64_t step, std::uint64_t entity, std::uint32_t k = 0) const {
    const auto r = bits(step, entity, k);
    const std::uint64_t hi = (static_cast<std::uint64_t>(r[0]) << 21) ^ (r[1] >> 11);
    return (static_cast<double>(hi & ((std::uint64_t(1) << 53) - 1)) + 0.5) * 0x1.0p-53;
  }

private:
  Philox::key_type key_{};
};

} // namespace capsim
