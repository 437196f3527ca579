// Internal to libcapsim (not installed): small YAML helpers shared by the scene loader and the
// sweep loader, the two places that read YAML.
#pragma once

#include <capsim/core/params.hpp>

#include <string>
#include <vector>
#include <yaml-cpp/yaml.h>

namespace capsim::detail {

/// A node as an error message shows it.
inline std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
  case YAML::NodeType::Scalar: return "'" + n.Scalar() + "'";
  case YAML::NodeType::Sequence: return "(a list)";
  case YAML::NodeType::Map: return "(a mapping)";
  case YAML::NodeType::Null: return "(empty)";
  default: return "(undefined)";
  }
}

/// "did you mean" among `keys` (the Schema's edit-distance suggestion).
inline std::string suggest_in(const std::string& key, const std::vector<std::string>& keys) {
  Schema s;
  for (const auto& k : keys)
    s.text(k, "", "");
  return s.suggest(key);
}

} // namespace capsim::detail
