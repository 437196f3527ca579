// The study section (capsim/core/study.hpp): controls -> raw values and back, time
// compression, the effective scene's round trip, Bell vs Morse, and the regime rule.
#include <capsim/capsim.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <random>
#include <string>

using namespace capsim;

namespace {

std::map<std::string, double> report_map(const Scene& s, const Registry& reg) {
  std::map<std::string, double> m;
  for (const auto& q : study_report(s, reg))
    m[q.name] = q.value;
  return m;
}

const ModuleSpec& spec_of(const Scene& s, const std::string& name) {
  for (const auto& b : s.bodies)
    if (b.name == name) return b;
  FAIL("no body " << name);
  return s.bodies.front();
}

/// x_of(t) at every step of t.
template <class F>
std::vector<double> sample(const std::vector<double>& t, F x_of) {
  std::vector<double> x;
  for (double v : t)
    x.push_back(x_of(v));
  return x;
}

const std::string kPaper = std::string(CAPSIM_SOURCE_DIR) + "/examples/paper/paper.yaml";

} // namespace

TEST_CASE("study controls set the raw values and the report gives them back", "[study]") {
  Registry reg;
  register_builtin_modules(reg);
  const Scene s = load_scene_file(kPaper, reg);
  const auto q = report_map(s, reg);
  CHECK(q.at("H") == Approx(45.0).epsilon(1e-14));
  CHECK(q.at("shear_rate") == Approx(0.16).epsilon(1e-12));
  CHECK(q.at("E") == Approx(0.073).epsilon(1e-12));
  CHECK(q.at("Phi") == Approx(0.62).epsilon(1e-12));
  CHECK(q.at("k_off") == Approx(7.6).epsilon(1e-12));
  CHECK(q.at("k_on") == Approx(1e-3).epsilon(1e-12));
  // The raw values themselves, from the paper's relations: V_w = gamma H, E_sub = 5 k_sub/2,
  // kappa = Phi E_cap h / N with E_cap = 5 k_cap/(2 l_cap).
  const double gamma0 = 1e-4 / 45.0;
  CHECK(s.fluid->params.real("top_wall_velocity") == Approx(0.16 * gamma0 * 45).epsilon(1e-12));
  const double e_cap = q.at("E_cap");
  CHECK(spec_of(s, "substrate").params.real("k") == Approx(0.073 * e_cap * 2 / 5).epsilon(1e-12));
  CHECK(s.adhesion[0].params.real("kappa") == Approx(0.62 * e_cap * 3 / 642).epsilon(1e-12));
  CHECK(s.adhesion[0].params.real("k_off") == Approx(7.6 * gamma0).epsilon(1e-12));
  // The paper's k_cap = 0.8e-4 and kappa = 3e-7 give Phi = 0.62 (to the 3 digits it quotes).
  CHECK(s.adhesion[0].params.real("kappa") == Approx(3e-7).epsilon(0.01));
  CHECK(q.at("Re(s=1)") == Approx(12.5 * 0.16 * gamma0 * 45 / (1.0 / 6)).epsilon(1e-12));
}

TEST_CASE("a control and the raw key it sets cannot both be given", "[study]") {
  Registry reg;
  register_builtin_modules(reg);
  try {
    (void)load_scene_file(kPaper, reg, {"bodies.substrate.k=2e-6"});
    FAIL("expected ConfigError");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies[1].k");
    CHECK(std::string(e.what()).find("study.E") != std::string::npos);
  }
  CHECK_THROWS_AS(load_scene_file(kPaper, reg, {"study.capsule=nope"}), ConfigError);
  CHECK_THROWS_AS(load_scene_file(kPaper, reg, {"study.E=-1"}), ConfigError);
  // Without the control the raw key is free.
  const Scene s = load_scene_file(kPaper, reg, {"bodies.substrate.k=2e-6", "study.E=null"});
  CHECK(spec_of(s, "substrate").params.real("k") == 2e-6);
}

