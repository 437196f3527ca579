#include <capsim/core/error.hpp>
#include <capsim/core/units.hpp>

#include <cmath>
#include <fmt/format.h>

namespace capsim {

Units::Units(double dx_m, double nu_m2_s, double rho_kg_m3, double tau)
    : dx_(dx_m), nu_(nu_m2_s), rho_(rho_kg_m3), tau_(tau) {
  if (!(dx_m > 0) || !std::isfinite(dx_m))
    throw ConfigError("units.dx", fmt::format("{}", dx_m), "(0, inf)", "m");
  if (!(nu_m2_s > 0) || !std::isfinite(nu_m2_s))
    throw ConfigError("units.viscosity", fmt::format("{}", nu_m2_s), "(0, inf)", "m^2/s");
  if (!(rho_kg_m3 > 0) || !std::isfinite(rho_kg_m3))
    throw ConfigError("units.density", fmt::format("{}", rho_kg_m3), "(0, inf)", "kg/m^3");
  if (!(tau > 0.5) || !std::isfinite(tau))
    throw ConfigError("fluid.tau", fmt::format("{}", tau), "(0.5, inf)", "dt",
                      "BGK viscosity (tau - 1/2)/3 must be positive");
  dt_ = nu_lattice() * dx_ * dx_ / nu_;
}

Units Units::paper() {
  return Units(0.8e-6, 1.0e-6, 1000.0, 1.0);
}

void GroupReport::ok(std::string name, double value, std::string meaning) {
  groups_.push_back({std::move(name), value, std::move(meaning), Group::Level::Ok, {}});
}
void GroupReport::warn(std::string name, double value, std::string meaning, std::string advice) {
  groups_.push_back(
      {std::move(name), value, std::move(meaning), Group::Level::Warning, std::move(advice)});
}
const Group* GroupReport::find(const std::string& name) const {
  for (const auto& g : groups_)
    if (g.name == name) return &g;
  return nullptr;
}
bool GroupReport::has_warnings() const {
  for (const auto& g : groups_)
    if (g.level == Group::Level::Warning) return true;
  return false;
}

} // namespace capsim
