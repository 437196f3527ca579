// The study section: controls -> raw values, time compression, reports, regime rule.
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/core/scene.hpp>
#include <capsim/core/study.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace capsim {

const Schema& study_schema() {
  static const Schema s = [] {
    const double inf = std::numeric_limits<double>::infinity();
    Schema x;
    x.text("capsule", "capsule", "body whose Young's modulus E_cap is the reference");
    x.text("substrate", "substrate",
           "body whose top is the channel floor (H = top wall - its top); '' : the bottom wall");
    x.text("adhesion", "", "adhesion instance the controls Phi, k_off, k_on set ('' : the first)");
    x.real("gamma_dot_0", 1.0e-4 / 45.0, 0, inf, "1/dt",
           "reference shear rate gamma_dot_0 (paper: V_w = 1e-4 dx/dt over H = 45 dx)", true);
    const auto control = [&x](const char* key, double min, bool min_excl, const char* unit,
                              const char* doc) {
      ParamSpec p;
      p.key = key;
      p.type = ParamType::Real;
      p.min = min;
      p.max = 1e12;
      p.min_exclusive = min_excl;
      p.unit = unit;
      p.doc = doc;
      p.optional = true;
      x.add(p);
    };
    control("shear_rate", 0, false, "gamma_dot_0",
            "control: gamma_dot/gamma_dot_0; sets the fluid's wall velocity V_w = gamma_dot H");
    control("Ca", 0, true, "1",
            "control: capillary number at gamma_dot_0, rho nu gamma_dot_0 R/(E_cap h); sets the "
            "capsule's spring constant");
    control("E", 0, true, "1", "control: E_sub/E_cap; sets the substrate's spring constant");
    control("Phi", 0, true, "1",
            "control: kappa N/(E_cap h); sets the adhesion's bond stiffness (Bell kappa, Morse D)");
    control("k_off", 0, false, "gamma_dot_0", "control: k_off/gamma_dot_0; sets adhesion k_off");
    control("k_on", 0, false, "1/dt", "control: on-rate; sets adhesion k_on");
    x.real("time_compression", 1.0, 0, 1e6, "1",
           "s: multiplies every rate, velocity, stiffness and energy by s and divides every step "
           "count by s (dimensionless groups fixed, Re x s)",
           true);
    x.real("compression_applied", 1.0, 0, 1e12, "1",
           "compression already contained in the raw values (the effective scene records it "
           "here; it is not applied again)",
           true);
    x.integer("profile_step", 0, 0, 1'000'000'000'000, "dt",
              "step at which v_fluid(z) and v_caps(z) are written to profiles.csv (0: never)");
    x.real("profile_x", 0.0, -1e9, 1e9, "dx", "x of the fluid column averaged over y for v_fluid");
    x.integer("regime_window", 45000, 1, 1'000'000'000'000, "dt",
              "window of the regime rule (default 0.1/gamma_dot_0)");
    x.real("regime_velocity", 0.2, 0, 1e3, "gamma_dot R",
           "a window moves if its mean velocity exceeds this fraction of gamma_dot R ...");
    x.real("regime_displacement", 0.01, 0, 1e6, "dx",
           "... and it moves farther than this (an absolute floor) ...");
    x.real("regime_noise", 3.0, 0, 1e6, "1",
           "... and farther than this many RMS residuals of x about its linear trend within "
           "the window (the jiggle of a bound capsule)");
    x.boolean("prepare", false,
              "contact preparation: the fluid at rest (top wall velocity 0); the run ends when "
              "the contact has converged (prepare_*), with a checkpoint that study runs start "
              "from (capsim run SCENE --from DIR)");
    x.integer("prepare_window", 100000, 3, 1'000'000'000'000, "dt",
              "window over which each contact observable's trend is fitted");
    x.real("prepare_tolerance", 0.01, 0, 1e6, "1/(1e5 dt)",
           "converged when every contact observable changes by less than this fraction of its "
           "value per 1e5 steps (fitted slope + 2 standard errors, at s = 1)");
    x.text("prepare_observables", "",
           "comma-separated timeseries columns the criterion watches ('' : <adhesion>.bonds, "
           "<adhesion>.contact_radius_rms if reported, <capsule>.com_z above the floor, "
           "<substrate>.uz_min)");
    x.time_scaling("profile_step", -1)
        .time_scaling("regime_window", -1)
        .time_scaling("prepare_window", -1);
    return x;
  }();
  return s;
}

const std::vector<std::string>& study_controls() {
  static const std::vector<std::string> c = {"shear_rate", "Ca", "E", "Phi", "k_off", "k_on"};
  return c;
}

