// capsim/body/rigid_body.hpp -- rigid_body: a rigid particle or obstacle (sphere, ellipsoid or
// closed surface mesh) that is fixed, moves as prescribed, or moves freely.
//
// What it models: a rigid body whose one closed surface (outward normals) the fluid sees
// through the coupling. Its nodes are the surface vertices: sphere and ellipsoid are the
// icosphere of capsim/solid/icosphere.hpp (10*4^s + 2 nodes, scaled by the semi-axes), a mesh
// is read from an ASCII STL or OBJ file. Node i sits at x_i = X + R(q) b_i (X the centre of
// mass, q the unit orientation quaternion, b_i its body-frame offset) and moves at
// v_i = V + Omega x (x_i - X), so the coupling's moving bounce-back sees the rigid wall velocity.
//
// Motion (`motion`):
//   fixed       never moves (V = Omega = 0); the force and torque on it are measured.
//   prescribed  V(t) = velocity + oscillation_velocity sin(2 pi f t + phase), Omega(t) likewise
//               (f = oscillation_frequency, t = step dt); X and q advance by the exact
//               integral of V and Omega over each step (exact rotation when Omega keeps its
//               direction).
//   free        M dV/dt = F, dL/dt = T, Omega = I_w^-1 L with I_w = R I_b R^T, integrated by
//               semi-implicit Euler over each step with F, T held fixed (the coupling is
//               explicit: its forces are those of t_n): V += dt F/M, X += dt V, L += dt T,
//               q <- exp(dt Omega_h/2) q, Omega_h = I_w(q_h)^-1 L_{n+1} at the half-step
//               orientation q_h = exp(dt Omega_n/4) q_n (midpoint rule), then Omega from q_{n+1}.
//               F = sum_i f_i (hydrodynamic + adhesion node forces) + the applied load; T =
//               sum_i (x_i - X) x f_i + the applied torque. lock_x ... lock_rz hold a world-axis
//               velocity or angular-velocity component at 0 (the constraint force or torque is
//               what makes it so: locked rotations solve I_ff Omega_f = L_f on the free
//               components).
// Mass and inertia from `density` (default 1: the lattice fluid's rest density, neutrally
// buoyant): sphere M = rho 4/3 pi R^3, I = 2/5 M R^2; ellipsoid M = rho 4/3 pi a b c,
// I_b = M/5 diag(b^2 + c^2, a^2 + c^2, a^2 + b^2); mesh: the polyhedron's volume integrals.
//
// Prescribed load (capsim/solid/applied_load.hpp): load_force, load_torque, load_start,
// load_ramp_steps, load_hold_steps; added to F and T of a free body (a fixed or prescribed one
// ignores it and says so in the report).
//
// Rigid by design: motion() is fixed / prescribed / free, rigid_inertia() gives M, I_w and X
// (the coupling's guard judges a free body's rigid motion), kinetic_energy() = 1/2 M V^2 +
// 1/2 Omega.I_w.Omega, node_mass() = M / N. check_stability has nothing to refuse (no springs).
//
// Observables: com_{x,y,z} [dx], vcom_{x,y,z} [dx/dt], omega_{x,y,z} [1/dt], force_{x,y,z}
// [m dx/dt^2] and torque_{x,y,z} [m dx^2/dt^2] (sum of the node forces of the last step, about
// X: hydrodynamic + adhesion, without the applied load), e_kinetic. Checkpoint: the node set
// plus X, V, q, L, Omega and the last force and torque, so a restart continues bit for bit.
//
// YAML:
//   bodies: [{name: ball, model: rigid_body, shape: sphere, center: [16, 16, 16], radius: 4,
//             motion: free, load_force: [1.0e-4, 0, 0]}]
//
// References: docs/modules/rigid_body.md, docs/validation/rigid_body.md; Ladd, J. Fluid Mech.
// 271, 285 (1994) (rigid particles with link bounce-back).
#pragma once

#include <capsim/core/params.hpp>
#include <capsim/interfaces/elastic_body.hpp>
#include <capsim/solid/applied_load.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace capsim {
class Registry;
}

