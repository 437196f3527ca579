// The icosphere of capsim/solid/icosphere.hpp.
#include <capsim/solid/icosphere.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace capsim::solid {

Icosphere make_icosphere(int level) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Icosphere s;
  s.vertices = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (Vec3& v : s.vertices) {
    const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (double& c : v)
      c /= n;
  }
  s.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> mid;
    auto midpoint = [&](std::int32_t a, std::int32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      Vec3 m;
      for (int c = 0; c < 3; ++c)
        m[std::size_t(c)] =
            s.vertices[std::size_t(a)][std::size_t(c)] + s.vertices[std::size_t(b)][std::size_t(c)];
      const double n = std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
      for (double& c : m)
        c /= n;
      s.vertices.push_back(m);
      const auto id = static_cast<std::int32_t>(s.vertices.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<std::array<std::int32_t, 3>> next;
    next.reserve(s.faces.size() * 4);
    for (const auto& f : s.faces) {
      const std::int32_t ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]),
                         ca = midpoint(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    s.faces = std::move(next);
  }
  // Orient every face outward (right-handed normal along the centroid direction).
  for (auto& f : s.faces) {
    const Vec3 &a = s.vertices[std::size_t(f[0])], &b = s.vertices[std::size_t(f[1])],
               &c = s.vertices[std::size_t(f[2])];
    const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    if (nx * (a[0] + b[0] + c[0]) + ny * (a[1] + b[1] + c[1]) + nz * (a[2] + b[2] + c[2]) < 0)
      std::swap(f[1], f[2]);
  }
  std::map<std::pair<std::int32_t, std::int32_t>, int> edge_set;
  for (const auto& f : s.faces)
    for (int e = 0; e < 3; ++e)
      edge_set[std::minmax(f[std::size_t(e)], f[std::size_t((e + 1) % 3)])]++;
  s.edges.reserve(edge_set.size());
  for (const auto& [e, count] : edge_set)
    s.edges.push_back({e.first, e.second});
  return s;
}

} // namespace capsim::solid