namespace {

struct Located {
  const ModuleSpec* spec = nullptr;
  const Schema* schema = nullptr;
  Properties props;
  const std::map<std::string, std::string>* roles = nullptr;
};

template <class Info>
Located locate(const ModuleSpec& m, const Info& info, const std::string& need) {
  Located l;
  l.spec = &m;
  l.schema = &info.schema;
  l.roles = &info.roles;
  if (info.properties)
    l.props = info.properties(m.params);
  else if (!need.empty())
    throw ConfigError(m.key_path + ".model", "'" + m.model + "'",
                      "a model that reports its properties", "",
                      "the study needs " + need + " of this module, which it does not report");
  return l;
}

double prop(const Located& l, const std::string& name, const std::string& control) {
  auto it = l.props.find(name);
  if (it == l.props.end())
    throw ConfigError(control, "", "a " + l.spec->model + " that reports '" + name + "'", "",
                      "module " + l.spec->key_path + " (" + l.spec->model + ") does not report " +
                          name);
  return it->second;
}

struct Bodies {
  Located capsule, substrate, fluid, adhesion;
  bool has_substrate = false, has_adhesion = false;
};

Bodies find_modules(const Scene& scene, const Registry& reg) {
  Bodies b;
  const ParamSet& st = scene.study->params;
  if (!scene.fluid)
    throw ConfigError("study", "", "a scene with a fluid", "", "study needs a fluid");
  b.fluid = locate(*scene.fluid, reg.fluid(scene.fluid->model), "the channel walls");
  // The study's capsule has to feel the flow: without a coupling it never moves.
  if (!scene.coupling)
    throw ConfigError("coupling", "(none)",
                      "a coupling section, e.g. coupling: {model: bounce_back}", "",
                      "a study needs a coupling: without one the flow never reaches the capsule");
  const std::string cap = st.text("capsule"), sub = st.text("substrate"), adh = st.text("adhesion");
  const ModuleSpec* capsule = nullptr;
  for (const auto& m : scene.bodies) {
    if (m.name == cap) capsule = &m;
    if (!sub.empty() && m.name == sub) {
      b.substrate = locate(m, reg.body(m.model), "the substrate top and modulus");
      b.has_substrate = true;
    }
  }
  if (!capsule) {
    std::string list;
    for (const auto& m : scene.bodies)
      list += (list.empty() ? "" : ", ") + m.name;
    throw ConfigError("study.capsule", "'" + cap + "'",
                      list.empty() ? "(no bodies in scene)" : "one of: " + list, "",
                      "unknown body");
  }
  b.capsule = locate(*capsule, reg.body(capsule->model), "the capsule radius and modulus");
  if (!sub.empty() && !b.has_substrate)
    throw ConfigError("study.substrate", "'" + sub + "'", "a body of the scene or ''", "",
                      "unknown body");
  for (const auto& a : scene.adhesion)
    if (adh.empty() ? !b.has_adhesion : a.name == adh) {
      b.adhesion = locate(a, reg.adhesion(a.model), "");
      b.has_adhesion = true;
    }
  if (!adh.empty() && !b.has_adhesion)
    throw ConfigError("study.adhesion", "'" + adh + "'", "an adhesion instance of the scene", "",
                      "unknown adhesion");
  return b;
}

double channel_floor(const Bodies& b) {
  return b.has_substrate ? prop(b.substrate, "top", "study")
                         : prop(b.fluid, "wall_bottom_z", "study");
}
double channel_height(const Bodies& b) {
  return prop(b.fluid, "wall_top_z", "study") - channel_floor(b);
}

/// Sets the key that plays `role` in module l so that its property `role` equals `target`.
/// Returns the key path set.
std::string set_role(Located& l, const std::string& role, double target, const std::string& control,
                     const std::vector<std::string>& given) {
  auto r = l.roles->find(role);
  if (r == l.roles->end())
    throw ConfigError(control, "", "a model with a '" + role + "' parameter", "",
                      l.spec->key_path + " (" + l.spec->model + ") has no parameter for " + role);
  const std::string& key = r->second;
  const std::string path = l.spec->key_path + "." + key;
  if (std::find(given.begin(), given.end(), path) != given.end())
    throw ConfigError(path, "", "either " + path + " or " + control + ", not both", "",
                      "given twice: " + control + " sets this key");
  const ParamSpec* spec = l.schema->find(key);
  CAPSIM_CHECK(spec, "role key not in schema: " + key);
  double value = target;
  if (auto p = l.props.find(role); p != l.props.end() && p->second != l.spec->params.real(key)) {
    const double now = l.spec->params.real(key);
    if (!(p->second > 0) || !(now > 0))
      throw ConfigError(path, fmt::format("{}", now), "> 0", spec->unit,
                        "cannot scale a zero " + role + " to the value " + control + " asks");
    value = now * target / p->second;
  }
  // The scene being resolved is ours to change (apply_study got it non-const).
  const_cast<ModuleSpec*>(l.spec)->params.set(*spec, value, l.spec->key_path);
  l.props[role] = target;
  return path;
}

void scale_params(ParamSet& p, const Schema& schema, double s, const std::string& path) {
  if (s == 1.0) return;
  for (const auto& spec : schema.specs()) {
    if (spec.time_scaling == 0 || !p.has(spec.key)) continue;
    const double f = std::pow(s, spec.time_scaling);
    const ParamValue& v = p.values().at(spec.key);
    ParamValue out = v;
    if (const auto* d = std::get_if<double>(&v)) {
      out = *d * f;
    } else if (const auto* i = std::get_if<std::int64_t>(&v)) {
      std::int64_t n = std::llround(double(*i) * f);
      if (*i > 0 && n < 1) n = 1;
      out = n;
    } else if (const auto* v3 = std::get_if<Vec3>(&v)) {
      out = Vec3{(*v3)[0] * f, (*v3)[1] * f, (*v3)[2] * f};
    }
    p.set(spec, out, path);
  }
}

} // namespace

