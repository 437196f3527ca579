// capsim/fluid/lbm_d3q19.hpp -- D3Q19 BGK lattice-Boltzmann fluid (module `lbm_d3q19`).
//
// What it models
//   An isothermal, weakly compressible Newtonian fluid on a regular nx*ny*nz lattice
//   (lattice units dx = dt = 1), periodic in x and y, bounded in z by two flat walls at
//   z = -1/2 (bottom, at rest) and z = nz - 1/2 (top, moving in x at top_wall_velocity from
//   step top_wall_start_step on), the shear cell of the paper (sec. 2.3: 70 x 40 x 46 nodes,
//   tau = 1, V_w = 1e-4 dx/dt switched on at t_start = 1.5e5 dt). With both walls off, z is
//   periodic too. Solid bodies enter through cell flags and BoundaryLinks (moving bounce-back).
//
// Formulas (c_s^2 = 1/3, weights w_0 = 1/3, w_1..6 = 1/18, w_7..18 = 1/36)
//   Update (BGK, Guo forcing):   f_q(x + c_q, t + 1) = f_q + (feq_q - f_q)/tau + S_q
//   Equilibrium:                 feq_q = w_q rho [1 + 3 c.u + 9/2 (c.u)^2 - 3/2 u.u]
//   Moments:                     rho = sum_q f_q,   rho u = sum_q c_q f_q + F/2
//   Guo et al. (2002) source:    S_q = (1 - 1/(2 tau)) w_q [3 (c_q - u) + 9 (c_q.u) c_q] . F
//   Viscosity:                   nu = (tau - 1/2)/3  [dx^2/dt]
//   Moving bounce-back on a link (fluid cell x, direction q into a wall/solid of velocity u_w):
//       f_qbar(x, t + 1) = f*_q(x, t) - 2 w_q rho0 (c_q . u_w)/c_s^2
//       momentum to the solid   = (f*_q(x, t) + f_qbar(x, t + 1)) c_q
//   (f* is post-collision). Walls sit half-way between nodes (mid-grid bounce-back).
//
// Initial state (initial_flow): rest (equilibrium at rho0, u = 0); uniform (equilibrium at
//   initial_velocity); couette (u_x = V (z + 1/2)/nz, V = top_wall_velocity, walls on and the
//   top wall moving from step 0); poiseuille (the steady flow of body_force and the walls,
//   u = V z'/H + g z'(H - z')/(2 nu) + g (16 Lambda - 3)/(24 nu), z' = z + 1/2, H = nz,
//   g = F/rho0, Lambda = (tau - 1/2)^2: the lattice's own steady solution, BGK slip
//   included). couette and poiseuille start from the exact steady populations of the lattice
//   (equilibrium, Guo source and every non-equilibrium term of the discrete steady solution,
//   the Chapman-Enskog -3 w tau c_x c_z u' among them), so the shear stress is the steady one
//   from step 0 and the profile stays steady to round-off. See docs/modules/lbm_d3q19.md.
//
// Parameters: LbmD3Q19::schema() is their one description (key, type, default, range, unit,
// meaning), checked for scene files and for an LbmD3Q19Params filled in C++ alike;
// `capsim modules lbm_d3q19` prints it and docs/modules/lbm_d3q19.md shows it as a table
// generated from it. Cross-checks beyond the ranges: both walls on or both off, and no wall
// velocity without a top wall.
//
// YAML
//   fluid: {model: lbm_d3q19, nx: 70, ny: 40, nz: 46, tau: 1.0, top_wall_velocity: 1.0e-4,
//   top_wall_start_step: 150000}
//   fluid: {model: lbm_d3q19, nx: 70, ny: 40, nz: 46, top_wall_velocity: 1.0e-4,
//   initial_flow: couette}      # the shear cell already sheared at step 0
//
// Implementation: pull (reversed-propagation) scheme, two lattices A/B swapped every step,
// structure of arrays (19 q-major blocks of a padded grid with one ghost layer on every side),
// double precision, OpenMP over (z, y) rows, software prefetching. The fields are computed on
// demand: collide_stream writes them only if they were read since the previous update, else
// the next fields() recomputes them (one pass, same bits). See docs/modules/lbm_d3q19.md.
//
// References
//   Qian, d'Humieres & Lallemand, Europhys. Lett. 17, 479 (1992)  (D3Q19 BGK).
//   Guo, Zheng & Shi, Phys. Rev. E 65, 046308 (2002)              (forcing).
//   Ladd, J. Fluid Mech. 271, 285 (1994)                          (moving bounce-back).
//   Ginzburg, Verhaeghe & d'Humieres, Commun. Comput. Phys. 3, 427 (2008) (exact Poiseuille).
//   Wellein et al., Comput. Fluids 35, 910 (2006)                 (data layouts, performance).
#pragma once

