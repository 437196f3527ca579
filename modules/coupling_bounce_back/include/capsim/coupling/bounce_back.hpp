// capsim/coupling/bounce_back.hpp -- coupling `bounce_back`: moving linked bounce-back between
// the lattice-Boltzmann fluid and the triangulated surfaces of lattice-spring bodies.
//
// What it models
//   The no-slip condition on every body surface in contact with fluid (a capsule's "outer"
//   surface, its "inner" surface facing the enclosed fluid, a substrate's "top") and the
//   momentum the fluid and the solid exchange there (Ladd 1994; the LBM/LSM coupling of
//   Alexeev, Verberg & Balazs 2005, paper sec. 2.3). Lattice cells inside solid material
//   (between a shell's outer and inner layers, below a substrate's top) are cell_solid and carry
//   no fluid; the fluid enclosed by a capsule is simulated and is separate from the outside.
//
// Formulas (lattice units dx = dt = 1, c_s^2 = 1/3)
//   Link: a lattice segment x -> x + c_q from a fluid cell x to a solid cell x + c_q. It crosses
//     the surface at the point X = sum_i lambda_i r_i of one triangle (quads are split into two
//     triangles along their 0-2 diagonal), lambda_i barycentric, sum lambda_i = 1.
//   Wall velocity:  u_w = sum_i lambda_i v_i                (v_i node velocities)
//   Bounce-back (done by the fluid): f_qbar(x, t+1) = f*_q(x, t) - 2 w_q rho0 (c_q.u_w)/c_s^2,
//     momentum to the solid  p = (f*_q + f_qbar) c_q.
//   Force on node i:  F_i = sum_links lambda_i p / dt   (same weights: equal and opposite).
//   Two-step average (paper's stabilisation, average_two_steps: true):
//     F_i(applied, n) = (F_i(n) + F_i(n-1))/2,  v_i in u_w := (v_i(t_{n+1}) + v_i(t_n))/2.
//   Cells a moving surface covers: their mass rho and momentum rho u leave the fluid; the
//     momentum goes to the nodes of the nearest surface crossing in the cell's z column.
//   Cells it uncovers: equilibrium at u = u_w (nearest crossing) and
//     rho = mean(rho of fluid neighbours that were fluid before) + delta,
//     delta = the mass debt of the ledger shared over this step's new cells, |delta| <=
//     mass_correction_limit * rho (mass_correction: true); the body loses rho u_w.
//   Stability of the explicit coupling (first geometry update): per free node i of body b the
//     moving-wall term returns F_i = -A_i u per step for a node patch moving at u, with
//     A_i = sum_{links l at i} lambda_i 6 w_q rho_ref c_q c_q^T (sum_j lambda_j = 1). alpha_i =
//     largest eigenvalue of A_i. m v_{n+1} = m v_n - alpha v_n is stable for alpha dt/m < 2;
//     with the two-step average of forces and wall velocities, for alpha dt/m < 4/3 (roots of
//     z^3 - (1 - a) z^2 + 2 a z + a, a = alpha dt/4m). ConfigError `bodies[b].mass` if
//     max_i alpha_i dt/m > safety * bound; smallest stable mass = max alpha_i dt/(safety bound).
//     average_two_steps: false with free linked nodes of finite mass: ConfigError
//     `coupling.average_two_steps` (unstable at every mass, module doc).
//   Mass ledger: debt D = covered mass - uncovered mass - sum_links(-6 w_q rho_ref c_q.u_w)
//     - spread mass; rho_ref = mean fluid density after the first geometry update (= rho0 for
//     a fresh fluid). mass_correction: after the uncovered cells, a debt |D| > mass_tolerance
//     M0 left at the end of a geometry update is spread over all fluid cells at rest,
//     drho = D / (fluid cells) (Fluid::add_density: momentum unchanged), so |M - M0| stays
//     below mass_tolerance M0 plus one step's moving-wall mass. It absorbs the fluctuation of
//     the solid volume on the lattice (a sphere R 5 translating: +-5 cells).
//   Regions (mass_regions: true): at the first geometry update the fluid cells are labelled by
//     connected component over the 18 links: the largest is the outer fluid (label 0), every
//     other is enclosed (label 1: a capsule's interior, a pocket). An uncovered cell takes
//     label 1 if all its fluid neighbours have it, else 0 (a breach if they are mixed). The
//     terms of enclosed cells and links form D_enclosed, which is never repaid (the enclosed
//     fluid's moving-wall mass between cell transitions is its compression, and over a
//     transition it balances the covered or uncovered cell); only D - D_enclosed is, through
//     the outer fluid's uncovered cells and then over the outer fluid's cells. With one
//     global ledger (false) the enclosed fluid shares the repayment of the outer fluid's debt
//     in proportion to its cells, which changes a capsule's volume by percent.
//   Enclosed fluid volume: a closed surface whose fluid-side normals point into the region it
//     encloses (a shell's inner layer) bounds a fluid compartment, V = -(1/6) sum_triangles
//     a.(b x c), V0 at bind. The observable <body>.<surface>_volume_change is V/V0 - 1; at every
//     geometry update |V/V0 - 1| > max_volume_change throws NumericalInstability (a growing
//     breathing mode of a soft heavy shell, a breach, or, with mass_regions: false, enclosed
//     fluid lost to the global ledger).
//   Breathing check: V/V0 of every compartment is fed to a GrowthWatch (capsim/core/
//     growth_watch.hpp) at every geometry update; when the energy of its second difference per
//     window of breathing_window steps has risen in 4 or more windows in a row, by
//     breathing_rise over them, and steadily over the last 4 (exponential growth),
//     NumericalInstability (the breathing mode of a soft heavy shell, which grows from
//     round-off: the inner layer moves radially against the enclosed fluid).
//
// Geometry algorithm (cost grows with the surface, not with the box)
//   Inside/outside: each triangle is rasterised onto the vertical lattice lines (x, y integer)
//   that pierce it (per-face bounding box, watertight edge tests with a symbolic perturbation
//   for lines through edges or vertices). In each column of the body's bounding box the
//   crossings are sorted by height; walking down from above, a face whose normal points up
//   enters solid material (+1), one whose normal points down leaves it (-1); cells with depth
//   > 0 are solid (a cell centre exactly on a surface is solid). An open surface (substrate
//   top) thus makes everything below it solid down to z = 0.
//   Links: the same rasterisation along the 9 lattice line families of D3Q19 (3 axes, 6 face
//   diagonals); each crossing whose fluid-side end is a fluid cell and whose other end is a
//   solid cell is one link. Duplicates (overlapping surfaces) are dropped.
//   One pass per triangle finds the crossings of all 9 families and the z crossings of the
//   classification. A body whose node positions are bitwise those of the last update (static)
//   reuses its solid cells and raw crossings (only the flag tests are redone) and its cells are
//   skipped in the transition pass unless a moving body claims one (then all records are
//   compared). With step.threads > 1 a body's triangles are split into contiguous chunks, one
//   per thread, read back in chunk order (same links in the same order for any thread count).
//
// Parameters (schema keys)
//   average_two_steps     bool  true   -       average forces and wall velocities over 2 steps
//   mass_correction       bool  true   -       repay the mass ledger through uncovered cells
//   mass_correction_limit real  0.01   1       max relative density change per uncovered cell
//   mass_tolerance        real  1e-6   1       relative drift above which the debt is spread
//                                              over all fluid cells (mass_correction)
//   mass_regions          bool  true   -       repay only the outer fluid's debt, over the
//                                              outer fluid (enclosed fluid kept apart)
//   max_wall_mach         real  0.5    1       |u_w|/c_s above this stops the run
//   max_volume_change     real  0.1    1       |V/V0 - 1| of a fluid volume enclosed by a
//                                              closed surface (a capsule's inner layer) above
//                                              which the run stops (0: off)
//   breathing_window      int   512    steps   window of the breathing check (0: off)
//   breathing_rise        real  100    1       energy factor over 4+ steadily rising windows
//                                              that stops the run
//   check_stability       bool  true   -       refuse node masses the explicit coupling
//                                              cannot carry (ConfigError bodies[i].mass)
//   verify_links          bool  false  -       check every fluid cell next to solid has a link
//
// YAML
//   coupling: {model: bounce_back, average_two_steps: true}
//
// Restrictions: D3Q19 fluids only (the 18 link directions are the 9 line families). x and y
//   are periodic, z too when Fluid::periodic_z() says so: a body may sit across any periodic
//   seam (nodes unwrapped, cells wrapped into the box). With flat walls a closed surface must
//   stay inside z in [-1/2, nz - 1/2]; an open surface must span the periodic x-y box and
//   needs the bottom wall of the fluid below it.
//
// Refused (before anything is rasterised or run)
//   At every geometry update, NumericalInstability naming the body, node, position and step: a
//   node that is not finite, lies more than a box height outside the fluid in z or beyond
//   |x|, |y| = 1e8, or a body whose x-y extent grew by more than a box length since bind (a
//   body whose integration blew up; the rasteriser's work arrays are sized by the bodies).
//   At the first geometry update of a scene (step 0), ConfigError naming bodies[i]: two bodies
//   that overlap (a lattice cell solid in both, or a node whose cell and six face neighbours
//   are another body's solid: a capsule inside the substrate, overlapping capsules); and, at
//   any first update, bodies that leave no fluid cell (a substrate as tall as the box).
//
// References
//   Ladd, J. Fluid Mech. 271, 285 (1994) (moving bounce-back, covering/uncovering).
//   Bouzidi, Firdaouss & Lallemand, Phys. Fluids 13, 3452 (2001) (not used: links are halfway).
//   Alexeev, Verberg & Balazs, Macromolecules 38, 10244 (2005); Soft Matter 2, 499 (2006)
//   (LBM/LSM fluid-filled capsules). docs/modules/coupling_bounce_back.md.
#pragma once

