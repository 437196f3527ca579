// capsim/solid/icosphere.hpp -- the triangulated unit sphere every round body is built from.
//
// A regular icosahedron subdivided `level` times, each new vertex (edge midpoint) projected onto
// the unit sphere: 10*4^level + 2 vertices, 30*4^level edges, 20*4^level triangles, every
// triangle counter-clockwise seen from outside (right-handed normal outward). Used by lsm_shell
// (each layer) and rigid_body (sphere and ellipsoid surfaces).
#pragma once

#include <capsim/core/params.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace capsim::solid {

/// A subdivided icosahedron on the unit sphere.
struct Icosphere {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::int32_t, 3>> faces; ///< counter-clockwise seen from outside
  std::vector<std::array<std::int32_t, 2>> edges; ///< each once, a < b
};
/// Subdivides a regular icosahedron `level` times, projecting new vertices onto the sphere.
Icosphere make_icosphere(int level);

} // namespace capsim::solid