namespace detail {

void apply_study(Scene& scene, RawSections raw, const std::vector<std::string>& given,
                 const Registry& reg) {
  if (!scene.study) return;
  ParamSet& st = scene.study->params;
  auto& notes = scene.study->notes;
  const double applied = st.real("compression_applied");
  const double gamma0 = st.real("gamma_dot_0");
  std::vector<std::pair<Located*, std::string>> set_by_control;
  Bodies b = find_modules(scene, reg); // also checks the names the study gives
  // Controls, at s = 1 (the compression already in the raw values is put on afterwards).
  // Ca first: it sets E_cap, which E and Phi refer to.
  if (st.has("Ca")) {
    const double nu = prop(b.fluid, "viscosity", "study.Ca");
    const double rho = prop(b.fluid, "density", "study.Ca");
    const double target = rho * nu * gamma0 * prop(b.capsule, "radius", "study.Ca") /
                          (st.real("Ca") * prop(b.capsule, "thickness", "study.Ca"));
    const std::string k = set_role(b.capsule, "youngs_modulus", target, "study.Ca", given);
    notes.push_back(
        fmt::format("study.Ca = {} sets {} = {:.6g}", st.real("Ca"), k,
                    b.capsule.spec->params.real(b.capsule.roles->at("youngs_modulus"))));
    set_by_control.push_back({&b.capsule, "youngs_modulus"});
  }
  if (st.has("E")) {
    if (!b.has_substrate)
      throw ConfigError("study.E", "", "a study with a substrate", "", "E needs a substrate");
    const double target = st.real("E") * prop(b.capsule, "youngs_modulus", "study.E") / applied;
    const std::string k = set_role(b.substrate, "youngs_modulus", target, "study.E", given);
    notes.push_back(
        fmt::format("study.E = {} sets {} = {:.6g}", st.real("E"), k,
                    b.substrate.spec->params.real(b.substrate.roles->at("youngs_modulus"))));
    set_by_control.push_back({&b.substrate, "youngs_modulus"});
  }
  const auto need_adhesion = [&](const char* c) {
    if (!b.has_adhesion)
      throw ConfigError(std::string("study.") + c, "", "a scene with adhesion", "",
                        std::string(c) + " needs an adhesion model");
  };
  if (st.has("Phi")) {
    need_adhesion("Phi");
    const double e_cap = prop(b.capsule, "youngs_modulus", "study.Phi") / applied;
    const double target = st.real("Phi") * e_cap * prop(b.capsule, "thickness", "study.Phi") /
                          prop(b.capsule, "surface_nodes", "study.Phi");
    const std::string k = set_role(b.adhesion, "bond_stiffness", target, "study.Phi", given);
    notes.push_back(
        fmt::format("study.Phi = {} sets {} = {:.6g}", st.real("Phi"), k,
                    b.adhesion.spec->params.real(b.adhesion.roles->at("bond_stiffness"))));
    set_by_control.push_back({&b.adhesion, "bond_stiffness"});
  }
  for (const char* c : {"k_off", "k_on"}) {
    if (!st.has(c)) continue;
    need_adhesion(c);
    if (!b.adhesion.roles->count(c)) {
      notes.push_back(fmt::format("study.{} does not apply to adhesion model '{}' (no {}): "
                                  "ignored",
                                  c, b.adhesion.spec->model, c));
      continue;
    }
    const double target = std::string(c) == "k_off" ? st.real(c) * gamma0 : st.real(c);
    const std::string k = set_role(b.adhesion, c, target, std::string("study.") + c, given);
    notes.push_back(fmt::format("study.{} = {} sets {} = {:.6g}", c, st.real(c), k,
                                b.adhesion.spec->params.real(b.adhesion.roles->at(c))));
    set_by_control.push_back({&b.adhesion, c});
  }
  if (st.has("shear_rate")) {
    const double H = channel_height(b);
    const double target = st.real("shear_rate") * gamma0 * H;
    const std::string k = set_role(b.fluid, "wall_velocity", target, "study.shear_rate", given);
    notes.push_back(fmt::format("study.shear_rate = {} sets {} = {:.6g} (H = {} dx, at s = 1)",
                                st.real("shear_rate"), k, target, H));
    set_by_control.push_back({&b.fluid, "wall_velocity"});
  }
  if (st.boolean("prepare")) {
    // The paper's preparation (sec. 2.3): the capsule settles in a quiescent fluid.
    if (auto r = b.fluid.roles->find("wall_velocity"); r != b.fluid.roles->end()) {
      const ParamSpec* spec = b.fluid.schema->find(r->second);
      CAPSIM_CHECK(spec, "role key not in schema: " + r->second);
      const_cast<ModuleSpec*>(b.fluid.spec)->params.set(*spec, 0.0, b.fluid.spec->key_path);
      b.fluid.props["wall_velocity"] = 0.0;
      notes.push_back(fmt::format("study.prepare: the fluid at rest ({}.{} = 0)",
                                  b.fluid.spec->key_path, r->second));
    }
  }
  // Keys a control set are at s = 1; the rest of the raw values already hold `applied`.
  if (applied != 1.0)
    for (auto& [l, role] : set_by_control) {
      const std::string& key = l->roles->at(role);
      const ParamSpec* spec = l->schema->find(key);
      const_cast<ModuleSpec*>(l->spec)->params.set(
          *spec, l->spec->params.real(key) * std::pow(applied, spec->time_scaling),
          l->spec->key_path);
    }
  // Time compression of everything.
  const double s = st.real("time_compression");
  if (s != 1.0) {
    scale_params(*raw.run, RunConfig::schema(), s, "run");
    scale_params(*raw.output, OutputConfig::schema(), s, "output");
    if (scene.fluid)
      scale_params(scene.fluid->params, reg.fluid(scene.fluid->model).schema, s, "fluid");
    for (auto& m : scene.bodies)
      scale_params(m.params, reg.body(m.model).schema, s, m.key_path);
    if (scene.coupling)
      scale_params(scene.coupling->params, reg.coupling(scene.coupling->model).schema, s,
                   "coupling");
    for (auto& m : scene.adhesion)
      scale_params(m.params, reg.adhesion(m.model).schema, s, m.key_path);
    scale_params(st, study_schema(), s, "study");
    notes.push_back(
        fmt::format("study.time_compression = {}: rates x {}, step counts / {}", s, s, s));
  }
  const Schema& ss = study_schema();
  st.set(*ss.find("compression_applied"), applied * s, "study");
  st.set(*ss.find("time_compression"), 1.0, "study");
}

} // namespace detail

