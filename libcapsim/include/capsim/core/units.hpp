// capsim/core/units.hpp -- lattice <-> physical units and the dimensionless groups of a scene.
//
// Lattice units: dx = dt = 1, fluid density rho0 = 1, node mass M = 1 (paper sec. 2.1).
// Physical scales: dx [m], the kinematic viscosity nu [m^2/s] and the fluid density [kg/m^3];
// the time step follows from the BGK viscosity nu_lattice = (tau - 1/2)/3:
//     dt = nu_lattice * dx^2 / nu.
// The paper (sec. 2.2): dx = 0.8 um, nu = 1e-6 m^2/s (water), tau = 1 -> dt = 1.07e-7 s.
// A Units object is a value: no global unit state anywhere in capsim.
#pragma once

#include <string>
#include <vector>

namespace capsim {

class Units {
public:
  /// dx [m], nu [m^2/s], rho [kg/m^3], tau (BGK relaxation time that sets dt).
  Units(double dx_m, double nu_m2_s, double rho_kg_m3, double tau);
  /// The paper's scales (dx = 0.8 um, water, tau = 1).
  static Units paper();

  double dx() const { return dx_; }   ///< [m]
  double dt() const { return dt_; }   ///< [s]
  double rho() const { return rho_; } ///< [kg/m^3]
  double nu() const { return nu_; }   ///< [m^2/s]
  double tau() const { return tau_; }
  double nu_lattice() const { return (tau_ - 0.5) / 3.0; }

  double length_m(double lattice) const { return lattice * dx_; }
  double time_s(double lattice) const { return lattice * dt_; }
  double velocity_m_s(double lattice) const { return lattice * dx_ / dt_; }
  double rate_per_s(double lattice) const { return lattice / dt_; }
  double mass_kg(double lattice) const { return lattice * rho_ * dx_ * dx_ * dx_; }
  double force_N(double lattice) const { return mass_kg(lattice) * dx_ / (dt_ * dt_); }
  double spring_N_m(double lattice) const { return mass_kg(lattice) / (dt_ * dt_); }
  double pressure_Pa(double lattice) const { return force_N(lattice) / (dx_ * dx_); }

  double to_lattice_length(double m) const { return m / dx_; }
  double to_lattice_time(double s) const { return s / dt_; }
  double to_lattice_velocity(double m_s) const { return m_s * dt_ / dx_; }
  double to_lattice_rate(double per_s) const { return per_s * dt_; }

private:
  double dx_, nu_, rho_, tau_, dt_;
};

/// One dimensionless group (or key number) of a scene, with a verdict.
struct Group {
  enum class Level { Ok, Warning };
  std::string name; ///< "tau", "Ma", "Re", "Ca", "Phi", "E", "k_off/gamma_dot", ...
  double value = 0;
  std::string meaning; ///< what it is and how it was computed
  Level level = Level::Ok;
  std::string advice; ///< for warnings: why it is risky and what to change
};

/// Collected by the scheduler from every module (Fluid::report, ElasticBody::report, ...).
/// Impossible values are not reported here: the module throws ConfigError instead.
class GroupReport {
public:
  void ok(std::string name, double value, std::string meaning);
  void warn(std::string name, double value, std::string meaning, std::string advice);
  const std::vector<Group>& groups() const { return groups_; }
  const Group* find(const std::string& name) const;
  bool has_warnings() const;

private:
  std::vector<Group> groups_;
};

} // namespace capsim
