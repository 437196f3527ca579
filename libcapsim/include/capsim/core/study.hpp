// capsim/core/study.hpp -- the paper's experiment as a scene section: dimensionless controls,
// time compression, the quantities a study reports, and the regime of a capsule's motion.
//
//   study:
//     capsule: capsule        # body whose modulus E_cap is the reference
//     substrate: substrate    # body that replaces the bottom wall (channel H from its top)
//     adhesion: bonds         # adhesion instance joining them ("" : the first one)
//     shear_rate: 0.16        # gamma_dot / gamma_dot_0          -> fluid wall velocity
//     E: 0.073                # E_sub / E_cap                    -> substrate spring constant
//     Phi: 0.62               # kappa N / (E_cap h)              -> bond stiffness
//     k_off: 2.7              # k_off / gamma_dot_0              -> adhesion k_off
//     k_on: 1.0e-3            # on-rate [1/dt]                   -> adhesion k_on
//     time_compression: 10    # s: rates x s, step counts / s (ParamSpec::time_scaling)
//
// A control that is given sets the raw key it determines (which the scene must then not give
// too); controls that are left out leave the raw values as they are. `capsim check` prints
// both forms. The effective scene (to_yaml) holds the raw values only, with the compression
// recorded as `compression_applied`, so that loading it again gives the same scene.
// Details and the regime rule: docs/study.md.
#pragma once

#include <capsim/core/params.hpp>
#include <capsim/core/units.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace capsim {

struct Scene;
class Registry;

/// The schema of the `study` section.
const Schema& study_schema();
/// Keys of study_schema() that are controls (optional: absent = not given).
const std::vector<std::string>& study_controls();

/// One reported quantity of a study.
struct StudyQuantity {
  std::string name; ///< "shear_rate", "Ca", "gamma_dot [1/s]", ...
  double value = 0;
  std::string unit;    ///< lattice or physical unit, "1" for dimensionless
  std::string meaning; ///< definition and how it was computed
};

/// The study's quantities in both forms (dimensionless controls at s = 1, the raw lattice
/// values, Ca, Re, and the physical units of the paper's sec. 2.2). Throws ConfigError when the
/// bodies or adhesion the study names are missing or do not report the needed properties.
std::vector<StudyQuantity> study_report(const Scene& scene, const Registry& registry);

/// Geometry of the channel a study implies: the capsule's radius, the channel height H between
/// the substrate top (or the bottom wall) and the top wall, and gamma_dot = V_w / H.
struct StudyGeometry {
  double radius = 0;        ///< capsule outer radius R [dx]
  double channel = 0;       ///< H [dx]
  double floor = 0;         ///< z of the channel floor (substrate top or bottom wall) [dx]
  double wall_velocity = 0; ///< V_w [dx/dt] (raw, compressed)
  double shear_rate = 0;    ///< V_w / H [1/dt] (raw, compressed)
  std::int64_t wall_start_step = 0;
  double compression = 1; ///< total s in the raw values
};
StudyGeometry study_geometry(const Scene& scene, const Registry& registry);

/// Regime of a capsule's motion, from its centre-of-mass x(t) after the flow starts.
struct RegimeRule {
  std::int64_t start_step = 0;    ///< first step with the flow on
  std::int64_t window = 45000;    ///< window length [steps]
  double moving_velocity = 0;     ///< a window moves if its mean velocity exceeds this [dx/dt]
  double min_displacement = 0.01; ///< ... and its displacement exceeds this [dx]
  /// ... and its displacement exceeds this many RMS residuals of x about its least-squares line
  /// over the window's rows (the jiggle of a bound capsule; needs >= 3 rows, else not applied)
  double noise_factor = 3; ///< (the defaults are those of study.regime_* in the schema)
};
struct RegimeResult {
  std::string regime;       ///< "stationary", "saltation", "rolling" or "undetermined"
  double mean_velocity = 0; ///< over the last three quarters of the run [dx/dt]
  int windows = 0;          ///< windows after start_step
  int moving_windows = 0;
  int stops = 0; ///< moving -> stopped transitions
  std::int64_t first_moving_step = -1;
  std::int64_t last_moving_end = -1; ///< end step of the last moving window (-1: none)
  double start = 0;                  ///< first step the windows cover
  std::string reason;                ///< one line: why this regime
};
/// steps and x: the rows of the run (any spacing, increasing steps); see docs/study.md.
RegimeResult classify_regime(const std::vector<double>& steps, const std::vector<double>& x,
                             const RegimeRule& rule);

/// Least-squares line through the rows with a <= step <= b, with the standard error of its
/// slope from the residuals by block averaging (correlated noise): for blocks of m consecutive
/// rows, m = 1, 2, 4, ... while at least kTrendMinBlocks blocks remain, the variance of the
/// slope is sum_k (sum_{i in block k} c_i e_i)^2 x n_b/(n_b - 2), c_i = (t_i - mean t)/S_tt,
/// e_i the residuals; the standard error is the largest of these (docs/study.md).
struct LinearTrend {
  double slope = 0; ///< [unit of y per step]
  double se = 0;    ///< standard error of the slope; NaN with fewer than 3 rows
  double mean = 0;  ///< mean of y over the rows
  double rms = 0;   ///< RMS residual of the rows about the line
  std::size_t rows = 0;
  std::size_t block = 0; ///< rows per block of the largest estimate (the one reported)
};
inline constexpr std::size_t kTrendMinBlocks = 10;
LinearTrend fit_trend(const std::vector<double>& steps, const std::vector<double>& y, double a,
                      double b);