namespace {
StudyGeometry geometry_of(const Scene& scene, const Bodies& b) {
  StudyGeometry g;
  g.radius = prop(b.capsule, "radius", "study.capsule");
  g.channel = channel_height(b);
  g.floor = channel_floor(b);
  g.wall_velocity = prop(b.fluid, "wall_velocity", "study");
  g.shear_rate = g.wall_velocity / g.channel;
  g.wall_start_step = std::int64_t(prop(b.fluid, "wall_start_step", "study"));
  g.compression = scene.study->params.real("compression_applied");
  return g;
}
} // namespace

StudyGeometry study_geometry(const Scene& scene, const Registry& reg) {
  CAPSIM_CHECK(scene.study.has_value(), "study_geometry: scene has no study section");
  return geometry_of(scene, find_modules(scene, reg));
}

std::vector<StudyQuantity> study_report(const Scene& scene, const Registry& reg) {
  CAPSIM_CHECK(scene.study.has_value(), "study_report: scene has no study section");
  const Bodies b = find_modules(scene, reg);
  const ParamSet& st = scene.study->params;
  const StudyGeometry g = geometry_of(scene, b); // the same modules: no second shell probe
  const double s = g.compression, gamma0 = st.real("gamma_dot_0");
  const Units u = scene.make_units();
  std::vector<StudyQuantity> q;
  // Values computed back from the raw ones carry round-off (0.1 * s / s = 0.10000000000000002):
  // 12 significant digits give back the number as the user wrote it.
  auto add = [&q](std::string n, double v, std::string unit, std::string m) {
    if (std::isfinite(v) && v != 0) v = std::stod(fmt::format("{:.12g}", v));
    q.push_back({std::move(n), v, std::move(unit), std::move(m)});
  };
  const double nu = prop(b.fluid, "viscosity", "study"), rho = prop(b.fluid, "density", "study");
  const double e_cap = prop(b.capsule, "youngs_modulus", "study.capsule");
  const double h = prop(b.capsule, "thickness", "study.capsule");
  const double n_surf = prop(b.capsule, "surface_nodes", "study.capsule");
  add("time_compression", s, "1", "s in the raw values: rates x s, step counts / s");
  add("gamma_dot_0", gamma0, "1/dt", "reference shear rate (study.gamma_dot_0), at s = 1");
  add("shear_rate", g.shear_rate / (s * gamma0), "gamma_dot_0",
      fmt::format("gamma_dot/gamma_dot_0 at s = 1; gamma_dot = V_w/H, gamma_dot_0 = {:.6g}/dt",
                  gamma0));
  add("gamma_dot", g.shear_rate, "1/dt", "raw shear rate V_w/H (x s)");
  add("V_w", g.wall_velocity, "dx/dt", "raw top-wall velocity (x s)");
  add("H", g.channel, "dx", "channel height: top wall - substrate top (or bottom wall)");
  add("R", g.radius, "dx", "capsule outer radius");
  add("E_cap", e_cap, "m/(dx dt^2)", "capsule modulus 5 k/(2 l_cap) (raw, x s)");
  if (b.has_substrate) {
    const double e_sub = prop(b.substrate, "youngs_modulus", "study.substrate");
    add("E", e_sub / e_cap, "1", "E_sub/E_cap, E_sub = 5 k_sub/(2 a)");
  }
  if (b.has_adhesion) {
    if (auto it = b.adhesion.props.find("bond_stiffness"); it != b.adhesion.props.end())
      add("Phi", it->second * n_surf / (e_cap * h), "1",
          fmt::format("kappa N/(E_cap h), N = {} nodes per layer, h = {} dx", n_surf, h));
    if (auto it = b.adhesion.props.find("k_off"); it != b.adhesion.props.end()) {
      add("k_off", it->second / (s * gamma0), "gamma_dot_0", "k_off/gamma_dot_0 at s = 1");
      add("k_off [1/s]", u.rate_per_s(it->second), "1/s", "off-rate, physical at s = 1");
    }
    if (auto it = b.adhesion.props.find("k_on"); it != b.adhesion.props.end()) {
      add("k_on", it->second / s, "1/dt", "on-rate at s = 1");
      add("k_on/gamma_dot_0", it->second / (s * gamma0), "1", "");
    }
  }
  add("Ca(gamma_dot_0)", rho * nu * gamma0 * g.radius / (e_cap / s * h), "1",
      "capillary number at the reference shear rate (the Ca control)");
  add("Ca", rho * nu * g.shear_rate * g.radius / (e_cap * h), "1",
      "rho nu gamma_dot R/(E_cap h): viscous over elastic stress, V_cap = gamma_dot R "
      "(independent of s)");
  add("Re", g.radius * g.wall_velocity / nu, "1", "R V_w/nu (paper's definition; x s)");
  add("Re(s=1)", g.radius * g.wall_velocity / (nu * s), "1", "R V_w/nu without compression");
  add("dx [um]", u.dx() * 1e6, "um", "lattice spacing");
  add("dt [s]", u.dt(), "s", "time step at s = 1 (dt = nu_lattice dx^2/nu); a raw step is s dt");
  add("gamma_dot [1/s]", u.rate_per_s(g.shear_rate), "1/s", "shear rate, physical at s = 1");
  add("R [um]", u.length_m(g.radius) * 1e6, "um", "capsule radius, physical");
  add("E_cap [Pa]", u.pressure_Pa(e_cap), "Pa", "capsule modulus, physical at s = 1 (per dx)");
  add("t_start [s]", u.time_s(double(g.wall_start_step)), "s", "flow start, physical at s = 1");
  add("duration [s]", u.time_s(double(scene.run.steps)), "s", "run length, physical at s = 1");
  add("duration [1/gamma_dot_0]", double(scene.run.steps) * s * gamma0, "1/gamma_dot_0",
      "run length in units of the reference shear time");
  return q;
}