TEST_CASE("time compression scales rates by s and step counts by 1/s, groups unchanged",
          "[study]") {
  Registry reg;
  register_builtin_modules(reg);
  const Scene a = load_scene_file(kPaper, reg);
  const Scene b = load_scene_file(kPaper, reg, {"study.time_compression=10"});
  const double s = 10;
  CHECK(b.run.steps == a.run.steps / 10);
  CHECK(b.output.timeseries_interval == a.output.timeseries_interval / 10);
  CHECK(b.output.checkpoint_interval == a.output.checkpoint_interval / 10);
  CHECK(b.fluid->params.integer("top_wall_start_step") == 15000);
  CHECK(b.study->params.integer("profile_step") == 110000);
  CHECK(b.study->params.integer("regime_window") == 4500);
  CHECK(b.fluid->params.real("top_wall_velocity") ==
        Approx(s * a.fluid->params.real("top_wall_velocity")).epsilon(1e-14));
  for (const char* k : {"kappa", "k_on", "k_off"})
    CHECK(b.adhesion[0].params.real(k) == Approx(s * a.adhesion[0].params.real(k)).epsilon(1e-14));
  for (const char* k : {"kappa_over_kT", "r0_kappa_over_kT", "u_s_over_kappa", "l_eq"})
    CHECK(b.adhesion[0].params.real(k) == a.adhesion[0].params.real(k));
  // The bell intervals are durations: 1/s of the steps, never below 1.
  const Scene c =
      load_scene_file(kPaper, reg,
                      {"study.time_compression=10", "adhesion.bonds.decision_interval=250",
                       "adhesion.bonds.neighbour_interval=3"});
  CHECK(c.adhesion[0].params.integer("decision_interval") == 25);
  CHECK(c.adhesion[0].params.integer("neighbour_interval") == 1);
  CHECK(b.adhesion[0].params.integer("decision_interval") == 1);
  for (const char* n : {"capsule", "substrate"})
    CHECK(spec_of(b, n).params.real("k") ==
          Approx(s * spec_of(a, n).params.real("k")).epsilon(1e-14));
  CHECK(spec_of(b, "capsule").params.real("mass") == spec_of(a, "capsule").params.real("mass"));
  const auto qa = report_map(a, reg), qb = report_map(b, reg);
  for (const char* g : {"shear_rate", "E", "Phi", "k_off", "k_on", "Ca", "Ca(gamma_dot_0)",
                        "Re(s=1)", "duration [s]", "t_start [s]", "gamma_dot [1/s]"})
    CHECK(qb.at(g) == Approx(qa.at(g)).epsilon(1e-12));
  CHECK(qb.at("Re") == Approx(s * qa.at("Re")).epsilon(1e-12));
  CHECK(qb.at("time_compression") == s);
}

TEST_CASE("the effective scene of a study loads to the same scene, also with new controls",
          "[study]") {
  Registry reg;
  register_builtin_modules(reg);
  const Scene a = load_scene_file(kPaper, reg, {"study.time_compression=20"});
  const std::string text = to_yaml(a);
  const Scene b = load_scene_string(text, reg);
  CHECK(b.study->params.real("compression_applied") == 20);
  CHECK(b.study->params.real("time_compression") == 1);
  // Same raw values (the notes are comments; compare without them).
  Scene a2 = a, b2 = b;
  a2.study->notes.clear();
  b2.study->notes.clear();
  CHECK(to_yaml(a2) == to_yaml(b2));
  // The effective scene gives every raw key, so a control on top of it is refused ...
  CHECK_THROWS_AS(load_scene_string(text, reg, {"study.shear_rate=0.3"}), ConfigError);
  // ... unless the raw key is removed; then it is applied with the compression already there.
  const Scene c =
      load_scene_string(text, reg, {"study.shear_rate=0.3", "fluid.top_wall_velocity=null"});
  CHECK(report_map(c, reg).at("shear_rate") == Approx(0.3).epsilon(1e-12));
  CHECK(c.fluid->params.real("top_wall_velocity") == Approx(20 * 0.3 * 1e-4).epsilon(1e-12));
  CHECK(report_map(c, reg).at("E") == Approx(0.073).epsilon(1e-12));
}