/// A velocity can be told from zero when it exceeds this many standard errors of the fit.
inline constexpr double kCreepResolutionSigmas = 3.0;
/// The paper's run length [steps at s = 1], over which the creep's displacement is reported.
inline constexpr double kPaperRunSteps = 2.0e6;

/// What a regime label rests on: the capsule's velocity fitted over the stretch the label is
/// about (stationary: from the end of the last moving window, or the flow start, to the end;
/// rolling: from the first moving window on; saltation, undetermined: from the flow start),
/// its standard error and the smallest velocity the run can tell from zero.
struct CreepEstimate {
  double from_step = 0, to_step = 0; ///< the stretch fitted
  double velocity = 0;               ///< fitted slope of x(t) [dx/dt]
  double se = 0;                     ///< its standard error [dx/dt] (NaN: < 3 rows)
  double resolution = 0;             ///< kCreepResolutionSigmas x se [dx/dt]
  bool resolved = false;             ///< |velocity| > resolution
  double displacement_2e6 = 0;       ///< velocity x kPaperRunSteps / s [dx]
  double resolution_2e6 = 0;         ///< resolution x kPaperRunSteps / s [dx]
  std::size_t rows = 0, block = 0;
  /// "stationary (creep resolved: v = ... +- ... dx/dt = ... gamma_dot R, ... dx over 2e6
  /// steps)", "stationary (no creep resolved: |v| < ...)", "rolling (v = ...)": the label with
  /// what it rests on. The regime itself is not changed.
  std::string label;
};
/// gamma_R: gamma_dot R [dx/dt] (raw), for the label's velocity in the paper's unit (0: left
/// out); compression: the s of the raw values.
CreepEstimate estimate_creep(const std::vector<double>& steps, const std::vector<double>& x,
                             const RegimeRule& rule, const RegimeResult& regime, double gamma_R,
                             double compression);

/// The slip ratio omega R / v of a rolling capsule over the rows with a <= step <= b: the mean
/// of omega_y r_mean over the mean of vcom_x (1: rolling without slip, 0: sliding; NaN when the
/// mean velocity is 0 or there are no rows).
double slip_ratio(const std::vector<double>& steps, const std::vector<double>& omega_y,
                  const std::vector<double>& r_mean, const std::vector<double>& vcom_x, double a,
                  double b);

/// Contact preparation (study.prepare): what the convergence criterion watches. Each
/// criterion is a timeseries column; its value is taken relative to `reference` (the channel
/// floor for the capsule's com_z, so that the centre's height above the floor is tested).
struct ContactCriterion {
  std::string name;
  double reference = 0;
};
/// The criteria of study.prepare_observables, checked against the observables a run reports
/// (`available`, timeseries column names); ConfigError names an unknown one.
std::vector<ContactCriterion> contact_criteria(const Scene& scene, const Registry& registry,
                                               const std::vector<std::string>& available);
/// A criterion holds when its fitted change plus kContactSigmas standard errors is at most
/// the tolerance times its value: the data show that it changes less than that.
inline constexpr double kContactSigmas = 2.0;
struct ContactCheck {
  std::string name;
  double mean = 0;     ///< window mean minus the reference
  double change = 0;   ///< fitted slope per 1e5 steps (at s = 1)
  double se = 0;       ///< its standard error (fit_trend)
  double bound = 0;    ///< |change| + kContactSigmas se
  double relative = 0; ///< bound / |mean|
  bool held = false;   ///< bound <= tolerance |mean|, over a full window
};
struct ContactConvergence {
  bool converged = false; ///< every criterion held
  double step = 0;        ///< the last row's step
  std::vector<ContactCheck> checks;
  std::string reason; ///< which criteria held and which did not, with their numbers
};
/// The convergence of a contact at the last row: each series (one per criterion, rows at
/// `steps`) fitted over the last `window` steps (fit_trend); needs rows over a whole window.
/// steps_per_1e5: raw steps that make 1e5 steps at s = 1 (1e5 / s).
ContactConvergence check_contact(const std::vector<double>& steps,
                                 const std::vector<std::vector<double>>& series,
                                 const std::vector<ContactCriterion>& criteria, double window,
                                 double tolerance, double steps_per_1e5);

namespace detail {
/// Applies the controls and the time compression of scene.study to the scene's raw values.
/// `given` holds the key paths the scene file gave explicitly ("fluid.top_wall_velocity",
/// "bodies[1].k"); a control that would set one of them is a ConfigError.
struct RawSections {
  ParamSet* run;
  ParamSet* output;
};
void apply_study(Scene& scene, RawSections raw, const std::vector<std::string>& given,
                 const Registry& registry);
} // namespace detail

} // namespace capsim
