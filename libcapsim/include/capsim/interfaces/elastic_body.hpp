// capsim/interfaces/elastic_body.hpp -- the abstract elastic body (lattice-spring solid).
//
// A body owns its nodes as a structure of arrays (NodeSet): positions, velocities, and an
// external-force accumulator that other modules add to (hydrodynamic forces from the coupling,
// bond and repulsion forces from adhesion). The scheduler clears the accumulator at the start
// of each step; advance() integrates Newton's equations over one fluid step with the internal
// (spring) forces re-evaluated at every stage and the external forces held fixed.
//
// Surfaces are what the fluid sees: lists of triangles or quads over the node indices, each
// oriented so that the right-handed normal points into the fluid on that side (outward for a
// capsule's outer layer, inward -- into the enclosed fluid -- for its inner layer, up for a
// substrate's top face).
//
// Rigid bodies: a body whose nodes move as one rigid object (the rigid_body module, a test
// sphere) says so through motion() (fixed, prescribed or free; the default, deformable, is a
// lattice-spring body whose nodes have their own dynamics). Guards that reason about single
// nodes (the explicit coupling's per-node mass criterion) read motion() and, for a free rigid
// body, rigid_inertia() (total mass, inertia tensor, centre) instead of node_mass();
// kinetic_energy() is virtual so that a rigid body reports (1/2) M V^2 + (1/2) Omega.I.Omega.
#pragma once

#include <capsim/core/units.hpp>
#include <capsim/interfaces/common.hpp>
#include <capsim/io/state.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace capsim {

struct NodeSet {
  std::vector<double> x, y, z;     ///< positions [dx]
  std::vector<double> vx, vy, vz;  ///< velocities [dx/dt]
  std::vector<double> fx, fy, fz;  ///< external force accumulator [m dx/dt^2]
  std::vector<std::uint8_t> fixed; ///< 1: node held in place (e.g. substrate bottom layer)

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n) {
    for (auto* v : {&x, &y, &z, &vx, &vy, &vz, &fx, &fy, &fz})
      v->assign(n, 0.0);
    fixed.assign(n, 0);
  }
  void clear_forces() {
    std::fill(fx.begin(), fx.end(), 0.0);
    std::fill(fy.begin(), fy.end(), 0.0);
    std::fill(fz.begin(), fz.end(), 0.0);
  }
  std::size_t memory_bytes() const { return size() * (9 * sizeof(double) + 1); }
};

struct Surface {
  std::string name;                ///< "outer", "inner", "top", ...
  int vertices_per_face = 3;       ///< 3: triangles, 4: quads
  std::vector<std::int32_t> faces; ///< vertices_per_face node indices per face, fluid-side normal
  std::size_t face_count() const { return faces.size() / std::size_t(vertices_per_face); }
};

/// How a body's nodes move (ElasticBody::motion()).
enum class BodyMotion {
  deformable, ///< nodes integrated one by one under internal and external forces (default)
  fixed,      ///< rigid, never moves: forces on it are measured, not acted on
  prescribed, ///< rigid, moves with a given velocity and angular velocity: forces do not act
  free,       ///< rigid, translation and rotation integrated from the total force and torque
};
const char* to_string(BodyMotion m);

/// Mass properties of a rigid body (ElasticBody::rigid_inertia()).
struct RigidInertia {
  double mass = 0;                        ///< total mass M [m]
  double inertia[6] = {0, 0, 0, 0, 0, 0}; ///< tensor about the centre, xx yy zz xy xz yz [m dx^2]
  Vec3 centre{0, 0, 0};                   ///< centre of mass [dx]
};

class ElasticBody {
public:
  explicit ElasticBody(std::string name) : name_(std::move(name)) {}
  virtual ~ElasticBody() = default;
  ElasticBody(const ElasticBody&) = delete;
  ElasticBody& operator=(const ElasticBody&) = delete;

  const std::string& name() const { return name_; }
  virtual std::string_view model() const = 0;

  NodeSet& nodes() { return nodes_; }
  const NodeSet& nodes() const { return nodes_; }
  virtual std::span<const Surface> surfaces() const = 0;
  /// Nodes of the layer that adhesion acts on (capsule: outer layer; substrate: configurable).
  virtual std::span<const std::int32_t> adhesive_nodes() const = 0;
  /// Mass of one node [m]; the paper's M = 1. A rigid body returns its total mass over its
  /// node count (finite: a rigid body's guard reads motion() and rigid_inertia() instead).
  virtual double node_mass() const = 0;
  /// How the nodes move; deformable unless the body is rigid.
  virtual BodyMotion motion() const { return BodyMotion::deformable; }
  bool rigid() const { return motion() != BodyMotion::deformable; }
  /// Total mass, inertia tensor and centre of a rigid body (zeros for a deformable one).
  virtual RigidInertia rigid_inertia() const { return {}; }

  /// Before a run: throws ConfigError (naming the parameter, the largest stable value or the
  /// sub-cycling that would be stable) if the time step would make the integrator unstable.
  virtual void check_stability(double dt) const = 0;
  /// Integrates one fluid step with the external forces held fixed.
  virtual void advance(const StepInfo& step) = 0;

  virtual double elastic_energy() const = 0;
  /// Kinetic energy [m dx^2/dt^2]: (1/2) node_mass() sum |v_i|^2 unless the body overrides it
  /// (a rigid body: (1/2) M V^2 + (1/2) Omega.I.Omega).
  virtual double kinetic_energy() const;
  /// Scans positions and velocities for NaN/Inf; returns the first bad node or -1.
  std::int64_t find_non_finite() const;

  virtual void report(GroupReport& report, const Units& units) const = 0;
  virtual void observe(Observables& out) const = 0;
  virtual std::size_t memory_bytes() const = 0;

  // --- checkpoint ------------------------------------------------------------------------
  /// Writes the node set (positions, velocities, force accumulators, fixed flags), then
  /// save_extra_state(). Restore with load_state on a body built from the same scene.
  void save_state(StateWriter& out) const;
  /// Restores what save_state wrote; throws CheckpointError if the node count differs.
  void load_state(StateReader& in);

protected:
  /// State a body keeps beyond its NodeSet (none for the lattice-spring bodies: their
  /// integrator work arrays are scratch). Override both if your body has any.
  virtual void save_extra_state(StateWriter& /*out*/) const {}
  virtual void load_extra_state(StateReader& /*in*/) {}
  /// Called after load_state: drop caches that depend on the node positions.
  virtual void on_state_loaded() {}
  NodeSet nodes_;

private:
  std::string name_;
};

} // namespace capsim