TEST_CASE("the same study runs with Morse: Phi sets D, the rates do not apply", "[study]") {
  Registry reg;
  register_builtin_modules(reg);
  const Scene s =
      load_scene_file(kPaper, reg,
                      {"adhesion.bonds.model=morse", "adhesion.bonds.l_eq=null",
                       "adhesion.bonds.r0_kappa_over_kT=null", "adhesion.bonds.u_s_over_kappa=null",
                       "adhesion.bonds.l_s=null"});
  CHECK(s.adhesion[0].model == "morse");
  const auto q = report_map(s, reg);
  CHECK(q.at("Phi") == Approx(0.62).epsilon(1e-12));
  CHECK(q.count("k_off") == 0);
  const double lambda = s.adhesion[0].params.real("lambda");
  CHECK(2 * s.adhesion[0].params.real("D") / (lambda * lambda) ==
        Approx(0.62 * q.at("E_cap") * 3 / 642).epsilon(1e-12));
  bool noted = false;
  for (const auto& n : s.study->notes)
    noted = noted || n.find("does not apply to adhesion model 'morse'") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("regime rule: stationary, rolling, saltation, stopped after moving", "[study]") {
  RegimeRule rule;
  rule.start_step = 1000;
  rule.window = 1000;
  rule.moving_velocity = 1e-4;
  rule.min_displacement = 0.25;
  rule.noise_factor = 0; // the jiggle criterion: the demo block below
  std::vector<double> t;
  for (int i = 0; i <= 20000; i += 100)
    t.push_back(i);
  auto run = [&](auto x_of) { return classify_regime(t, sample(t, x_of), rule); };
  // Jiggle of 0.1 dx: below the displacement threshold, stationary.
  auto r = run([](double s) { return 10 + 0.1 * std::sin(s / 300); });
  CHECK(r.regime == "stationary");
  CHECK(r.moving_windows == 0);
  r = run([](double s) { return s < 1000 ? 0.0 : 1e-3 * (s - 1000); });
  CHECK(r.regime == "rolling");
  CHECK(r.mean_velocity == Approx(1e-3));
  CHECK(r.windows == 19);
  // Immobile until step 8000, then rolling: rolling (the paper's rule includes these).
  r = run([](double s) { return s < 8000 ? 0.0 : 1e-3 * (s - 8000); });
  CHECK(r.regime == "rolling");
  CHECK(r.first_moving_step == 8000);
  // Move, stop for 3 windows, move again to the end: saltation.
  r = run([](double s) {
    if (s < 6000) return 1e-3 * std::max(0.0, s - 1000);
    if (s < 9000) return 5.0;
    return 5.0 + 1e-3 * (s - 9000);
  });
  CHECK(r.regime == "saltation");
  CHECK(r.stops == 1);
  // Moves first, then stops for good: stationary (initial saltation included).
  r = run([](double s) { return 1e-3 * std::clamp(s - 1000, 0.0, 5000.0); });
  CHECK(r.regime == "stationary");
  // The demo's rule at 0.1 gamma_dot_0 and s = 100 (window 450 steps, rows every 50 steps,
  // gamma_dot R = 2.78e-4 dx/dt): a steady creep at 0.37 gamma_dot R, 0.046 dx per window, with
  // a 1e-4 dx jiggle, is rolling; the old 0.05 dx floor alone called it stationary.
  {
    RegimeRule demo;
    demo.start_step = 1500;
    demo.window = 450;
    const double gR = 2.78e-4;
    demo.moving_velocity = 0.2 * gR;
    demo.min_displacement = 0.01;
    demo.noise_factor = 3;
    std::vector<double> td, creep, jiggle;
    for (int i = 0; i <= 20000; i += 50) {
      td.push_back(i);
      const double wobble = std::sin(0.9 * i); // deterministic, fast against the window
      creep.push_back(25 + 0.37 * gR * std::max(0, i - 1500) + 1e-4 * wobble);
      // Bound and vibrating by 0.03 dx: net displacements per window up to 0.06 dx, above
      // the velocity criterion (0.025 dx) and the floor, but not above 3 x the jiggle.
      jiggle.push_back(25 + 0.03 * wobble);
    }
    RegimeResult c = classify_regime(td, creep, demo);
    CHECK(c.regime == "rolling");
    CHECK(c.moving_windows == c.windows);
    RegimeResult j = classify_regime(td, jiggle, demo);
    CHECK(j.regime == "stationary");
    CHECK(j.moving_windows == 0);
    demo.noise_factor = 0; // without the jiggle criterion some vibrating windows "move"
    CHECK(classify_regime(td, jiggle, demo).moving_windows > 0);
    demo.min_displacement = 0.05; // a fixed 0.05 dx floor alone calls the creep stationary
    CHECK(classify_regime(td, creep, demo).regime == "stationary");
  }
  // Too short after the flow start.
  t.resize(15);
  r = run([](double s) { return s; });
  CHECK(r.regime == "undetermined");
}

TEST_CASE("creep and resolution next to the label: a pure creep, a noisy rest, a correlated "
          "rest, a saltation",
          "[study][creep]") {
  const double gR = 1e-3, s = 10; // gamma_dot R [dx/dt], the compression of the raw values
  RegimeRule rule;
  rule.start_step = 1000;
  rule.window = 1000;
  rule.moving_velocity = 0.2 * gR;
  rule.min_displacement = 0.01;
  rule.noise_factor = 3;
  std::vector<double> t;
  for (int i = 0; i <= 200000; i += 100)
    t.push_back(i);
  auto series = [&](auto x_of) { return sample(t, x_of); };
  // Pure creep at 0.01 gamma_dot R: below the rule's velocity, so stationary; the creep is
  // exact and resolved, 1e-5 x 2e6 / s = 2 dx over the paper's run.
  {
    const auto x = series([](double v) { return 5 + 1e-5 * v; });
    const RegimeResult r = classify_regime(t, x, rule);
    REQUIRE(r.regime == "stationary");
    const CreepEstimate c = estimate_creep(t, x, rule, r, gR, s);
    CHECK(c.from_step == 1000);
    CHECK(c.to_step == 200000);
    CHECK(c.velocity == Approx(1e-5).epsilon(1e-9));
    CHECK(c.se < 1e-12);
    CHECK(c.resolved);
    CHECK(c.displacement_2e6 == Approx(2.0).epsilon(1e-9));
    CHECK(c.label.rfind("stationary (creep resolved: v = 1e-05 +- ", 0) == 0);
    CHECK(c.label.find("= 0.01 gamma_dot R, 2 dx over 2e6 steps)") != std::string::npos);
  }
  // Noisy rest: white noise of 0.01 dx. The standard error is that of a least-squares slope,
  // sigma / sqrt(S_tt) (the largest block estimate lies a little above it), and a zero
  // velocity is not resolved.
  std::mt19937_64 gen(7);
  std::normal_distribution<double> normal;
  {
    const double sigma = 0.01;
    const auto x = series([&](double) { return 5 + sigma * normal(gen); });
    const RegimeResult r = classify_regime(t, x, rule);
    REQUIRE(r.regime == "stationary");
    const CreepEstimate c = estimate_creep(t, x, rule, r, gR, s);
    double n = 0, mt = 0, stt = 0;
    for (double v : t)
      if (v >= 1000) n += 1, mt += v;
    mt /= n;
    for (double v : t)
      if (v >= 1000) stt += (v - mt) * (v - mt);
    const double se_white = sigma / std::sqrt(stt);
    CHECK(c.rows == std::size_t(n));
    CHECK(c.se > 0.9 * se_white);
    CHECK(c.se < 1.5 * se_white);
    CHECK(c.resolution == Approx(3 * c.se));
    CHECK_FALSE(c.resolved);
    CHECK(std::abs(c.velocity) < c.resolution);
    CHECK(c.resolution_2e6 == Approx(c.resolution * 2e6 / s));
    CHECK(c.label.rfind("stationary (no creep resolved: |v| < ", 0) == 0);
  }
  // Correlated rest (AR(1), rho = 0.9 per row): the white-noise formula underestimates the
  // slope's error by sqrt((1 + rho)/(1 - rho)) = 4.4; the block estimate finds most of it.
  {
    const double rho = 0.9, sigma = 0.01;
    double e = 0;
    const auto x = series([&](double) {
      e = rho * e + sigma * std::sqrt(1 - rho * rho) * normal(gen);
      return 5 + e;
    });
    const LinearTrend f = fit_trend(t, x, 1000, 200000);
    double naive = 0, n = 0, mt = 0, stt = 0, ss = 0;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= 1000) n += 1, mt += t[i];
    mt /= n;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= 1000) {
        stt += (t[i] - mt) * (t[i] - mt);
        const double r = x[i] - f.mean - f.slope * (t[i] - mt);
        ss += r * r;
      }
    naive = std::sqrt(ss / (n - 2) / stt);
    CHECK(f.block >= 8);
    CHECK(f.se / naive > 3.0);
    CHECK(f.se / naive < 6.5);
    CHECK(std::abs(f.slope) < 3 * f.se);
  }
  // Saltation: moves at gamma_dot R, stops, moves again to the end; the fitted velocity is
  // the mean over the flow (a straight line through moves and stops).
  {
    const auto x = series([&](double v) {
      if (v < 50000) return gR * std::max(0.0, v - 1000);
      if (v < 100000) return gR * 49000;
      return gR * (49000 + v - 100000);
    });
    const RegimeResult r = classify_regime(t, x, rule);
    REQUIRE(r.regime == "saltation");
    const CreepEstimate c = estimate_creep(t, x, rule, r, gR, s);
    CHECK(c.from_step == 1000);
    CHECK(c.velocity == Approx(fit_trend(t, x, 1000, 200000).slope));
    CHECK(c.velocity > 0.5 * gR);
    CHECK(c.velocity < gR);
    CHECK(c.resolved);
    CHECK(c.label.rfind("saltation (v = ", 0) == 0);
  }
  // Moves, then rests with a 0.001 dx jiggle until the end: stationary; the creep is fitted
  // from the end of the last moving window only, and is not resolved.
  {
    const auto x = series(
        [&](double v) { return gR * std::clamp(v - 1000, 0.0, 49000.0) + 1e-3 * normal(gen); });
    const RegimeResult r = classify_regime(t, x, rule);
    REQUIRE(r.regime == "stationary");
    REQUIRE(r.moving_windows > 0);
    const CreepEstimate c = estimate_creep(t, x, rule, r, gR, s);
    CHECK(c.from_step == double(r.last_moving_end));
    CHECK(c.from_step == 50000);
    CHECK_FALSE(c.resolved);
    CHECK(c.resolution < 1e-3 * gR);
  }
}