namespace capsim::body {

enum class RigidShape { sphere, ellipsoid, mesh };

struct RigidBodyParams {
  RigidShape shape = RigidShape::sphere;
  Vec3 center{16, 16, 16}; ///< centre of mass [dx]
  double radius = 4.0;     ///< sphere radius [dx]
  Vec3 semi_axes{4, 4, 4}; ///< ellipsoid semi-axes along x, y, z [dx]
  int subdivisions = 3;    ///< icosphere level (sphere, ellipsoid)
  std::string mesh_file;   ///< ASCII STL or OBJ (shape mesh)
  double mesh_scale = 1.0; ///< mesh coordinates x this = dx
  double density = 1.0;    ///< [m/dx^3]
  BodyMotion motion = BodyMotion::fixed;
  Vec3 velocity{0, 0, 0};             ///< prescribed constant part / free initial value [dx/dt]
  Vec3 angular_velocity{0, 0, 0};     ///< [1/dt]
  Vec3 oscillation_velocity{0, 0, 0}; ///< prescribed amplitude [dx/dt]
  Vec3 oscillation_angular_velocity{0, 0, 0}; ///< prescribed amplitude [1/dt]
  double oscillation_frequency = 0.0;         ///< f [1/dt]
  double oscillation_phase = 0.0;             ///< [rad]
  std::array<bool, 6> lock{false, false, false, false, false, false}; ///< x y z rx ry rz
  solid::AppliedLoad load{};
};

/// A closed triangulated surface: vertices and outward-oriented triangles.
struct SurfaceMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::int32_t, 3>> faces;
};
/// Reads an ASCII STL ("solid ... facet ... vertex ...", vertices merged where bit-identical)
/// or OBJ ("v x y z", "f a b c ..." with 1-based or negative indices, polygons fanned) file;
/// the type is told by the content ("solid" first: STL). Checks that the surface is closed
/// (every edge in exactly two faces, in opposite directions) and orients it outward (positive
/// enclosed volume). Throws IoError (unreadable) or ConfigError at `key` (not a closed
/// surface).
SurfaceMesh read_surface_mesh(const std::string& path, const std::string& key);

/// Volume, centre of mass and inertia tensor (xx yy zz xy xz yz, about the centre of mass) of
/// the homogeneous polyhedron a closed outward surface bounds, density 1.
struct MassProperties {
  double volume = 0;
  Vec3 centre{0, 0, 0};
  std::array<double, 6> inertia{0, 0, 0, 0, 0, 0};
};
MassProperties polyhedron_mass_properties(const SurfaceMesh& mesh);
/// Total area of the mesh's triangles [dx^2].
double surface_area(const SurfaceMesh& mesh);

/// The schema of rigid_body (keys, types, defaults, ranges, units, docs).
Schema rigid_body_schema();
/// Validated values -> parameters; cross-checks throw ConfigError at `path`.
RigidBodyParams rigid_body_params(const ParamSet& p, const std::string& path = "");

class RigidBody final : public ElasticBody {
public:
  RigidBody(std::string name, const RigidBodyParams& p, std::string key_path = "");

  std::string_view model() const override { return "rigid_body"; }
  std::span<const Surface> surfaces() const override { return surfaces_; }
  std::span<const std::int32_t> adhesive_nodes() const override { return adhesive_; }
  double node_mass() const override { return mass_ / double(nodes_.size()); }
  BodyMotion motion() const override { return p_.motion; }
  RigidInertia rigid_inertia() const override;
  double kinetic_energy() const override;

  void check_stability(double dt) const override;
  void advance(const StepInfo& step) override;
  double elastic_energy() const override { return 0.0; }
  void report(GroupReport& report, const Units& units) const override;
  void observe(Observables& out) const override;
  std::size_t memory_bytes() const override;

  const RigidBodyParams& params() const { return p_; }
  double mass() const { return mass_; }
  double volume() const { return volume_; }
  const Vec3& centre() const { return X_; }
  const Vec3& velocity() const { return V_; }
  const Vec3& angular_velocity() const { return W_; }
  const std::array<double, 4>& orientation() const { return q_; } ///< (w, x, y, z)
  const Vec3& force() const { return F_; }  ///< node forces of the last step [m dx/dt^2]
  const Vec3& torque() const { return T_; } ///< their moment about X [m dx^2/dt^2]
  /// Body-frame inertia tensor (xx yy zz xy xz yz) [m dx^2].
  const std::array<double, 6>& body_inertia() const { return Ib_; }

protected:
  void save_extra_state(StateWriter& out) const override;
  void load_extra_state(StateReader& in) override;

private:
  void place_nodes();
  void world_inertia(double I[3][3]) const;
  void omega_from_momentum();
  void prescribed_motion(double t, Vec3& v, Vec3& w) const;

  RigidBodyParams p_;
  std::string key_path_;
  std::vector<double> bx_, by_, bz_; ///< body-frame node offsets from X [dx]
  std::vector<Surface> surfaces_;
  std::vector<std::int32_t> adhesive_;
  double mass_ = 0, volume_ = 0;
  std::array<double, 6> Ib_{0, 0, 0, 0, 0, 0};
  Vec3 X_{0, 0, 0}, V_{0, 0, 0}, W_{0, 0, 0}, L_{0, 0, 0}, F_{0, 0, 0}, T_{0, 0, 0};
  std::array<double, 4> q_{1, 0, 0, 0};
};

} // namespace capsim::body

namespace capsim::modules {
/// Registers the body model "rigid_body".
void register_rigid_body(Registry& registry);
} // namespace capsim::modules