#include <capsim/core/params.hpp>
#include <capsim/interfaces/fluid.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace capsim {

class Registry;

/// Typed parameters of LbmD3Q19 (designated initialisers welcome).
struct LbmD3Q19Params {
  int nx = 70, ny = 40, nz = 46;
  double tau = 1.0;
  double rho0 = 1.0;
  double top_wall_velocity = 0.0;
  std::int64_t top_wall_start_step = 0;
  bool bottom_wall = true;
  bool top_wall = true;
  Vec3 body_force{0.0, 0.0, 0.0};
  double mach_warning = 0.1;
  double velocity_limit = 0.5773502691896258; ///< c_s: |u| above it stops the run
  /// Initial state: "rest", "uniform" (initial_velocity), "couette" (the linear profile of the
  /// moving top wall), "poiseuille" (the steady profile of body_force and the walls).
  std::string initial_flow = "rest";
  Vec3 initial_velocity{0.0, 0.0, 0.0}; ///< initial_flow "uniform" only
  std::string key_path = "fluid";       ///< prefix of ConfigError key paths

  /// Reads a ParamSet validated against LbmD3Q19::schema().
  static LbmD3Q19Params from(const ParamSet& p, const std::string& key_path = "fluid");
};

class LbmD3Q19 final : public Fluid {
public:
  static constexpr int Q = 19;

  /// Validates (ConfigError naming "<key_path>.<key>") and allocates; the state is the
  /// initial flow of params.initial_flow (default: the equilibrium at rest with density rho0
  /// everywhere).
  explicit LbmD3Q19(const LbmD3Q19Params& params);

  static Schema schema();
  /// Bytes the constructor allocates for these parameters (equals memory_bytes() afterwards).
  static std::size_t memory_estimate(const LbmD3Q19Params& params);

  // --- Fluid ----------------------------------------------------------------------------
  std::string_view model() const override { return "lbm_d3q19"; }
  GridExtent extent() const override { return {nx_, ny_, nz_}; }
  /// True with both walls off.
  bool periodic_z() const override { return z_periodic_; }
  int directions() const override { return Q; }
  std::span<const int> direction(int q) const override;
  double weight(int q) const override;

  void apply_boundaries(const StepInfo& step, BoundaryLinks* links) override;
  void collide_stream(const StepInfo& step) override;

  FluidFields fields() const override;
  std::span<std::uint8_t> cell_flags() override;
  void reinitialise(std::span<const std::int64_t> cells, std::span<const double> rho,
                    std::span<const double> ux, std::span<const double> uy,
                    std::span<const double> uz) override;
  std::span<std::uint16_t> cell_regions() override;
  void add_density(std::span<const double> drho) override;