#include <capsim/core/params.hpp>
#include <capsim/interfaces/coupling.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace capsim {
class Registry;
struct SceneSizes;
} // namespace capsim

namespace capsim::coupling {

namespace detail {
struct BounceBackState; // geometry work arrays and per-body buffers (src/state.hpp)
}

/// Typed parameters (designated initialisers welcome).
struct BounceBackParams {
  bool average_two_steps = true;
  bool mass_correction = true;
  double mass_correction_limit = 0.01;
  double mass_tolerance = 1e-6;
  bool mass_regions = true;
  double max_wall_mach = 0.5;
  double max_volume_change = 0.1;
  std::int64_t breathing_window = 512; ///< 0: the growing-oscillation check is off
  double breathing_rise = 100.0;
  bool verify_links = false;
  bool check_stability = true;
  std::string key_path = "coupling"; ///< prefix of ConfigError key paths

  static BounceBackParams from(const ParamSet& p, const std::string& key_path = "coupling");
};

/// Schema of the `bounce_back` coupling.
Schema bounce_back_schema();

/// Explicit-coupling stability estimate of one body (first geometry update; see
/// docs/modules/coupling_bounce_back.md, "Stability of the explicit coupling").
/// A deformable body is judged node by node (alpha_max against the node mass); a free rigid
/// body as a whole (its 6 rigid degrees of freedom against its mass and inertia); a fixed or
/// prescribed rigid body is not judged (forces do not move it: `checked` is false).
struct CouplingStability {
  BodyMotion motion = BodyMotion::deformable; ///< what the body said (ElasticBody::motion())
  bool checked = false;   ///< a criterion applies (deformable with free nodes, or free rigid)
  double alpha_max = 0;   ///< max over free nodes of the largest eigenvalue of A_i [m/dt]
  std::int64_t node = -1; ///< the node where it occurs
  /// Deformable: the node mass [m]; free rigid: the total mass M [m].
  double mass = 0;
  /// Deformable: alpha_max * dt / mass. Free rigid: lambda_rigid * dt, lambda_rigid the
  /// largest generalised eigenvalue of C x = lambda diag(M, M, M, I) x, C = sum_i J_i^T A_i
  /// J_i the wall response of the rigid motion (V, Omega), J_i u = V + Omega x r_i.
  double ratio = 0;
  double limit = 0;    ///< stable bound of the ratio (with the safety margin)
  double min_mass = 0; ///< smallest stable node mass (rigid: total mass at the same shape) [m]
  /// Largest eigenvalue of sum_i A_i over the body: the coefficient of a rigid translation
  /// (a rigid translation of total mass M alone is stable for alpha_body * dt / M < limit)
  /// [m/dt].
  double alpha_body = 0;
};

/// Counters of the last geometry update and of the run so far.
struct BounceBackStats {
  std::size_t links = 0;          ///< links of the last geometry update
  std::size_t solid_cells = 0;    ///< cells flagged solid (all bodies)
  std::size_t fallback_links = 0; ///< links found only by verify_links (last update)
  std::int64_t covered = 0;       ///< cells turned solid so far (after the first update)
  std::int64_t uncovered = 0;     ///< cells turned fluid so far
  double mass_covered = 0;        ///< mass removed with covered cells [m]
  double mass_uncovered = 0;      ///< mass given to uncovered cells [m]
  double mass_wall = 0;           ///< estimated mass the moving-wall term gave the fluid [m]
  double mass_spread = 0;         ///< mass the correction spread over all fluid cells [m]
  double mass_initial = 0;        ///< fluid mass after the first geometry update [m]
  double rho_ref = 1;             ///< reference density of the ledger [m/dx^3]
  /// The enclosed fluid's share of the ledger (uncovered - covered + moving-wall mass of its
  /// cells and links; mass_regions), never repaid [m].
  double mass_enclosed = 0;
  std::int64_t enclosed_cells = 0;  ///< fluid cells labelled enclosed (region 1) now
  std::int64_t region_breaches = 0; ///< uncovered cells with outer and enclosed neighbours
  /// Estimated fluid mass change since the first update (the ledger) [m].
  double ledger() const { return mass_uncovered - mass_covered + mass_wall + mass_spread; }
  /// The outer fluid's part of it, the part the correction repays [m].
  double outer_ledger() const { return ledger() - mass_enclosed; }
};

class BounceBack final : public Coupling {
public:
  explicit BounceBack(const BounceBackParams& params);
  ~BounceBack() override;