TEST_CASE("slip ratio: mean omega_y r_mean over mean vcom_x in a window", "[study][creep]") {
  std::vector<double> t, w, r, v;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(i * 10.0);
    r.push_back(12.5);
    // Sliding before step 500, rolling at half the no-slip rotation after.
    v.push_back(2e-3);
    w.push_back(i < 50 ? 0.0 : 0.5 * 2e-3 / 12.5);
  }
  CHECK(slip_ratio(t, w, r, v, 500, 1000) == Approx(0.5).epsilon(1e-12));
  CHECK(slip_ratio(t, w, r, v, 0, 490) == 0.0);
  CHECK(slip_ratio(t, w, r, v, 0, 1000) == Approx(0.5 * 51 / 101).epsilon(1e-12));
  std::fill(v.begin(), v.end(), 0.0);
  CHECK(std::isnan(slip_ratio(t, w, r, v, 0, 1000)));
  CHECK(std::isnan(slip_ratio(t, w, r, v, 2000, 3000)));
}

TEST_CASE("contact convergence on synthetic series: an exponential approach, noise, a window "
          "not yet full",
          "[study][prepare]") {
  // Rows every 1000 steps at s = 10 (1e5 steps at s = 1 are 1e4 raw steps); window 2e4.
  const double per_1e5 = 1e4, window = 2e4, tol = 0.01;
  const std::vector<ContactCriterion> crit = {{"glue.bonds", 0}, {"capsule.com_z", 7.5}};
  std::vector<double> t;
  for (int i = 0; i <= 200; ++i)
    t.push_back(1000.0 * i);
  // Bonds approach 2000 and the height above the floor 9.5 - 7.5 = 2 dx, as exp(-t/tau)
  // with tau = 2e4 raw steps. The bonds' relative change per 1e5 steps is
  // (1000/tau) e^{-t/tau} 1e4 / (2000 - 1000 e^{-t/tau}) ~ 0.25 e^{-t/tau}: below 1 % after
  // t = tau ln 25 = 6.4e4; the height's (1/tau) e^{-t/tau} 1e4 / 2 = 0.25 e^{-t/tau} too.
  const double tau = 2e4;
  std::vector<double> bonds, z;
  for (double v : t) {
    bonds.push_back(2000 - 1000 * std::exp(-v / tau));
    z.push_back(9.5 + std::exp(-v / tau));
  }
  auto upto = [&](std::size_t rows) {
    std::vector<double> tt(t.begin(), t.begin() + long(rows));
    std::vector<std::vector<double>> ss = {
        std::vector<double>(bonds.begin(), bonds.begin() + long(rows)),
        std::vector<double>(z.begin(), z.begin() + long(rows))};
    return check_contact(tt, ss, crit, window, tol, per_1e5);
  };
  // Not a whole window of rows yet.
  ContactConvergence c = upto(10);
  CHECK_FALSE(c.converged);
  CHECK_THAT(c.reason, Catch::Contains("less than the window"));
  // At 4e4 the rate is 0.25 e^{-2}: 3.4 % and 1.7 %: neither holds, and the reason says so.
  c = upto(41);
  CHECK_FALSE(c.converged);
  REQUIRE(c.checks.size() == 2);
  CHECK_FALSE(c.checks[0].held);
  CHECK_FALSE(c.checks[1].held);
  CHECK(c.checks[1].mean == Approx(2 + std::exp(-1.5)).epsilon(0.01)); // above the floor
  CHECK_THAT(c.reason, Catch::StartsWith("not converged") && Catch::Contains("glue.bonds") &&
                           Catch::Contains("capsule.com_z"));
  // The first row at which it holds lies shortly after 6.4e4 (the fit is centred a half
  // window back, where the rate is higher: e^{1/2} later, t ~ 7.4e4).
  std::size_t first = 0;
  for (std::size_t rows = 21; rows <= t.size() && !first; ++rows)
    if (upto(rows).converged) first = rows - 1;
  CHECK(t[first] > 6.4e4);
  CHECK(t[first] < 8.5e4);
  c = upto(first + 1);
  CHECK(c.checks[0].held);
  CHECK(c.checks[1].held);
  CHECK(c.checks[0].relative <= tol);
  CHECK_THAT(c.reason, Catch::StartsWith("every criterion held"));
  CHECK(c.step == t[first]);
  // A flat series with noise: the standard errors count, so a short window cannot prove a
  // change below 1 % of a noisy count, a long one can.
  std::mt19937_64 gen(3);
  std::normal_distribution<double> normal;
  std::vector<double> flat, height;
  for (std::size_t i = 0; i < t.size(); ++i) {
    flat.push_back(2000 + 40 * normal(gen)); // 2 % noise
    height.push_back(9.5);
  }
  const std::vector<std::vector<double>> noisy = {flat, height};
  CHECK_FALSE(check_contact(t, noisy, crit, 5e3, tol, per_1e5).converged);
  CHECK(check_contact(t, noisy, crit, 1.5e5, tol, per_1e5).converged);
  // A criterion at exactly zero (no indentation of a rigid floor) holds when it does not
  // change, and fails when it does.
  const std::vector<ContactCriterion> zero = {{"substrate.uz_min", 0}};
  CHECK(
      check_contact(t, {std::vector<double>(t.size(), 0.0)}, zero, window, tol, per_1e5).converged);
  std::vector<double> tilt; // mean 0 over the last window, but changing
  for (double v : t)
    tilt.push_back((v - 1.9e5) * 1e-4);
  CHECK_FALSE(check_contact(t, {tilt}, zero, window, tol, per_1e5).converged);
}

