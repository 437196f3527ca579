// capsim/body/lsm_substrate.hpp -- lsm_substrate: a compliant substrate as a simple cubic
// lattice-spring solid.
//
// What it models: the soft substrate the capsule adheres to (paper sec. 2.1, 2.3): nodes on a
// simple cubic lattice nx * ny * nz with spacing a (paper 72 x 42 x 9, a = dx), shifted from the
// fluid nodes by `origin` (paper: a/2 in every direction), bottom layer fixed, lateral faces
// free, top face exposed to the fluid and to adhesion.
//
// Formula: central harmonic springs, eq. (1) of the paper, between nearest (length a) and
// next-nearest, face-diagonal (length sqrt(2) a) neighbours. The paper gives spring constants
// k and k/2 AND E = 5k/(2a); for a simple cubic lattice with nearest k1 and diagonal k2,
// C11 = (k1 + 2 k2)/a, C12 = C44 = k2/a, isotropic only for k2 = k1 (then nu = 1/4,
// E = 5 k1/(2a)). So "k/2" is read as a per-cube-cell contribution (shared/guide/validation.md
// sec. 3): every cube cell contributes k/2 along each of its 12 face diagonals and, in the
// default `springs: per_cell` convention, k/4 along each of its 12 edges. Interior springs then
// have k1 = k2 = k (isotropic, E = 5k/(2a), nu = 1/4); springs on the surface get the share of
// the cells they border (surface diagonals k/2, surface edges k/2, block-edge edges k/4), which
// makes every homogeneous strain an exact equilibrium of the finite block with free faces (no
// spurious surface stiffening). `springs: paper` keeps every nearest spring at k and counts only
// the diagonals per cell (interior k, surface k/2): identical in the interior, slightly stiffer
// at the surface. Implemented as a structured stencil over contiguous arrays: spring constants
// follow from per-axis cell counts by index arithmetic, there is no spring list.
//
// Parameters: lsm_substrate_schema() is their one description (key, type, default, range, unit,
// meaning); `capsim modules lsm_substrate` prints it and docs/modules/lsm_substrate.md shows it
// as a table generated from it. Cross-check beyond the ranges: nx * ny * nz < 2^31.
//
// Surfaces: "top" (quads of the top layer, normals +z). Observables: uz_mean, uz_min (top-layer
// vertical displacement), ux_mean (top-layer shear displacement), e_elastic, e_kinetic.
//
// YAML:
//   bodies: [{name: substrate, model: lsm_substrate, nx: 72, ny: 42, nz: 9, k: 5.0e-6,
//             origin: [-0.5, -0.5, -0.5]}]
//
// References: Buxton, Care & Cleaver, Modelling Simul. Mater. Sci. Eng. 9, 485 (2001);
// Ostoja-Starzewski, Appl. Mech. Rev. 55, 35 (2002) (lattice models of elasticity);
// docs/modules/lsm_substrate.md, docs/validation/solids.md.
#pragma once

#include <capsim/core/params.hpp>
#include <capsim/interfaces/elastic_body.hpp>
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

enum class SpringCounting { PerCell, Paper };

struct SubstrateParams {
  int nx = 72, ny = 42, nz = 9;
  double spacing = 1.0;
  Vec3 origin{-0.5, -0.5, -0.5};
  double k = 5.0e-6;
  SpringCounting springs = SpringCounting::PerCell;
  bool adhesive_all = false;
  bool fix_bottom = true;
  solid::Settings integrator{};
};

Schema lsm_substrate_schema();
SubstrateParams lsm_substrate_params(const ParamSet& p, const std::string& path = "");
std::size_t lsm_substrate_memory_estimate(const SubstrateParams& p);

/// The 9 "forward" bond directions of the stencil (the other 9 are their opposites); every
/// bond from plane z lands in plane z or z + 1.
struct StencilDirection {
  int dx, dy, dz;
  bool edge; ///< nearest (length a) or face diagonal (sqrt(2) a)
};
inline constexpr std::array<StencilDirection, 9> kStencil{{{1, 0, 0, true},
                                                           {0, 1, 0, true},
                                                           {1, 1, 0, false},
                                                           {-1, 1, 0, false},
                                                           {0, 0, 1, true},
                                                           {1, 0, 1, false},
                                                           {-1, 0, 1, false},
                                                           {0, 1, 1, false},
                                                           {0, -1, 1, false}}};

class LsmSubstrate final : public solid::SpringBody {
public:
  LsmSubstrate(std::string name, const SubstrateParams& p, std::string key_path = "");

  std::string_view model() const override { return "lsm_substrate"; }
  std::span<const Surface> surfaces() const override { return surfaces_; }
  std::span<const std::int32_t> adhesive_nodes() const override { return adhesive_; }
  double elastic_energy() const override;
  void report(GroupReport& report, const Units& units) const override;
  void observe(Observables& out) const override;
  std::size_t memory_bytes() const override;

  const SubstrateParams& params() const { return p_; }
  std::size_t index(int i, int j, int k) const {
    return std::size_t(i) +
           std::size_t(p_.nx) * (std::size_t(j) + std::size_t(p_.ny) * std::size_t(k));
  }
  /// Spring constant of the bond from node (i, j, k) along kStencil[d] (0: no such bond).
  double bond_stiffness(int i, int j, int k, int d) const;
  std::size_t bond_count() const;
  double young_modulus() const { return 2.5 * p_.k / p_.spacing; } ///< E_sub = 5k/(2a)
  /// Internal force at arbitrary positions (overwrites f).
  void internal_forces(const double* x, const double* y, const double* z, double* fx, double* fy,
                       double* fz, int threads = 1) const override;
  /// Team kernel of the RK4 step: the planes' two colours, each plane pair handed to the
  /// stage update as soon as its force is final.
  void internal_forces_team(const double* x, const double* y, const double* z, double* fx,
                            double* fy, double* fz, solid::RangeDone done) const override;
  void set_integrator(const solid::Settings& s);

private:
  const solid::Settings& integrator_settings() const override { return p_.integrator; }
  double stiffness() const override { return p_.k; }
  std::string stiffness_key() const override {
    return key_path_.empty() ? name() + ".k" : key_path_ + ".k";
  }
  void forces_plane(int k, const double* x, const double* y, const double* z, double* fx,
                    double* fy, double* fz) const;
  double gershgorin() const;

  SubstrateParams p_;
  std::string key_path_;
  std::vector<double> cx_, cy_, cz_; ///< cells adjacent along each axis (1 at a face, 2 inside)
  std::vector<double> ones_;         ///< multiplier 1 for the stencil rows
  std::vector<Surface> surfaces_;
  std::vector<std::int32_t> adhesive_;
};

} // namespace capsim::body

namespace capsim::modules {
/// Registers the body model "lsm_substrate" (the benchmark "solids" is target solids_bench).
void register_lsm_substrate(Registry& registry);
} // namespace capsim::modules
