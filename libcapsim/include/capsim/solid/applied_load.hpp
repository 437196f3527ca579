// capsim/solid/applied_load.hpp -- a prescribed external force and torque on a body.
//
// What it models: a load a user imposes on a body (a probe pulling a capsule, a particle
// driven through a fluid): a total force F [m dx/dt^2] and a torque T [m dx^2/dt^2] about the
// body's centre of mass, with a time profile
//     s(n) = 0                        n < start
//            (n - start + 1) / R      start <= n < start + R            (R = ramp_steps > 0)
//            1                        start + R <= n < start + R + H    (H = hold_steps; H = 0: for
//            ever) 0                        n >= start + R + H                (H > 0)
// applied at step n (StepInfo::step, the 0-based index of the step being taken) as s(n) F and
// s(n) T. It is added to the body's external forces in the body's advance(), before the
// integration, i.e. in phase 6 (solid_advance) of docs/timestep.md, on top of the hydrodynamic
// (phase 4) and adhesion (phase 5) forces; it is not in the node force accumulator the coupling
// and adhesion see during phases 4-5.
//
// Distribution over the nodes of a deformable body (distribute_load): over the N free nodes
// (fixed == 0, equal node masses, centre of mass c = mean position, r_i = x_i - c),
//     f_i = F / N + (J^-1 T) x r_i,     J = sum_i (|r_i|^2 1 - r_i r_i^T).
// This is the minimum-norm set (least sum |f_i|^2) with sum_i f_i = F and
// sum_i r_i x f_i = T: the Lagrange conditions give f_i = lambda + mu x r_i, the force
// condition lambda = F/N (because sum_i r_i = 0), the torque condition J mu = T. The torque
// part has no net force (sum_i mu x r_i = 0) and the force part no moment about c; the torque
// part is the force field of a rigid angular acceleration, so it loads the body without
// deforming it beyond what its own inertia does. A rigid body adds F and T to its totals.
//
// Parameters (add_applied_load_schema; flat keys, because a body's scene section is one
// mapping of key: value): load_force [m dx/dt^2], load_torque [m dx^2/dt^2], load_start,
// load_ramp_steps, load_hold_steps [steps].
//
// YAML:
//   bodies: [{name: capsule, model: lsm_shell, load_force: [1.0e-3, 0, 0], load_ramp_steps: 5000}]
#pragma once

#include <capsim/core/params.hpp>
#include <capsim/interfaces/elastic_body.hpp>

#include <cstdint>
#include <string>

namespace capsim::solid {

struct AppliedLoad {
  Vec3 force{0, 0, 0};         ///< total force at full value [m dx/dt^2]
  Vec3 torque{0, 0, 0};        ///< torque about the centre of mass at full value [m dx^2/dt^2]
  std::int64_t start = 0;      ///< first step of the load
  std::int64_t ramp_steps = 0; ///< steps of the linear ramp from 0 to full (0: no ramp)
  std::int64_t hold_steps = 0; ///< steps at full value after the ramp (0: for ever)

  /// Any non-zero component.
  bool active() const;
  /// s(n) of the header, in [0, 1].
  double factor(std::int64_t step) const;
};

/// Adds the load keys (load_force, load_torque, load_start, load_ramp_steps,
/// load_hold_steps) to a body module's schema.
void add_applied_load_schema(Schema& schema);
/// The load of a body's validated parameters (the keys of add_applied_load_schema).
AppliedLoad applied_load_params(const ParamSet& p);

/// Adds s F/N + (J^-1 s T) x r_i to the external force of every free node (header formula).
/// No allocation. A torque asked of fewer than 3 free nodes or of nodes on one line (J
/// singular) fails the CAPSIM_CHECK (capsim::Error).
void distribute_load(NodeSet& nodes, const Vec3& force, const Vec3& torque);

} // namespace capsim::solid
