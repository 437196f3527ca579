// The parts of the contract suites that do not depend on the suite's registry: the schema
// contract, bitwise comparison, and the in-tree fixture of small instances.
#include "contract.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>

namespace capsim::contract {

void check_units(const Schema& schema) {
  for (const auto& spec : schema.specs()) {
    INFO("key " << spec.key);
    if (spec.type == ParamType::Real || spec.type == ParamType::Int || spec.type == ParamType::Vec3)
      CHECK_FALSE(spec.unit.empty());
  }
}

void check_schema(const Schema& schema, const std::string& path) {
  CHECK_NOTHROW(ParamSet::from(schema, {}, path));
  for (const auto& spec : schema.specs()) {
    INFO("key " << spec.key);
    CHECK_FALSE(spec.doc.empty());
    std::vector<ParamValue> bad;
    if (spec.type == ParamType::Real || spec.type == ParamType::Int) {
      if (std::isfinite(spec.min)) bad.push_back(spec.min_exclusive ? spec.min : spec.min - 1);
      if (std::isfinite(spec.max))
        bad.push_back(spec.max_exclusive ? spec.max : spec.max + std::abs(spec.max) + 1);
      if (spec.type == ParamType::Real) bad.push_back(std::numeric_limits<double>::quiet_NaN());
      bad.push_back(std::string("not a number"));
    } else if (spec.type == ParamType::String) {
      if (!spec.choices.empty()) bad.push_back(std::string("no-such-choice"));
      bad.push_back(1.5);
    } else if (spec.type == ParamType::Bool) {
      bad.push_back(2.5);
    } else if (spec.type == ParamType::Vec3) {
      bad.push_back(1.5);
      if (std::isfinite(spec.min)) bad.push_back(Vec3{spec.min - 1, 0, 0});
      bad.push_back(Vec3{0, std::numeric_limits<double>::quiet_NaN(), 0});
    }
    for (const auto& v : bad) {
      INFO("value " << format_value(v));
      try {
        (void)ParamSet::from(schema, {{spec.key, v}}, path);
        FAIL("accepted");
      } catch (const ConfigError& e) {
        CHECK(e.key_path() == path + "." + spec.key);
      }
    }
  }
  try {
    (void)ParamSet::from(schema, {{"definitely_not_a_key", 1.0}}, path);
    FAIL("unknown key accepted");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == path + ".definitely_not_a_key");
  }
}

template <class Interface>
void check_info(const ModuleInfo<Interface>& info, const std::string& path) {
  CHECK_FALSE(info.summary.empty());
  CHECK_FALSE(info.doc.empty());
  check_schema(info.schema, path);
}
template void check_info(const ModuleInfo<Fluid>&, const std::string&);
template void check_info(const ModuleInfo<ElasticBody>&, const std::string&);
template void check_info(const ModuleInfo<Coupling>&, const std::string&);
template void check_info(const ModuleInfo<Adhesion>&, const std::string&);

bool same_bits(const std::vector<double>& a, const std::vector<double>& b,
               const std::string& what) {
  if (a.size() != b.size()) {
    UNSCOPED_INFO(what << ": " << a.size() << " vs " << b.size() << " values");
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) {
      UNSCOPED_INFO(what << "[" << i << "]: " << a[i] << " vs " << b[i]);
      return false;
    }
  return true;
}

ParamSet adhesion_params(const std::string& name) {
  const auto bodies = modules_of(ModuleKind::Body);
  if (bodies.empty()) return ParamSet::from(suite().registry.adhesion(name).schema, {});
  const Scene scene = load_scene_string(
      "bodies:\n  - {name: a, model: " + bodies[0] + "}\n  - {name: b, model: " + bodies[0] +
          "}\nadhesion:\n  - {name: glue, between: [a, b], " + section(name).substr(1) + "\n",
      suite().registry);
  return scene.adhesion.at(0).params;
}

Suite builtin_fixture() {
  Suite s;
  register_builtin_modules(s.registry);
  s.small = {
      {"lbm_d3q19", "nx: 6, ny: 5, nz: 4, tau: 0.8, top_wall: false, bottom_wall: false"},
      {"lsm_shell", "center: [0, 0, 0], radius: 3.0, layers: 2, layer_spacing: 1.0, "
                    "subdivisions: 1, k: 1.0e-3"},
      {"lsm_substrate", "nx: 4, ny: 3, nz: 3, k: 1.0e-3"},
      {"rigid_body", "shape: ellipsoid, center: [0.5, -0.25, 0.125], semi_axes: [3.0, 2.0, 1.5], "
                     "subdivisions: 1, motion: free, velocity: [1.0e-3, 0, 0], "
                     "angular_velocity: [0, 2.0e-3, 1.0e-3]"},
      {"bell", "k_on: 5.0e-2, k_off: 1.0e-2"},
  };
  // Left empty in a build without lbm_d3q19 or lsm_shell (the coupling cases say so).
  if (s.registry.find("lbm_d3q19") && s.registry.find("lsm_shell")) {
    s.coupling_scene = R"(run: {seed: 1}
fluid: {model: lbm_d3q19, nx: 14, ny: 14, nz: 14, tau: 1.0, top_wall: false, bottom_wall: false}
bodies:
  - {name: capsule, model: lsm_shell, center: [7.3, 6.8, 7.15], radius: 4.0, layers: 2,
     layer_spacing: 1.5, subdivisions: 2, k: 0.02, mass: 3.0}
)";
  }
  return s;
}

} // namespace capsim::contract