namespace {
// RMS residual of the rows with a <= step <= b about their least-squares line; 0 with fewer
// than 3 rows (a line through 2 points has no residual to measure).
double window_jiggle(const std::vector<double>& steps, const std::vector<double>& x, double a,
                     double b) {
  const LinearTrend f = fit_trend(steps, x, a, b);
  return f.rows < 3 ? 0.0 : f.rms;
}
} // namespace

RegimeResult classify_regime(const std::vector<double>& steps, const std::vector<double>& x,
                             const RegimeRule& rule) {
  RegimeResult r;
  CAPSIM_CHECK(steps.size() == x.size(), "classify_regime: steps and x differ in length");
  if (steps.size() < 2) {
    r.regime = "undetermined";
    r.reason = "fewer than two rows";
    return r;
  }
  // x at a step, linearly interpolated between rows.
  auto x_at = [&](double t) {
    auto it = std::lower_bound(steps.begin(), steps.end(), t);
    if (it == steps.begin()) return x.front();
    if (it == steps.end()) return x.back();
    const std::size_t i = std::size_t(it - steps.begin());
    const double f = (t - steps[i - 1]) / (steps[i] - steps[i - 1]);
    return x[i - 1] + f * (x[i] - x[i - 1]);
  };
  const double t0 = steps.front(), t1 = steps.back();
  const double q = t0 + 0.25 * (t1 - t0);
  r.mean_velocity = t1 > q ? (x.back() - x_at(q)) / (t1 - q) : 0.0;
  const double start = std::max(double(rule.start_step), t0);
  const double w = double(rule.window);
  r.windows = int(std::floor((t1 - start) / w));
  r.start = start;
  if (r.windows < 2) {
    r.regime = "undetermined";
    r.reason = fmt::format("the flow is on for {} steps, shorter than two windows of {}",
                           std::max(0.0, t1 - start), rule.window);
    return r;
  }
  std::vector<char> moving(std::size_t(r.windows));
  for (int k = 0; k < r.windows; ++k) {
    const double a = start + k * w, bnd = a + w;
    const double d = x_at(bnd) - x_at(a);
    moving[std::size_t(k)] = d / w > rule.moving_velocity && d > rule.min_displacement &&
                             d > rule.noise_factor * window_jiggle(steps, x, a, bnd);
    r.moving_windows += moving[std::size_t(k)];
    if (k > 0 && moving[std::size_t(k - 1)] && !moving[std::size_t(k)]) ++r.stops;
  }
  r.start = start;
  int first = -1;
  for (int k = 0; k < r.windows && first < 0; ++k)
    if (moving[std::size_t(k)]) first = k;
  for (int k = r.windows - 1; k >= 0 && r.last_moving_end < 0; --k)
    if (moving[std::size_t(k)]) r.last_moving_end = std::int64_t(start + (k + 1) * w);
  if (first >= 0) r.first_moving_step = std::int64_t(start + first * w);
  const bool ends_moving = moving.back();
  if (!ends_moving) {
    r.regime = "stationary";
    r.reason = r.moving_windows == 0
                   ? fmt::format("no window of {} moved", r.windows)
                   : fmt::format("stopped by the end ({} of {} windows moved before)",
                                 r.moving_windows, r.windows);
  } else if (r.stops == 0) {
    r.regime = "rolling";
    r.reason =
        fmt::format("moved in every window from window {} of {} to the end", first + 1, r.windows);
  } else {
    r.regime = "saltation";
    r.reason = fmt::format("{} stops, {} of {} windows moving, moving at the end", r.stops,
                           r.moving_windows, r.windows);
  }
  return r;
}

