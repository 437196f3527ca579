// rigid_body: closed surface meshes from ASCII STL and OBJ files.
#include <capsim/body/rigid_body.hpp>

#include <capsim/core/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

namespace capsim::body {

namespace {

SurfaceMesh read_stl(std::istream& in, const std::string& path) {
  SurfaceMesh m;
  std::map<Vec3, std::int32_t> index; // bit-identical coordinates are one vertex
  std::string word;
  std::array<std::int32_t, 3> face{};
  int corner = 0;
  std::size_t line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    std::istringstream ls(line);
    if (!(ls >> word) || word != "vertex") continue;
    Vec3 v;
    if (!(ls >> v[0] >> v[1] >> v[2]))
      throw IoError(fmt::format("{}:{}: a 'vertex' line needs three numbers", path, line_no));
    auto [it, added] = index.emplace(v, std::int32_t(m.vertices.size()));
    if (added) m.vertices.push_back(v);
    face[std::size_t(corner++)] = it->second;
    if (corner == 3) {
      m.faces.push_back(face);
      corner = 0;
    }
  }
  if (corner != 0)
    throw IoError(fmt::format("{}: the last facet has {} vertices, not 3", path, corner));
  return m;
}

SurfaceMesh read_obj(std::istream& in, const std::string& path) {
  SurfaceMesh m;
  std::size_t line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    std::istringstream ls(line);
    std::string word;
    if (!(ls >> word)) continue;
    if (word == "v") {
      Vec3 v;
      if (!(ls >> v[0] >> v[1] >> v[2]))
        throw IoError(fmt::format("{}:{}: a 'v' line needs three numbers", path, line_no));
      m.vertices.push_back(v);
    } else if (word == "f") {
      std::vector<std::int32_t> poly;
      for (std::string tok; ls >> tok;) {
        long k = 0;
        try {
          k = std::stol(tok.substr(0, tok.find('/')));
        } catch (const std::exception&) {
          throw IoError(fmt::format("{}:{}: bad face index '{}'", path, line_no, tok));
        }
        const long n = long(m.vertices.size());
        const long i = k > 0 ? k - 1 : n + k;
        if (k == 0 || i < 0 || i >= n)
          throw IoError(fmt::format("{}:{}: face index {} outside 1..{}", path, line_no, k, n));
        poly.push_back(std::int32_t(i));
      }
      if (poly.size() < 3)
        throw IoError(fmt::format("{}:{}: a face needs 3 or more vertices", path, line_no));
      for (std::size_t j = 1; j + 1 < poly.size(); ++j) // fan
        m.faces.push_back({poly[0], poly[j], poly[j + 1]});
    }
  }
  return m;
}

} // namespace

SurfaceMesh read_surface_mesh(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open the mesh file (key {})", path, key));
  std::string first;
  in >> first;
  in.seekg(0);
  SurfaceMesh m = first == "solid" ? read_stl(in, path) : read_obj(in, path);
  if (m.faces.size() < 4)
    throw ConfigError(key, path, "a closed triangulated surface", "",
                      fmt::format("the file has {} triangles", m.faces.size()));
  // Closed and consistently oriented: each directed edge once, and its reverse once.
  std::map<std::pair<std::int32_t, std::int32_t>, int> directed;
  for (const auto& f : m.faces)
    for (std::size_t e = 0; e < 3; ++e) {
      const std::int32_t a = f[e], b = f[(e + 1) % 3];
      if (a == b)
        throw ConfigError(key, path, "a closed triangulated surface", "",
                          "a degenerate triangle (repeated vertex)");
      ++directed[{a, b}];
    }
  for (const auto& [e, count] : directed) {
    const auto it = directed.find({e.second, e.first});
    if (count != 1 || it == directed.end() || it->second != 1)
      throw ConfigError(key, path, "a closed, consistently oriented triangulated surface", "",
                        fmt::format("edge ({}, {}) is not shared by exactly two triangles of "
                                    "opposite orientation (vertices from 0)",
                                    e.first, e.second));
  }
  // Outward: the enclosed volume is positive.
  if (polyhedron_mass_properties(m).volume < 0)
    for (auto& f : m.faces)
      std::swap(f[1], f[2]);
  if (!(polyhedron_mass_properties(m).volume > 0))
    throw ConfigError(key, path, "a surface enclosing a volume", "", "zero enclosed volume");
  return m;
}

} // namespace capsim::body
