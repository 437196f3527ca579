// capsim/solid/spring_body.hpp -- what every lattice-spring body shares: the integrator work
// arrays, the omega_max estimates (Lanczos and Gershgorin), the stability guard, the advance
// phase and the stability line of the report. A body provides its spring forces and settings.
#pragma once

#include <capsim/core/units.hpp>
#include <capsim/interfaces/elastic_body.hpp>
#include <capsim/solid/integrator.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <fmt/format.h>
#include <string>

namespace capsim::solid {

class SpringBody : public ElasticBody {
public:
  using ElasticBody::ElasticBody;

  double node_mass() const override { return integrator_settings().mass; }
  void check_stability(double dt) const override {
    last_dt_ = dt;
    const Stability st = stability(dt);
    require_stable(st, name(), stiffness_key(), stiffness(), integrator_settings());
    // Damping enters the same explicit update: part of the guard (keys beside the stiffness).
    const std::string key = stiffness_key();
    require_stable_damping(integrator_settings(), dt, st.omega_max, name(),
                           key.substr(0, key.rfind('.')));
  }
  /// One fluid step with the external forces held fixed; springs re-evaluated at every stage.
  /// RK4 runs each sub-step in one parallel region with the team kernel
  /// (internal_forces_team); bodies under kMinTeamNodes nodes run it on one thread.
  void advance(const StepInfo& step) override {
    Settings s = integrator_settings();
    s.threads = std::max(1, step.threads);
    const int threads = s.threads;
    const int team = nodes_.size() >= kMinTeamNodes ? threads : 1;
    solid::advance(
        nodes_, work_, step.dt, s, team,
        [this](const double* x, const double* y, const double* z, double* fx, double* fy,
               double* fz, RangeDone done) { internal_forces_team(x, y, z, fx, fy, fz, done); },
        [this, threads](const double* x, const double* y, const double* z, double* fx, double* fy,
                        double* fz) { internal_forces(x, y, z, fx, fy, fz, threads); });
  }
  /// Smallest body whose RK4 step is shared out over the threads.
  static constexpr std::size_t kMinTeamNodes = 1024;
  /// After a checkpoint restore: the Verlet force cache refers to the old positions.
  void on_state_loaded() override { work_.verlet_force_valid = false; }

  /// omega_max estimate (Lanczos) and Gershgorin bound [1/dt].
  double omega_max() const { return omega_lanczos_; }
  double omega_bound() const { return omega_gershgorin_; }
  Stability stability(double dt) const {
    return assess(omega_lanczos_, omega_gershgorin_, dt, integrator_settings(), stiffness());
  }
  /// Internal (spring) force at arbitrary positions; overwrites f.
  virtual void internal_forces(const double* x, const double* y, const double* z, double* fx,
                               double* fy, double* fz, int threads = 1) const = 0;
  /// The same as a team kernel of rk4_step_team (integrator.hpp: called by every thread of the
  /// step's parallel region, f zero on entry, adds F_int, reports finished node ranges through
  /// `done`). This default evaluates internal_forces on one thread of the team, then hands
  /// every thread its share of the nodes.
  virtual void internal_forces_team(const double* x, const double* y, const double* z, double* fx,
                                    double* fy, double* fz, RangeDone done) const {
#pragma omp single
    internal_forces(x, y, z, fx, fy, fz, 1);
    const auto n = static_cast<std::ptrdiff_t>(nodes_.size());
    const std::ptrdiff_t t = omp_get_thread_num(), nt = omp_get_num_threads();
    done(n * t / nt, n * (t + 1) / nt);
  }

protected:
  virtual const Settings& integrator_settings() const = 0;
  virtual double stiffness() const = 0;          ///< the spring constant the guard names
  virtual std::string stiffness_key() const = 0; ///< its scene key ("bodies[0].k")

  /// Once the nodes are placed: work arrays and omega estimates. `gershgorin`: the largest
  /// row sum of the stiffness matrix [m/dt^2].
  void prepare_integrator(double gershgorin) {
    work_.resize(nodes_.size(), integrator_settings().internal_damping > 0);
    estimate_omegas(gershgorin);
  }
  /// New settings (method, sub-steps, damping, mass) after construction.
  void change_integrator(Settings& stored, const Settings& s, double gershgorin) {
    CAPSIM_CHECK(s.substeps >= 1 && s.mass > 0, "invalid integrator settings");
    const bool mass_changed = s.mass != stored.mass;
    stored = s;
    if ((s.internal_damping > 0) != !work_.rx.empty())
      work_.resize(nodes_.size(), s.internal_damping > 0); // (scratch: nothing to keep)
    work_.verlet_force_valid = false;
    if (mass_changed) estimate_omegas(gershgorin);
  }
  /// The "<name>.omega_max*dt" line of report() (warns above half the stable limit).
  void report_stability(GroupReport& r) const {
    const Settings& s = integrator_settings();
    const Stability st = stability(last_dt_);
    const std::string meaning = fmt::format(
        "omega_max*dt/substeps ({}; Lanczos {:.4g}, Gershgorin bound {:.4g} 1/dt; "
        "limit {:.3g})",
        to_string(s.method), omega_lanczos_, omega_gershgorin_, stability_limit(s.method));
    const std::string key = name() + ".omega_max*dt";
    if (st.omega_h > 0.5 * st.limit)
      r.warn(key, st.omega_h, meaning,
             fmt::format("above half the stable limit: use substeps >= {} for accuracy",
                         2 * st.substeps_needed));
    else
      r.ok(key, st.omega_h, meaning);
  }
  std::size_t integrator_memory_bytes() const {
    return work_.memory_bytes();
  }

private:
  void estimate_omegas(double gershgorin) {
    const double mass = integrator_settings().mass;
    omega_gershgorin_ = std::sqrt(gershgorin / mass);
    omega_lanczos_ = estimate_omega_max(
        nodes_, mass,
        [this](const double* x, const double* y, const double* z, double* fx, double* fy,
               double* fz) { internal_forces(x, y, z, fx, fy, fz, 1); });
  }
  Workspace work_;
  double omega_lanczos_ = 0, omega_gershgorin_ = 0;
  mutable double last_dt_ = 1.0;
};

} // namespace capsim::solid
