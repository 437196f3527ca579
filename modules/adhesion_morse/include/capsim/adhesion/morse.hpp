// capsim/adhesion/morse.hpp -- energy-conserving Morse adhesion between a capsule (body A) and
// a substrate (body B). Registered as adhesion model "morse".
//
// What it models
//   The interaction used before the Bell model in this group's earlier LBM/LSM work (paper,
//   sec. 1 and 3.1): every adhesive node of A and every adhesive node of B (B's
//   adhesive_nodes(), e.g. the substrate's "top" layer) closer than r_cut interact through
//       U(r) = D [ (1 - exp(-(r - r0)/lambda))^2 - 1 ],     -dU/dr = (2D/lambda)(e^2 - e),
//   e = exp(-(r - r0)/lambda): a well of depth D at r0, repulsive for r < r0. No bonds, no
//   randomness (the model is stateless; apply_topology() does nothing), so it cannot hold a
//   capsule still on a smooth substrate the way Bell bonds can (paper, sec. 3.1).
//   In a periodic box (a scene with a fluid: Adhesion::period()) pairs are minimum images and
//   one copy of each substrate site interacts (pair_search.hpp).
//
// Treatment at the cut-off (parameter `cutoff`)
//   shift_energy (default): U_c = U(r) - U(r_cut) for r < r_cut, 0 beyond. Energy continuous;
//       the force is the exact Morse force inside and jumps to 0 at r_cut, by
//       F_jump = -U'(r_cut) = (2D/lambda)(e_c^2 - e_c) (e_c = exp(-(r_cut - r0)/lambda)).
//       With the defaults (r_cut - r0 = 4 lambda) |F_jump| = 0.072 D/dx, 7% of the largest
//       attraction D/(2 lambda).
//   shift_force: U_c = U(r) - U(r_cut) - (r - r_cut) U'(r_cut); energy AND force continuous,
//       at the price of a shallower well (by 0.18 D with the defaults).
//   For (r0 - r)/lambda > 350 (nodes nearly on top of each other) the exponent is capped so
//   that forces stay finite.
//
// Parameters (lattice units; energy unit m dx^2/dt^2)
//   D        [m*dx^2/dt^2]  3.75e-8   well depth; default gives the well a curvature
//                                     2 D/lambda^2 = 3e-7, the Bell bond's kappa
//   r0       [dx]           2.0       equilibrium distance (= the Bell l_eq)
//   lambda   [dx]           0.5       range
//   r_cut    [dx]           4.0       cut-off (= the Bell r_cut); must exceed r0
//   cutoff   [-]            shift_energy | shift_force
//
// Scene (YAML):
// clang-format off
// adhesion: [{model: morse, between: [capsule, substrate], D: 3.75e-8, r0: 2.0, lambda: 0.5, r_cut: 4.0}]
// clang-format on
//
// References: P. M. Morse, Phys. Rev. 34, 57 (1929); A. Alexeev, R. Verberg and A. C. Balazs,
// Phys. Rev. Lett. 96, 148103 (2006) (Morse adhesion of LSM capsules in LBM flow).
#pragma once

#include <capsim/adhesion/pair_search.hpp>
#include <capsim/core/params.hpp>
#include <capsim/interfaces/adhesion.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace capsim {
class Registry;
namespace modules {
/// Registers adhesion model "morse".
void register_adhesion_morse(Registry& registry);
} // namespace modules
} // namespace capsim

namespace capsim::adhesion {

struct MorseParams {
  double D = 3.75e-8;
  double r0 = 2.0;
  double lambda = 0.5;
  double r_cut = 4.0;
  bool shift_force = false; ///< scene key `cutoff`: shift_energy (false) | shift_force (true)

  static const Schema& schema();
  static MorseParams from(const ParamSet& p);
  /// Throws ConfigError (key `key_path`.<key>) for a value out of range or r_cut <= r0.
  void validate(const std::string& key_path = "adhesion") const;
};

/// The Morse pair potential with its cut-off treatment (an inlined evaluator: no virtual call
/// per pair).
struct MorsePotential {
  double D, r0, lambda, r_cut;
  double u_shift = 0, f_shift = 0; ///< U(r_cut) and, for shift_force, -U'(r_cut)
  bool shift_force = false;

  explicit MorsePotential(const MorseParams& p)
      : D(p.D), r0(p.r0), lambda(p.lambda), r_cut(p.r_cut), shift_force(p.shift_force) {
    u_shift = raw_energy(r_cut);
    f_shift = shift_force ? raw_force(r_cut) : 0.0;
  }
  static double capped_exp(double x) { return std::exp(std::min(x, 350.0)); }
  /// Uncut Morse energy and force (-dU/dr, positive = repulsive).
  double raw_energy(double r) const {
    const double e = capped_exp(-(r - r0) / lambda);
    return D * (e * e - 2.0 * e);
  }
  double raw_force(double r) const {
    const double e = capped_exp(-(r - r0) / lambda);
    return (2.0 * D / lambda) * (e * e - e);
  }
  /// Energy and force with the cut-off treatment; zero for r >= r_cut.
  double energy(double r) const {
    if (r >= r_cut) return 0.0;
    return raw_energy(r) - u_shift + (shift_force ? (r - r_cut) * f_shift : 0.0);
  }
  double force(double r) const { return r < r_cut ? raw_force(r) - f_shift : 0.0; }
  /// Force just inside r_cut (the jump to 0 at r_cut); 0 for shift_force.
  double force_jump() const { return raw_force(r_cut) - f_shift; }
};

class MorseAdhesion final : public Adhesion {
public:
  MorseAdhesion(const MorseParams& params, const std::string& key_path = "adhesion");

  std::string_view model() const override { return "morse"; }
  void bind(ElasticBody& a, ElasticBody& b) override;
  void compute_forces(const StepInfo& step) override;
  void apply_topology(const StepInfo&) override {} // stateless: no topology
  /// Energy of the configuration seen by the last compute_forces().
  double energy() const override { return energy_; }
  void report(GroupReport& report, const Units& units) const override;
  /// pairs_in_range, energy, mean_pair_force (mean -dU/dr over pairs, positive = repulsive).
  void observe(Observables& out) const override;
  std::size_t memory_bytes() const override;
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in) override;

  const MorseParams& params() const { return params_; }
  const MorsePotential& potential() const { return pot_; }
  std::int64_t pairs_in_range() const { return pairs_; }

  static constexpr std::size_t chunk_size = 16;

private:
  struct Chunk {
    ForceBuffer b_force;
    double energy = 0, force = 0;
    std::int64_t pairs = 0, bad = -1;
  };
  MorseParams params_;
  MorsePotential pot_;
  std::string key_path_;
  ElasticBody* a_ = nullptr;
  ElasticBody* b_ = nullptr;
  std::vector<std::int32_t> a_ids_, b_ids_;
  CellList cells_;
  std::vector<Chunk> chunks_;
  double energy_ = 0, mean_force_ = 0;
  std::int64_t pairs_ = 0;
};

} // namespace capsim::adhesion