TEST_CASE("contact criteria: the defaults read the observables by name, unknown names are "
          "refused",
          "[study][prepare]") {
  Registry reg;
  register_builtin_modules(reg);
  const Scene s = load_scene_file(kPaper, reg, {"study.prepare=true"});
  CHECK(s.fluid->params.real("top_wall_velocity") == 0.0); // the fluid at rest
  const std::vector<std::string> have = {"step", "bonds.bonds", "capsule.com_z", "substrate.uz_min",
                                         "capsule.com_x"};
  auto c = contact_criteria(s, reg, have);
  REQUIRE(c.size() == 3);
  CHECK(c[0].name == "bonds.bonds");
  CHECK(c[1].name == "capsule.com_z");
  CHECK(c[1].reference == 7.5); // the substrate's top
  CHECK(c[2].name == "substrate.uz_min");
  // The contact radius joins them where the adhesion reports it.
  auto with_radius = have;
  with_radius.push_back("bonds.contact_radius_rms");
  CHECK(contact_criteria(s, reg, with_radius)[1].name == "bonds.contact_radius_rms");
  const Scene t = load_scene_file(
      kPaper, reg, {"study.prepare=true", "study.prepare_observables=capsule.com_x, bonds.bonds"});
  c = contact_criteria(t, reg, have);
  REQUIRE(c.size() == 2);
  CHECK(c[0].name == "capsule.com_x");
  CHECK(c[0].reference == 0);
  const Scene u =
      load_scene_file(kPaper, reg, {"study.prepare=true", "study.prepare_observables=bonds.nope"});
  CHECK_THROWS_WITH(contact_criteria(u, reg, have), Catch::Contains("study.prepare_observables") &&
                                                        Catch::Contains("bonds.nope") &&
                                                        Catch::Contains("capsule.com_z"));
}

