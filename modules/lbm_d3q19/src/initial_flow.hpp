// initial_flow.hpp -- internal: the initial flow of lbm_d3q19 (initial_flow, initial_velocity).
#pragma once

#include <capsim/fluid/lbm_d3q19.hpp>

namespace capsim::lbm {

/// ConfigError naming "<key_path>.initial_flow" (or initial_velocity, body_force,
/// top_wall_start_step) when the initial flow does not fit the walls, the wall motion or the
/// body force.
void validate_initial_flow(const LbmD3Q19Params& params);

/// Velocity of the initial flow at height z (cell centre z; walls at -1/2 and nz - 1/2).
Vec3 initial_velocity(const LbmD3Q19Params& params, double z);

} // namespace capsim::lbm