LinearTrend fit_trend(const std::vector<double>& steps, const std::vector<double>& y, double a,
                      double b) {
  CAPSIM_CHECK(steps.size() == y.size(), "fit_trend: steps and y differ in length");
  LinearTrend f;
  const auto lo = std::size_t(std::lower_bound(steps.begin(), steps.end(), a) - steps.begin());
  const auto hi = std::size_t(std::upper_bound(steps.begin(), steps.end(), b) - steps.begin());
  f.rows = hi > lo ? hi - lo : 0;
  if (f.rows == 0) {
    f.se = std::numeric_limits<double>::quiet_NaN();
    return f;
  }
  const double n = double(f.rows);
  double mt = 0, my = 0;
  for (std::size_t i = lo; i < hi; ++i) {
    mt += steps[i];
    my += y[i];
  }
  mt /= n;
  my /= n;
  f.mean = my;
  double stt = 0, sty = 0;
  for (std::size_t i = lo; i < hi; ++i) {
    stt += (steps[i] - mt) * (steps[i] - mt);
    sty += (steps[i] - mt) * (y[i] - my);
  }
  f.slope = stt > 0 ? sty / stt : 0.0;
  double ss = 0;
  for (std::size_t i = lo; i < hi; ++i) {
    const double e = y[i] - my - f.slope * (steps[i] - mt);
    ss += e * e;
  }
  f.rms = std::sqrt(ss / n);
  if (f.rows < 3 || !(stt > 0)) {
    f.se = std::numeric_limits<double>::quiet_NaN();
    return f;
  }
  // slope - true slope = sum_i c_i e_i: the variance of that sum from blocks of m rows, which
  // are nearly independent once m is longer than the noise's correlation (in rows).
  f.se = 0;
  for (std::size_t m = 1;; m *= 2) {
    const std::size_t nb = f.rows / m;
    if (nb < 3 || (m > 1 && nb < kTrendMinBlocks)) break;
    double var = 0, block = 0;
    std::size_t in_block = 0, blocks_done = 0;
    for (std::size_t i = lo; i < hi; ++i) {
      const double e = y[i] - my - f.slope * (steps[i] - mt);
      block += (steps[i] - mt) / stt * e;
      // The rows left over after nb full blocks go into the last one.
      if (++in_block == m && blocks_done + 1 < nb) {
        var += block * block;
        block = 0;
        in_block = 0;
        ++blocks_done;
      }
    }
    var += block * block;
    const double se = std::sqrt(var * double(nb) / double(nb - 2));
    if (f.block == 0 || se > f.se) {
      f.se = se;
      f.block = m;
    }
  }
  return f;
}