TEST_CASE("the shipped sweep files of the paper's study load, and every point's scene with them",
          "[study][sweep]") {
  Registry reg;
  register_builtin_modules(reg);
  const std::string dir = std::string(CAPSIM_SOURCE_DIR) + "/examples/paper/";
  const std::map<std::string, std::size_t> runs = {{"demo_sweep.yaml", 3},
                                                   {"demo_fig3.yaml", 3},
                                                   {"demo_fig5.yaml", 4},
                                                   {"demo_fig5_replicas.yaml", 24},
                                                   {"demo_fig6.yaml", 16},
                                                   {"demo_fig7.yaml", 5},
                                                   {"demo_fig9.yaml", 12},
                                                   {"mechanism_fig3.yaml", 63},
                                                   {"mechanism_fig7.yaml", 63},
                                                   {"mechanism_onset.yaml", 21},
                                                   {"mechanism_arrest.yaml", 7},
                                                   {"force_velocity.yaml", 12},
                                                   {"force_velocity_no_fluid.yaml", 12}};
  for (const auto& [file, n] : runs) {
    INFO(file);
    const io::Sweep sw = io::load_sweep_file(dir + file, reg);
    CHECK(sw.runs.size() == n);
    CHECK(sw.scene ==
          dir + (file == "force_velocity_no_fluid.yaml" ? "probe_no_fluid.yaml" : "demo.yaml"));
  }
}