  std::int64_t find_non_finite() const override;
  /// Mass sum(f*) and momentum sum(c f*) of the post-collision populations over fluid cells,
  /// including the add_density increments pending for the next update.
  /// The momentum equals sum(rho u) + F/2 per fluid cell; it changes each step by exactly
  /// N_fluid F minus the momentum given to walls and links (the ledger identity).
  void totals(double& mass, double& px, double& py, double& pz) const override;
  void report(GroupReport& report, const Units& units) const override;
  /// The groups report() gives, from the parameters alone (`capsim check` builds no fluid).
  static void groups(const LbmD3Q19Params& params, GroupReport& report, const Units& units);
  void observe(Observables& out) const override;
  std::size_t memory_bytes() const override;
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in) override;

  // --- extras (not in the interface) -----------------------------------------------------
  const LbmD3Q19Params& params() const { return params_; }
  double viscosity() const { return (params_.tau - 0.5) / 3.0; }
  /// Top-wall x-velocity that apply_boundaries uses at `step`.
  double top_wall_velocity(std::int64_t step) const;
  /// Momentum given to the bottom / top wall in the last apply_boundaries call.
  const Vec3& bottom_wall_momentum() const { return wall_p_[0]; }
  const Vec3& top_wall_momentum() const { return wall_p_[1]; }
  /// Throws NumericalInstability (step, phase "check", module, cell (x,y,z)) if
  /// find_non_finite() finds a bad cell.
  void check_finite(std::int64_t step) const;
  /// Post-collision population q of cell (x, y, z) (tests, diagnostics).
  double population(int q, int x, int y, int z) const;
  /// Velocity of the initial flow at height z (cell centre z, any z for the profiles), as
  /// params().initial_flow defines it [dx/dt].
  Vec3 initial_velocity_at(double z) const;

private:
  std::size_t pad_index(int x, int y, int z) const {
    return std::size_t(x + 1) +
           std::size_t(px_) * (std::size_t(y + 1) + std::size_t(py_) * (z + 1));
  }
  void fill_periodic_halo(double* f, int threads) const;
  void apply_flat_wall(double* f, bool top, double uwx);
  /// Brings the fields cache up to date (one pass over the last update's source lattice when
  /// it is stale) and asks the next update to write the fields directly. Called by every
  /// reader of the fields: fields(), observe(), find_non_finite(), reinitialise(), and by
  /// cell_flags() (the refresh uses the flags of the last update).
  void refresh_fields() const;
  /// Writes the initial flow of params_.initial_flow into both lattices and the fields
  /// (constructor; src/initial_flow.cpp).
  void set_initial_flow();

  LbmD3Q19Params params_;
  int nx_, ny_, nz_;
  int px_, py_;           // padded extents in x, y (one ghost layer each side)
  std::size_t block_ = 0; // doubles per q block (padded cells, rounded up)
  bool z_periodic_ = false;
  std::vector<double> f_[2]; // 19 q-major blocks each
  int cur_ = 0;              // f_[cur_] holds post-collision populations
  // Fields cache, unpadded, linear index x + nx*(y + ny*z). collide_stream writes it only when
  // the fields were read since the previous update (fields_wanted_); otherwise it marks it
  // stale and refresh_fields() recomputes it from f_[1 - cur_] (the source lattice of that
  // update, untouched until the next one) with the same arithmetic: identical bits.
  mutable std::vector<double> rho_, ux_, uy_, uz_;
  mutable bool fields_stale_ = false;
  mutable bool fields_wanted_ = false;
  int refresh_threads_ = 1;         // thread count of the last update, for the refresh
  std::vector<std::uint8_t> flags_; // unpadded
  // add_density: region label per cell (unpadded) and the increments pending for the next
  // collide_stream, per label.
  std::vector<std::uint16_t> regions_;
  std::vector<double> add_;
  bool add_pending_ = false;
  std::array<Vec3, 2> wall_p_{};
};

namespace lbm {
/// `capsim bench lbm [--json] [--quick] [--steps N] [--reps N]`: fluid update rate (MLUPS)
/// against a copy kernel of the same data volume, 70x40x46 and 128^3, 1 and 2 threads.
/// Writes only to `out`; returns 0 on success, 2 for bad arguments.
int run_benchmark(const std::vector<std::string>& args, std::ostream& out);
} // namespace lbm

namespace modules {
/// Registers fluid `lbm_d3q19` and benchmark `lbm`.
void register_lbm_d3q19(Registry& registry);
} // namespace modules

} // namespace capsim