CreepEstimate estimate_creep(const std::vector<double>& steps, const std::vector<double>& x,
                             const RegimeRule& rule, const RegimeResult& regime, double gamma_R,
                             double compression) {
  CreepEstimate c;
  if (steps.empty()) {
    c.se = c.resolution = std::numeric_limits<double>::quiet_NaN();
    c.label = regime.regime;
    return c;
  }
  const double start = std::max(double(rule.start_step), steps.front());
  c.to_step = steps.back();
  if (regime.regime == "stationary")
    c.from_step = regime.last_moving_end >= 0 ? double(regime.last_moving_end) : start;
  else if (regime.regime == "rolling" && regime.first_moving_step >= 0)
    c.from_step = double(regime.first_moving_step);
  else
    c.from_step = start;
  const LinearTrend f = fit_trend(steps, x, c.from_step, c.to_step);
  c.rows = f.rows;
  c.block = f.block;
  c.velocity = f.slope;
  c.se = f.se;
  c.resolution = kCreepResolutionSigmas * f.se;
  c.resolved = std::isfinite(c.resolution) && std::abs(c.velocity) > c.resolution;
  const double run = kPaperRunSteps / compression; // the paper's run in raw steps
  c.displacement_2e6 = c.velocity * run;
  c.resolution_2e6 = c.resolution * run;
  const auto in_gR = [&](double v, bool two_digits = false) {
    if (!(gamma_R > 0)) return std::string();
    return two_digits ? fmt::format(" = {:.2g} gamma_dot R", v / gamma_R)
                      : fmt::format(" = {:.3g} gamma_dot R", v / gamma_R);
  };
  if (!std::isfinite(c.resolution)) {
    c.label = fmt::format("{} (v = {:.3g} dx/dt{}, no resolution: {} rows)", regime.regime,
                          c.velocity, in_gR(c.velocity), c.rows);
  } else if (regime.regime == "stationary") {
    c.label = c.resolved
                  ? fmt::format("stationary (creep resolved: v = {:.3g} +- {:.2g} dx/dt{}, {:.3g} "
                                "dx over 2e6 steps)",
                                c.velocity, c.se, in_gR(c.velocity), c.displacement_2e6)
                  : fmt::format("stationary (no creep resolved: |v| < {:.2g} dx/dt{}, {:.2g} dx "
                                "over 2e6 steps)",
                                c.resolution, in_gR(c.resolution, true), c.resolution_2e6);
  } else {
    c.label = fmt::format("{} (v = {:.3g} +- {:.2g} dx/dt{}, {:.3g} dx over 2e6 steps)",
                          regime.regime, c.velocity, c.se, in_gR(c.velocity), c.displacement_2e6);
  }
  return c;
}