  std::string_view model() const override { return "bounce_back"; }
  void bind(Fluid& fluid, std::span<ElasticBody* const> bodies) override;
  void hydrodynamic_forces(const StepInfo& step, const BoundaryLinks& links) override;
  void update_geometry(const StepInfo& step, BoundaryLinks& links) override;
  void report(GroupReport& report, const Units& units) const override;
  void observe(Observables& out) const override;
  std::size_t memory_bytes() const override;
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in) override;

  // --- extras (tests, tools) ------------------------------------------------------------
  const BounceBackParams& params() const { return p_; }
  const BounceBackStats& stats() const { return stats_; }
  /// Total hydrodynamic force applied to body b in the last hydrodynamic_forces call.
  std::array<double, 3> body_force(std::size_t b) const;
  /// Links of the last geometry update that belong to body b.
  std::size_t body_links(std::size_t b) const;
  /// Solid volume of body b on the lattice: its solid cells after the last geometry update
  /// [dx^3] (a fluid-filled shell: the cells of the shell material only).
  double body_solid_volume(std::size_t b) const;
  /// Radius of the sphere of that volume, (3 V/(4 pi))^(1/3) [dx].
  double body_equivalent_radius(std::size_t b) const;
  /// Cells inside body b's outer surface at its last classification (its solid cells and the
  /// fluid it encloses; equal to the solid cells of a body without enclosed fluid) [dx^3].
  double body_outer_volume(std::size_t b) const;
  /// Momentum the fluid has given up but the bodies have not received yet (the half step of
  /// the two-step average and the impulses of covered/uncovered cells waiting for the next
  /// force phase). Fluid + bodies + this is conserved exactly.
  std::array<double, 3> momentum_in_transit() const;
  /// Exact relative fluid mass drift since the first geometry update (scans the fluid).
  double mass_drift() const;
  /// Stability estimate of body b, computed by the first update_geometry (the scheduler's
  /// initialise), which throws ConfigError naming bodies[b].mass if ratio > limit.
  const CouplingStability& stability(std::size_t b) const;
  /// Stable bound of alpha dt/m: 2 (explicit) or 4/3 (two-step average), times the
  /// safety factor kStabilitySafety and divided by kFluidFeedback.
  double stability_limit() const;
  /// Safety factor on the linear bound and the fluid feedback factor (see the module doc).
  static constexpr double kStabilitySafety = 0.9;
  static constexpr double kFluidFeedback = 1.0;

private:
  BounceBackParams p_;
  BounceBackStats stats_;
  std::unique_ptr<detail::BounceBackState> impl_;
};

/// `capsim bench coupling [--steps N] [--reps N] [--threads N] [--warmup N] [--static]
/// [--frozen] [--json] [--hash N]`: time of the coupling phases (hydrodynamic_forces +
/// geometry_update) against the fluid phases and the lattice's in-place copy bound for the
/// paper's scene geometry (capsule R = 12.5 above a substrate surface in the 70x40x46 box).
/// Threads: --threads, else OMP_NUM_THREADS, else 1. The fluid (lbm_d3q19) and the shell
/// (lsm_shell) are built through `registry`'s factories; without them it says so and returns 2.
/// Writes to `out`.
int run_benchmark(const Registry& registry, const std::vector<std::string>& args,
                  std::ostream& out);

/// Bytes a BounceBack allocates in a scene of these sizes, with the BoundaryLinks it fills: the
/// per-cell arrays, the per-node and per-triangle buffers, the crossings and links (from the
/// bodies' surface areas) and the solid-cell lists (from their volumes). Builds nothing.
std::size_t bounce_back_memory_estimate(const SceneSizes& sizes);

} // namespace capsim::coupling

namespace capsim::modules {
/// Registers coupling `bounce_back` and benchmark `coupling`.
void register_coupling_bounce_back(Registry& registry);
} // namespace capsim::modules
