// capsim/body/lsm_shell.hpp -- lsm_shell: a capsule shell as layered triangulated spring networks.
//
// What it models: the elastic shell of a fluid-filled microcapsule (paper sec. 2.1). Each of
// `layers` concentric layers is a sphere triangulated by subdividing an icosahedron
// `subdivisions` times (10*4^s + 2 nodes, 30*4^s edges, 20*4^s faces per layer; s = 3 gives
// 642 nodes). Layer 0 is the outer one (radius R), layer l has radius R - l*layer_spacing and
// the same angular node positions. Springs: every triangle edge within a layer; between
// adjacent layers each node to its counterpart and to its in-layer neighbours' counterparts.
// Paper defaults: 3*1920 + 2*(642 + 2*1920) = 14,724 springs.
//
// Formula (eq. 1): F_i = -sum_j k (r_ij - r_ij^eq) / r_ij * r_ij, r_ij^eq = undeformed length,
// one spring constant k for all springs; M d^2 r_i/dt^2 = F_i + F_ext,i - damping * v_i.
// Derived: l_cap = mean equilibrium spring length (~1.94 dx for the paper's shell) and the
// paper's estimate E_cap = 5 k / (2 l_cap) (ref. 11 of the paper). A single triangular layer is
// a 2-D network with Young's modulus 2k/sqrt(3) and Poisson ratio 1/3.
//
// Parameters: lsm_shell_schema() is their one description (key, type, default, range, unit,
// meaning); `capsim modules lsm_shell` prints it and docs/modules/lsm_shell.md shows it as a
// table generated from it. Cross-check beyond the ranges: the innermost layer's radius
// radius - (layers - 1) * layer_spacing must be positive.
//
// Prescribed load (capsim/solid/applied_load.hpp): keys load_force, load_torque, load_start,
// load_ramp_steps, load_hold_steps; a force F and a torque T about the centre of mass,
// distributed as the minimum-norm node force set f_i = F/N + (J^-1 T) x r_i over the N nodes
// (sum f_i = F, sum r_i x f_i = T, no net force from the torque part), added to the external
// forces at the start of advance() (phase 6 of docs/timestep.md).
//
// Surfaces: "outer" (layer 0, normals outward) and "inner" (last layer, normals into the
// enclosed fluid); adhesive_nodes() = the outer layer. Observables: com_{x,y,z}, vcom_{x,y,z},
// omega_{x,y,z} (angular velocity, I^-1 L about the centre of mass), r_mean (mean distance of
// the outer layer from the centre of mass), r_gyr, e_elastic, e_kinetic.
//
// YAML:
//   bodies: [{name: capsule, model: lsm_shell, center: [35, 20, 16], radius: 12.5, k: 1.0e-4}]
//
// References: Alexeev, Verberg & Balazs, Macromolecules 38, 10244 (2005) (LBM/LSM capsules);
// Buxton, Care & Cleaver, Modelling Simul. Mater. Sci. Eng. 9, 485 (2001) (LSM elasticity);
// docs/modules/lsm_shell.md, docs/validation/solids.md.
#pragma once

#include <capsim/core/params.hpp>
#include <capsim/interfaces/elastic_body.hpp>
#include <capsim/solid/applied_load.hpp>
#include <capsim/solid/icosphere.hpp>
#include <capsim/solid/integrator.hpp>
#include <capsim/solid/spring_body.hpp>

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

/// The icosphere generator lives in the core (capsim/solid/icosphere.hpp), shared with rigid_body.
using solid::Icosphere;
using solid::make_icosphere;

/// A generic harmonic spring network stored both as a spring list (energy) and as a CSR
/// adjacency (race-free gather of forces: every node sums its own springs, so threads never
/// write the same node). For the force pass the CSR is also kept transposed in blocks of
/// kLanes consecutive nodes (slot s of every node of a block side by side, lists padded with
/// zero-stiffness springs to the block's largest degree), so that one SIMD lane sums one
/// node's springs in CSR order: the same additions in the same order as the scalar gather.
class SpringNetwork {
public:
  void clear(std::size_t nodes);
  void add(std::int32_t a, std::int32_t b, double rest, double k);
  /// Builds the CSR adjacency from the springs added so far.
  void finalize();