double slip_ratio(const std::vector<double>& steps, const std::vector<double>& omega_y,
                  const std::vector<double>& r_mean, const std::vector<double>& vcom_x, double a,
                  double b) {
  CAPSIM_CHECK(steps.size() == omega_y.size() && steps.size() == r_mean.size() &&
                   steps.size() == vcom_x.size(),
               "slip_ratio: columns differ in length");
  double wr = 0, v = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i] >= a && steps[i] <= b) {
      wr += omega_y[i] * r_mean[i];
      v += vcom_x[i];
      ++n;
    }
  if (n == 0 || v == 0) return std::numeric_limits<double>::quiet_NaN();
  return wr / v;
}

std::vector<ContactCriterion> contact_criteria(const Scene& scene, const Registry& registry,
                                               const std::vector<std::string>& available) {
  CAPSIM_CHECK(scene.study.has_value(), "contact_criteria: scene has no study section");
  const Bodies b = find_modules(scene, registry);
  const ParamSet& st = scene.study->params;
  const std::string cap = st.text("capsule");
  const double floor = channel_floor(b);
  const auto has = [&](const std::string& n) {
    return std::find(available.begin(), available.end(), n) != available.end();
  };
  std::vector<ContactCriterion> c;
  const auto add = [&](const std::string& name) {
    c.push_back({name, name == cap + ".com_z" ? floor : 0.0});
  };
  const std::string list = st.text("prepare_observables");
  if (list.empty()) {
    const std::string adh = b.has_adhesion ? b.adhesion.spec->name : "";
    for (const std::string& n : {adh + ".bonds", adh + ".contact_radius_rms", cap + ".com_z",
                                 b.has_substrate ? b.substrate.spec->name + ".uz_min" : ""})
      if (!n.empty() && n.front() != '.' && has(n)) add(n);
    if (c.empty())
      throw ConfigError("study.prepare_observables", "''",
                        "the names of timeseries columns, comma-separated", "",
                        "none of the default contact observables is reported by this scene");
    return c;
  }
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto a = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (a == std::string::npos) continue;
    const std::string name = item.substr(a, e - a + 1);
    if (!has(name)) {
      std::string names;
      for (const auto& n : available)
        if (n != "step" && n != "time") names += (names.empty() ? "" : ", ") + n;
      throw ConfigError("study.prepare_observables", "'" + name + "'", "one of: " + names, "",
                        "not an observable of this scene");
    }
    add(name);
  }
  if (c.empty())
    throw ConfigError("study.prepare_observables", "'" + list + "'",
                      "the names of timeseries columns, comma-separated", "", "no names given");
  return c;
}

ContactConvergence check_contact(const std::vector<double>& steps,
                                 const std::vector<std::vector<double>>& series,
                                 const std::vector<ContactCriterion>& criteria, double window,
                                 double tolerance, double steps_per_1e5) {
  CAPSIM_CHECK(series.size() == criteria.size(), "check_contact: one series per criterion");
  ContactConvergence r;
  if (steps.empty()) {
    r.reason = "no rows yet";
    return r;
  }
  r.step = steps.back();
  const double t1 = steps.back(), t0 = t1 - window;
  const bool long_enough = steps.front() <= t0;
  bool all = long_enough;
  std::string held, failed;
  for (std::size_t i = 0; i < criteria.size(); ++i) {
    const LinearTrend f = fit_trend(steps, series[i], t0, t1);
    ContactCheck c;
    c.name = criteria[i].name;
    c.mean = f.mean - criteria[i].reference;
    c.change = f.slope * steps_per_1e5;
    c.se = f.se * steps_per_1e5;
    c.bound = std::abs(c.change) + kContactSigmas * c.se;
    c.relative = c.mean != 0 ? c.bound / std::abs(c.mean) : (c.bound == 0 ? 0.0 : INFINITY);
    c.held = long_enough && std::isfinite(c.bound) && c.bound <= tolerance * std::abs(c.mean);
    all = all && c.held;
    const std::string line = fmt::format("{} {:.3g} (mean {:.6g}, change {:.3g} +- {:.2g} per "
                                         "1e5 steps)",
                                         c.name, c.relative, c.mean, c.change, c.se);
    (c.held ? held : failed) += (c.held ? held : failed).empty() ? line : "; " + line;
    r.checks.push_back(c);
  }
  r.converged = all;
  if (!long_enough)
    r.reason = fmt::format("the rows span {} steps, less than the window of {}", t1 - steps.front(),
                           window);
  else if (all)
    r.reason = fmt::format("every criterion held (relative change per 1e5 steps <= {}): {}",
                           tolerance, held);
  else
    r.reason = fmt::format("not converged (relative change per 1e5 steps above {}): {}{}",
                           tolerance, failed, held.empty() ? "" : "; held: " + held);
  return r;
}

} // namespace capsim