  std::size_t node_count() const { return nodes_; }
  std::size_t spring_count() const { return a_.size(); }
  std::int32_t spring_a(std::size_t s) const { return a_[s]; }
  std::int32_t spring_b(std::size_t s) const { return b_[s]; }
  double rest(std::size_t s) const { return rest_[s]; }
  double stiffness(std::size_t s) const { return k_[s]; }

  static constexpr int kLanes = 8;
  /// f = spring force at positions (x, y, z) (overwrites f).
  void forces(const double* x, const double* y, const double* z, double* fx, double* fy, double* fz,
              int threads) const;
  /// The same, called by every thread of an enclosing OpenMP team (blocks shared out by an
  /// `omp for`, which ends with the team's barrier).
  void forces_team(const double* x, const double* y, const double* z, double* fx, double* fy,
                   double* fz) const;
  double energy(const double* x, const double* y, const double* z) const;
  /// max_i sum_j 2 k_ij: an upper bound of the stiffness matrix's largest eigenvalue.
  double gershgorin() const;
  std::size_t memory_bytes() const;

private:
  std::size_t nodes_ = 0;
  std::vector<std::int32_t> a_, b_;
  std::vector<double> rest_, k_;
  std::vector<std::int32_t> offset_, nbr_;
  std::vector<double> nrest_, nk_;
  std::vector<std::int32_t> block_offset_, block_nbr_; ///< blocked CSR: block b at offset[b]
  std::vector<double> block_rest_, block_k_;
};

struct ShellParams {
  Vec3 center{35.0, 20.0, 16.0};
  double radius = 12.5;
  int layers = 3;
  double layer_spacing = 1.5;
  int subdivisions = 3;
  double k = 1.0e-4;
  solid::Settings integrator{};
  solid::AppliedLoad load{}; ///< prescribed external force and torque (none by default)
};

/// The schema of lsm_shell (keys, types, defaults, ranges, units, docs).
Schema lsm_shell_schema();
/// Validated values -> parameters; cross-checks (inner radius > 0) throw ConfigError at `path`.
ShellParams lsm_shell_params(const ParamSet& p, const std::string& path = "");
/// Bytes an instance allocates (nodes, springs, CSR, integrator workspace, surfaces).
std::size_t lsm_shell_memory_estimate(const ShellParams& p);

class LsmShell final : public solid::SpringBody {
public:
  /// key_path: the scene path of this body ("bodies[0]"), for error messages.
  LsmShell(std::string name, const ShellParams& p, std::string key_path = "");

  std::string_view model() const override { return "lsm_shell"; }
  std::span<const Surface> surfaces() const override { return surfaces_; }
  std::span<const std::int32_t> adhesive_nodes() const override { return adhesive_; }
  double elastic_energy() const override;
  /// Adds the prescribed load of this step (if any) to the external forces, then integrates.
  void advance(const StepInfo& step) override;
  void report(GroupReport& report, const Units& units) const override;
  void observe(Observables& out) const override;
  std::size_t memory_bytes() const override;

  const ShellParams& params() const { return p_; }
  const SpringNetwork& network() const { return net_; }
  std::size_t nodes_per_layer() const { return per_layer_; }
  double mean_spring_length() const { return l_cap_; }
  double young_modulus() const { return 2.5 * p_.k / l_cap_; } ///< E_cap = 5k/(2 l_cap)
  /// Internal force at arbitrary positions (overwrites f).
  void internal_forces(const double* x, const double* y, const double* z, double* fx, double* fy,
                       double* fz, int threads = 1) const override {
    net_.forces(x, y, z, fx, fy, fz, threads);
  }
  void internal_forces_team(const double* x, const double* y, const double* z, double* fx,
                            double* fy, double* fz, solid::RangeDone done) const override;
  /// Sets the integrator settings (method, sub-steps, damping) after construction.
  void set_integrator(const solid::Settings& s);

private:
  const solid::Settings& integrator_settings() const override { return p_.integrator; }
  double stiffness() const override { return p_.k; }
  std::string stiffness_key() const override {
    return key_path_.empty() ? name() + ".k" : key_path_ + ".k";
  }

  ShellParams p_;
  std::string key_path_;
  std::size_t per_layer_ = 0;
  SpringNetwork net_;
  std::vector<Surface> surfaces_;
  std::vector<std::int32_t> adhesive_;
  double l_cap_ = 0;
};

} // namespace capsim::body

namespace capsim::modules {
/// Registers the body model "lsm_shell".
void register_lsm_shell(Registry& registry);
} // namespace capsim::modules
