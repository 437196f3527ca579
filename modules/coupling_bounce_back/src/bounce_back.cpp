// bounce_back.cpp -- the moving linked bounce-back coupling: parameters, binding the bodies'
// surfaces, the geometry update as its sequence of steps, the force phase, observables and
// registration. The steps live in the files of their concern (state.hpp lists them).
#include "state.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <type_traits>
#include <utility>

namespace capsim::coupling {

using detail::BodyState;
using detail::Compartment;
using detail::kCs2;
using detail::SolidRecord;
using detail::Tri;

namespace detail {

std::string key(const BounceBackParams& params, const char* name) {
  return params.key_path.empty() ? std::string(name) : params.key_path + "." + name;
}

double signed_volume(const NodeSet& nodes, const std::int32_t* tris, std::size_t t0,
                     std::size_t t1) {
  // (1/6) sum a . (b x c), taken about the first vertex so that the sum does not lose digits
  // far from the origin.
  if (t1 <= t0) return 0.0;
  const auto o = std::size_t(tris[3 * t0]);
  const double ox = nodes.x[o], oy = nodes.y[o], oz = nodes.z[o];
  double v = 0;
  for (std::size_t t = t0; t < t1; ++t) {
    const auto a = std::size_t(tris[3 * t]), b = std::size_t(tris[3 * t + 1]),
               c = std::size_t(tris[3 * t + 2]);
    const double ax = nodes.x[a] - ox, ay = nodes.y[a] - oy, az = nodes.z[a] - oz;
    const double bx = nodes.x[b] - ox, by = nodes.y[b] - oy, bz = nodes.z[b] - oz;
    const double cx = nodes.x[c] - ox, cy = nodes.y[c] - oy, cz = nodes.z[c] - oz;
    v += ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx);
  }
  return v / 6.0;
}

double volume_change(const BodyState& body, const Compartment& compartment) {
  return -signed_volume(body.elastic->nodes(), body.triangle_nodes.data(), compartment.t0,
                        compartment.t1) /
             compartment.volume0 -
         1.0;
}

} // namespace detail

namespace {

/// Radius of the sphere of volume v, (3 v/(4 pi))^(1/3).
double equivalent_radius(double v) {
  return std::cbrt(3.0 * v / (4.0 * std::numbers::pi));
}

// The breathing check (GrowthWatch): shortest run of rising windows that fires, and the
// largest ratio of the log-factors of its last windows (a linear mode's are within +-3 %).
constexpr int kBreathingMinWindows = 4;
constexpr double kBreathingSteadiness = 1.5;

/// The ranges are the schema's: typed parameters pass the checks a scene's do.
void validate(const BounceBackParams& p) {
  (void)ParamSet::from(bounce_back_schema(),
                       {{"average_two_steps", p.average_two_steps},
                        {"mass_correction", p.mass_correction},
                        {"mass_correction_limit", p.mass_correction_limit},
                        {"mass_tolerance", p.mass_tolerance},
                        {"mass_regions", p.mass_regions},
                        {"max_wall_mach", p.max_wall_mach},
                        {"max_volume_change", p.max_volume_change},
                        {"breathing_window", p.breathing_window},
                        {"breathing_rise", p.breathing_rise},
                        {"check_stability", p.check_stability},
                        {"verify_links", p.verify_links}},
                       p.key_path);
}

/// A body's surfaces as triangles, whether they are closed, and its fluid compartments.
BodyState bind_body(ElasticBody* b, const BounceBackParams& params) {
  BodyState body;
  body.elastic = b;
  body.node_count = b->nodes().size();
  const auto surfaces = b->surfaces();
  if (surfaces.size() > 255)
    throw ConfigError(b->name() + ".surfaces", fmt::format("{}", surfaces.size()), "at most 255",
                      "");
  for (const Surface& surf : surfaces) {
    const auto si = std::uint8_t(&surf - surfaces.data());
    const int vpf = surf.vertices_per_face;
    if (vpf != 3 && vpf != 4)
      throw ConfigError(b->name() + ".surfaces." + surf.name, fmt::format("{}", vpf), "3 or 4",
                        "vertices per face");
    std::map<std::pair<std::int32_t, std::int32_t>, int> edges;
    const std::size_t t0 = body.tri_surface.size(); // this surface's first triangle
    for (std::size_t f = 0; f < surf.face_count(); ++f) {
      const std::int32_t* v = surf.faces.data() + f * std::size_t(vpf);
      for (int k = 0; k < vpf; ++k) {
        if (v[k] < 0 || std::size_t(v[k]) >= body.node_count)
          throw ConfigError(b->name() + ".surfaces." + surf.name, fmt::format("{}", v[k]),
                            fmt::format("[0, {})", body.node_count), "node index",
                            "surface refers to a node the body does not have");
        edges[std::minmax(v[k], v[(k + 1) % vpf])]++;
      }
      body.triangle_nodes.insert(body.triangle_nodes.end(), {v[0], v[1], v[2]});
      body.tri_surface.push_back(si);
      if (vpf == 4) {
        body.triangle_nodes.insert(body.triangle_nodes.end(), {v[0], v[2], v[3]});
        body.tri_surface.push_back(si);
      }
    }
    const bool surf_closed =
        std::all_of(edges.begin(), edges.end(), [](const auto& e) { return e.second == 2; });
    body.closed = body.closed && surf_closed;
    if (!surf_closed) continue;
    Compartment c;
    c.surface = si;
    c.t0 = t0;
    c.t1 = body.tri_surface.size();
    const double v = -detail::signed_volume(b->nodes(), body.triangle_nodes.data(), c.t0, c.t1);
    if (v > 0) {
      c.volume0 = v;
      c.watch = GrowthWatch(std::max<std::int64_t>(params.breathing_window, 1),
                            params.breathing_rise, kBreathingMinWindows, kBreathingSteadiness);
      body.compartments.push_back(c);
    }
  }
  for (auto* v :
       {&body.force_prev, &body.force_now, &body.velocity_prev, &body.wall_velocity, &body.impulse})
    v->assign(3 * body.node_count, 0.0);
  body.triangles.resize(body.triangle_nodes.size() / 3);
  const NodeSet& nodes = b->nodes();
  if (body.node_count > 0) {
    const auto [x0, x1] = std::minmax_element(nodes.x.begin(), nodes.x.end());
    const auto [y0, y1] = std::minmax_element(nodes.y.begin(), nodes.y.end());
    const auto [z0, z1] = std::minmax_element(nodes.z.begin(), nodes.z.end());
    body.extent0[0] = *x1 - *x0;
    body.extent0[1] = *y1 - *y0;
    body.extent0[2] = *z1 - *z0;
  }
  return body;
}

} // namespace

// ------------------------------------------------------------------------------------------
BounceBackParams BounceBackParams::from(const ParamSet& p, const std::string& key_path) {
  BounceBackParams r;
  r.average_two_steps = p.boolean("average_two_steps");
  r.mass_correction = p.boolean("mass_correction");
  r.mass_correction_limit = p.real("mass_correction_limit");
  r.mass_tolerance = p.real("mass_tolerance");
  r.mass_regions = p.boolean("mass_regions");
  r.max_wall_mach = p.real("max_wall_mach");
  r.max_volume_change = p.real("max_volume_change");
  r.breathing_window = p.integer("breathing_window");
  r.breathing_rise = p.real("breathing_rise");
  r.verify_links = p.boolean("verify_links");
  r.check_stability = p.boolean("check_stability");
  r.key_path = key_path;
  return r;
}
Schema bounce_back_schema() {
  Schema schema;
  schema.boolean("average_two_steps", true,
                 "average node forces and wall velocities over two successive steps (paper's "
                 "stabilisation)");
  schema.boolean("mass_correction", true,
                 "give the mass ledger's debt back through the density of uncovered cells");
  schema.real("mass_correction_limit", 0.01, 0.0, 0.1, "1",
              "largest relative density change the correction gives one uncovered cell");
  schema.real(
      "mass_tolerance", 1e-6, 0.0, 0.1, "1",
      "relative fluid mass drift |M - M0|/M0 above which the correction spreads the ledger's "
      "debt over all fluid cells at rest (one pass over the fluid)");
  schema.boolean("mass_regions", true,
                 "keep the fluid that closed bodies enclose (a capsule's interior: every connected "
                 "fluid region but the largest, labelled at the first geometry update) out of the "
                 "ledger's repayment: only the outer fluid's debt is repaid, over the outer fluid; "
                 "the enclosed fluid keeps the mass its wall terms and cell transitions give it "
                 "(false: one global ledger over all fluid cells)");
  schema.real("max_wall_mach", 0.5, 0.0, 1.5, "1",
              "wall Mach number |u_w|/c_s at which the run stops with NumericalInstability", true);
  schema.real("max_volume_change", 0.1, 0.0, 1.0, "1",
              "relative change |V/V0 - 1| of the fluid volume a closed body surface encloses (a "
              "capsule's inner layer) at which the run stops with NumericalInstability (0: off)");
  schema.integer("breathing_window", 512, 0, 10000000, "steps",
                 "window of the check for a growing oscillation of a fluid volume a closed body "
                 "surface encloses: the run stops with NumericalInstability when the energy of the "
                 "volume's second difference has risen in 4 or more windows in a row, by "
                 "breathing_rise over them, and steadily over the last 4 (their log-factors "
                 "within 1.5 times of each other: a linear mode's exponential growth) (0: off)");
  schema.real(
      "breathing_rise", 100.0, 2.0, 1e30, "1",
      "energy factor over a run of rising windows at which the breathing check stops the run");
  schema.boolean("check_stability", true,
                 "before the run, refuse node masses too light for the explicit coupling "
                 "(ConfigError naming bodies[i].mass and the smallest stable mass)");
  schema.boolean("verify_links", false,
                 "check that every fluid cell next to a solid cell has its link (diagnostic; adds "
                 "18 look-ups per boundary cell)");
  return schema;
}

BounceBack::BounceBack(const BounceBackParams& params)
    : p_((validate(params), params)), impl_(std::make_unique<detail::BounceBackState>()) {}
BounceBack::~BounceBack() = default;

// ------------------------------------------------------------------------------------------
void BounceBack::bind(Fluid& fluid, std::span<ElasticBody* const> bodies) {
  auto& state = *impl_;
  if (fluid.directions() != 19)
    throw ConfigError(detail::key(p_, "model"), "bounce_back", "a D3Q19 fluid", "",
                      fmt::format("the bounce_back coupling needs the 18 moving directions of "
                                  "D3Q19; fluid '{}' has {} directions",
                                  fluid.model(), fluid.directions()));
  state.fluid = &fluid;
  state.regions = p_.mass_regions ? fluid.cell_regions().data() : nullptr;
  state.extent = fluid.extent();
  state.z_periodic = fluid.periodic_z();
  state.cells_per_layer = std::int64_t(state.extent.nx) * state.extent.ny;
  state.cell_count = state.cells_per_layer * state.extent.nz;
  for (int q = 0; q < 19; ++q) {
    const auto d = fluid.direction(q);
    for (int k = 0; k < 3; ++k)
      state.c[q][k] = d[std::size_t(k)];
    state.w[q] = fluid.weight(q);
    state.direction_index[d[0] + 1][d[1] + 1][d[2] + 1] = q;
  }
  if (bodies.size() > 65535)
    throw ConfigError(detail::key(p_, "bodies"), fmt::format("{}", bodies.size()), "at most 65535",
                      "");
  state.bodies.clear();
  for (ElasticBody* b : bodies)
    state.bodies.push_back(bind_body(b, p_));
  const auto cells = std::size_t(state.cell_count);
  state.cell_epoch.assign(cells, 0);
  state.static_cell.assign(cells, 0);
  state.link_bits.assign(cells, 0);
  state.touch.assign(cells, 0);
  state.touch_directions.assign(cells, 0);
  state.first = true;
}

// ------------------------------------------------------------------------------------------
void BounceBack::update_geometry(const StepInfo& step, BoundaryLinks& links) {
  auto& state = *impl_;
  CAPSIM_CHECK(state.fluid, "bounce_back: update_geometry before bind");
  Fluid& fluid = *state.fluid;
  std::uint8_t* flags = fluid.cell_flags().data();

  // 1. Node velocities for the walls; the nodes where the rasteriser may take them.
  for (BodyState& body : state.bodies) {
    detail::update_wall_velocities(body, p_.average_two_steps, state.first);
    detail::check_closed_in_box(state, body, step);
    detail::load_triangles(body);
    if (!body.is_static) detail::check_node_range(state, body, step);
  }
  // 2. Crossings and solid cells of every moving body.
  detail::rasterise_moving_bodies(state, step.threads);
  // A scene at its start (step 0) has no body inside another; later one may sink into
  // another (the transitions handle it), and a restart's first update meets such a state too.
  if (state.first && step.step == 0) detail::check_initial_overlaps(state);
  // 3. Transitions against the previous step's solid set, through the mass ledger.
  detail::update_solid_set(state, flags);
  detail::cover_cells(state, stats_, flags);
  detail::uncover_cells(state, stats_, p_, flags);
  stats_.solid_cells = 0;
  for (const BodyState& body : state.bodies)
    stats_.solid_cells += body.solid.size();
  if (state.first) detail::check_fluid_left(state, stats_.solid_cells);
  // 4. Links.
  detail::build_links(state, links, flags);
  detail::check_thin_walls(state, step);
  stats_.fallback_links = p_.verify_links ? detail::add_missed_links(state, links, flags) : 0;
  // 5. Wall velocities at the crossings; the guards on them and on the enclosed fluid.
  const std::size_t fastest = detail::set_wall_velocities(state, links);
  detail::check_wall_mach(state, links, fastest, p_, step);
  stats_.links = links.size();
  detail::check_enclosed_volumes(state, p_, step);
  // 6. The first update: stability of the explicit coupling and the ledger's reference; later
  //    ones: the ledger's correction over the outer fluid.
  if (state.first) {
    const double fluid_cells = double(state.cell_count) - double(stats_.solid_cells);
    double mass0, p0x, p0y, p0z;
    fluid.totals(mass0, p0x, p0y, p0z);
    const double rho_ref = fluid_cells > 0 ? mass0 / fluid_cells : 1.0;
    detail::analyse_stability(state, links, p_, rho_ref, step.dt > 0 ? step.dt : 1.0,
                              stability_limit());
    detail::start_ledger(state, stats_, flags);
    state.first = false;
  } else if (p_.mass_correction) {
    detail::spread_debt(state, stats_, p_);
  }
}

// ------------------------------------------------------------------------------------------
void BounceBack::hydrodynamic_forces(const StepInfo& step, const BoundaryLinks& links) {
  auto& state = *impl_;
  const std::size_t n = links.size();
  if (n != state.link_count || links.px.size() != n)
    throw Error(fmt::format("bounce_back: the links list has {} entries but the last geometry "
                            "update made {} (step {}); the links must not be edited between "
                            "phases",
                            n, state.link_count, step.step));
  for (BodyState& body : state.bodies)
    std::fill(body.force_now.begin(), body.force_now.end(), 0.0);
  const double dt = step.dt > 0 ? step.dt : 1.0;
  // Per direction: the rest state's share 2 w_q rho_ref c_q (the ambient pressure rho_ref
  // c_s^2) is left out: it sums to zero over a closed surface, but spread per node it would
  // squeeze a shell between its outer and inner surfaces with a stress of 1/3 in lattice units.
  double prc[19][3], w2[19];
  for (int q = 0; q < 19; ++q) {
    const double pr = 2.0 * state.w[q] * stats_.rho_ref;
    for (int k = 0; k < 3; ++k)
      prc[q][k] = pr * state.c[q][k];
    w2[q] = 2.0 * state.w[q];
  }
  double wall_mass = 0, wall_enclosed = 0;
  const std::uint16_t* regions = stats_.enclosed_cells > 0 ? state.regions : nullptr;
  const double *px = links.px.data(), *py = links.py.data(), *pz = links.pz.data();
  const double *ux = links.ux.data(), *uy = links.uy.data(), *uz = links.uz.data();
  // `wall`: add the link's moving-wall mass to wall_mass. Skipped (std::false_type) for a body
  // whose wall velocities are all +0 (BodyState::still, written so by update_geometry) while
  // wall_mass != 0: its terms are then +-0, and x - (+-0) == x exactly for x != 0.
  auto spread = [&](auto unit_dt, auto wall, std::size_t l0, std::size_t l1,
                    const std::int32_t* ids, const double* lws, double* fc) {
    for (std::size_t l = l0; l < l1; ++l) {
      const int q = links.q[l];
      double p[3] = {px[l] - prc[q][0], py[l] - prc[q][1], pz[l] - prc[q][2]};
      if constexpr (!decltype(unit_dt)::value)
        for (double& x : p)
          x /= dt;
      const std::int32_t* id = ids + 3 * (l - l0);
      const double* lw = lws + 3 * (l - l0);
      for (int k = 0; k < 3; ++k) {
        double* f = fc + 3 * std::size_t(id[k]);
        f[0] += lw[k] * p[0];
        f[1] += lw[k] * p[1];
        f[2] += lw[k] * p[2];
      }
      if constexpr (decltype(wall)::value) {
        const double cu = state.c[q][0] * ux[l] + state.c[q][1] * uy[l] + state.c[q][2] * uz[l];
        const double dm = w2[q] * cu / kCs2;
        wall_mass -= dm;
        if (regions && regions[links.cell[l]]) wall_enclosed -= dm;
      }
    }
  };
  for (const auto& run : state.runs) { // runs of links of one body
    const BodyState& body = state.bodies[run.body];
    double* fc = state.bodies[run.body].force_now.data();
    const std::int32_t* ids = state.run_nodes(run);
    const double* lws = state.run_weights(run);
    const bool wall = !(body.still && wall_mass != 0.0);
    auto with_wall = [&](auto unit_dt) {
      if (wall)
        spread(unit_dt, std::true_type{}, run.l0, run.l1, ids, lws, fc);
      else
        spread(unit_dt, std::false_type{}, run.l0, run.l1, ids, lws, fc);
    };
    if (dt == 1.0) // x / 1 == x exactly
      with_wall(std::true_type{});
    else
      with_wall(std::false_type{});
  }
  stats_.mass_wall += wall_mass * stats_.rho_ref;
  stats_.mass_enclosed += wall_enclosed * stats_.rho_ref;
  const bool avg = p_.average_two_steps;
  for (BodyState& body : state.bodies) {
    NodeSet& nodes = body.elastic->nodes();
    std::array<double, 3> tot{};
    if (body.impulse_pending) // covered/uncovered impulses join this step's raw force (and its
                              // average)
      for (std::size_t j = 0; j < 3 * body.node_count; ++j)
        body.force_now[j] += body.impulse[j] / dt;
    for (std::size_t i = 0; i < body.node_count; ++i) {
      double f[3];
      for (int a = 0; a < 3; ++a) {
        const std::size_t j = 3 * i + std::size_t(a);
        f[a] = avg ? 0.5 * (body.force_now[j] + body.force_prev[j]) : body.force_now[j];
        tot[std::size_t(a)] += f[a];
      }
      nodes.fx[i] += f[0];
      nodes.fy[i] += f[1];
      nodes.fz[i] += f[2];
    }
    if (body.impulse_pending) {
      std::fill(body.impulse.begin(), body.impulse.end(), 0.0);
      body.impulse_pending = false;
    }
    body.force = tot;
    if (avg) std::swap(body.force_now, body.force_prev);
  }
}

std::array<double, 3> BounceBack::body_force(std::size_t b) const {
  return impl_->bodies.at(b).force;
}
std::size_t BounceBack::body_links(std::size_t b) const {
  return impl_->bodies.at(b).links;
}
double BounceBack::body_solid_volume(std::size_t b) const {
  return double(impl_->bodies.at(b).solid.size());
}
double BounceBack::body_equivalent_radius(std::size_t b) const {
  return equivalent_radius(body_solid_volume(b));
}
double BounceBack::body_outer_volume(std::size_t b) const {
  return double(impl_->bodies.at(b).outer_cells);
}

std::array<double, 3> BounceBack::momentum_in_transit() const {
  std::array<double, 3> p{};
  for (const BodyState& body : impl_->bodies) {
    for (std::size_t i = 0; i < body.node_count; ++i)
      for (std::size_t a = 0; a < 3; ++a) {
        if (p_.average_two_steps) p[a] += 0.5 * body.force_prev[3 * i + a];
        if (body.impulse_pending) p[a] += body.impulse[3 * i + a];
      }
  }
  return p;
}

const CouplingStability& BounceBack::stability(std::size_t b) const {
  return impl_->bodies.at(b).stability;
}
double BounceBack::stability_limit() const {
  return kStabilitySafety * (p_.average_two_steps ? 4.0 / 3.0 : 2.0) / kFluidFeedback;
}

double BounceBack::mass_drift() const {
  if (!impl_->fluid || stats_.mass_initial == 0) return 0.0;
  double mass, px, py, pz;
  impl_->fluid->totals(mass, px, py, pz);
  return (mass - stats_.mass_initial) / stats_.mass_initial;
}

void BounceBack::observe(Observables& out) const {
  for (const BodyState& body : impl_->bodies) {
    const std::string& b = body.elastic->name();
    out.add(b + ".fx", "m*dx/dt^2", body.force[0]);
    out.add(b + ".fy", "m*dx/dt^2", body.force[1]);
    out.add(b + ".fz", "m*dx/dt^2", body.force[2]);
    out.add(b + ".links", "1", double(body.links));
    out.add(b + ".solid_volume", "dx^3", double(body.solid.size()));
    out.add(b + ".equivalent_radius", "dx", equivalent_radius(double(body.solid.size())));
    if (!body.compartments.empty()) {
      out.add(b + ".outer_volume", "dx^3", double(body.outer_cells));
      out.add(b + ".outer_radius", "dx", equivalent_radius(double(body.outer_cells)));
    }
    for (const auto& c : body.compartments) {
      const std::string v = b + "." + body.elastic->surfaces()[c.surface].name;
      out.add(v + "_volume_change", "1", volume_change(body, c));
      if (p_.breathing_window > 0) {
        out.add(v + "_breathing_energy", "1", c.watch.energy());
        out.add(v + "_breathing_rise", "1", c.watch.run_rise());
      }
    }
  }
  out.add("links", "1", double(stats_.links));
  out.add("solid_cells", "1", double(stats_.solid_cells));
  out.add("covered", "1", double(stats_.covered));
  out.add("uncovered", "1", double(stats_.uncovered));
  out.add("mass_drift", "1", mass_drift());
  out.add("mass_ledger", "m", stats_.ledger());
  out.add("mass_covered", "m", stats_.mass_covered);
  out.add("mass_uncovered", "m", stats_.mass_uncovered);
  out.add("mass_wall", "m", stats_.mass_wall);
  out.add("mass_spread", "m", stats_.mass_spread);
  out.add("mass_enclosed", "m", stats_.mass_enclosed);
  out.add("enclosed_cells", "1", double(stats_.enclosed_cells));
  out.add("region_breaches", "1", double(stats_.region_breaches));
  out.add("wall_mach", "1", impl_->max_wall_speed / std::sqrt(kCs2));
}

void BounceBack::report(GroupReport& g, const Units&) const {
  const auto& state = *impl_;
  std::size_t nodes = 0;
  for (const BodyState& body : state.bodies)
    nodes += body.node_count;
  g.ok("coupling_links", double(stats_.links),
       fmt::format("bounce-back links over {} body nodes ({} solid cells)", nodes,
                   stats_.solid_cells));
  // Hydrodynamic size: known once the first geometry update has classified the cells.
  if (!state.first)
    for (std::size_t b = 0; b < state.bodies.size(); ++b) {
      const BodyState& body = state.bodies[b];
      g.ok(body.elastic->name() + ".R_eq", body_equivalent_radius(b),
           fmt::format("equivalent sphere radius (3 V/(4 pi))^(1/3) [dx] of the body's solid "
                       "volume on the lattice, V = {} cells",
                       body.solid.size()));
      if (!body.compartments.empty())
        g.ok(body.elastic->name() + ".R_outer", equivalent_radius(double(body.outer_cells)),
             fmt::format("equivalent sphere radius [dx] of the cells inside the body's outer "
                         "surface (solid and enclosed fluid), {} cells",
                         body.outer_cells));
    }
  const double ma = state.max_wall_speed / std::sqrt(kCs2);
  if (ma > 0.1)
    g.warn("Ma_wall", ma, "largest wall Mach number |u_w|/c_s on a link",
           "Ma_wall > 0.1: compressibility errors at the surfaces; slow the bodies down");
  else
    g.ok("Ma_wall", ma, "largest wall Mach number |u_w|/c_s on a link");
}

std::size_t BounceBack::memory_bytes() const {
  const auto& state = *impl_;
  using detail::ColumnCrossing;
  using detail::Crossing;
  std::size_t b =
      (state.cell_epoch.capacity() + state.link_bits.capacity()) * sizeof(std::uint32_t);
  b += state.static_cell.capacity() + state.touch.capacity() +
       state.touch_directions.capacity() * 4 +
       state.thin_candidates.capacity() * sizeof(detail::ThinWallCandidate);
  for (const auto* v : {&state.covered, &state.uncovered})
    b += v->capacity() * sizeof(SolidRecord);
  b += state.runs.capacity() * sizeof(detail::LinkRun) + state.extra_link_nodes.capacity() * 4 +
       state.extra_link_weights.capacity() * 8;
  b += (state.reinit_rho.capacity() * 4 + state.reinit_cell.capacity()) * 8;
  for (const BodyState& body : state.bodies) {
    b += body.triangle_nodes.capacity() * 4 + body.triangles.capacity() * sizeof(Tri);
    b += (body.force_prev.capacity() + body.force_now.capacity() + body.velocity_prev.capacity() +
          body.wall_velocity.capacity() + body.impulse.capacity()) *
         8;
    b += body.sorted_crossings.capacity() * sizeof(ColumnCrossing) +
         body.column_start.capacity() * 4;
    for (const auto& v : body.column_crossings)
      b += v.v.capacity() * sizeof(ColumnCrossing);
    for (const auto& v : body.crossings)
      b += v.v.capacity() * sizeof(Crossing);
    for (const auto* v : {&body.raw_solid, &body.solid, &body.next_solid, &body.static_solid})
      b += v->capacity() * sizeof(SolidRecord);
    b += (body.last_x.capacity() + body.last_y.capacity() + body.last_z.capacity()) * 8;
    b += (body.touch_cells.capacity() + body.link_cache.cell.capacity()) * 8 +
         body.link_cache.q.capacity() + body.link_nodes.capacity() * 4 +
         body.link_weights.capacity() * 8 +
         body.link_cache.candidates.capacity() * sizeof(detail::ThinWallCandidate);
  }
  return b;
}

std::size_t bounce_back_memory_estimate(const SceneSizes& z) {
  using detail::ColumnCrossing;
  using detail::Crossing;
  // Per fluid cell (bind): cell_epoch and link_bits (4 bytes each), static_cell and touch
  // (1 byte each), touch_directions (4 bytes).
  const std::size_t cells = z.fluid.cells();
  double b = double(sizeof(BounceBack)) + 14.0 * double(cells);
  std::size_t largest = 0;
  for (const ModuleSizes& body : z.bodies) {
    largest = std::max(largest, body.nodes);
    // Per node: force_prev, force_now, velocity_prev, wall_velocity, impulse (3 doubles each)
    // and last_x/y/z. Per triangle: its nodes, its cached corners, its surface index.
    b += double(body.nodes) * (15 + 3) * 8;
    b += double(body.surface_triangles) * (3 * 4 + sizeof(Tri) + 1);
    // A lattice segment x -> x + c_q of family d crosses a surface element dA with normal n
    // |n . d| dA times per unit volume swept: summed over the 9 families that is 5 dA for a
    // plane normal to an axis and 5.74 dA averaged over orientations; 6 per dx^2 bounds both.
    // Every crossing is one record and can be one link. The crossing pools double from 64
    // (capacity up to twice the length): counted at 1.5 times.
    const double crossings = 6.0 * body.surface_area;
    const double links = crossings * 1.125; // the head-room links.cpp reserves
    b += 1.5 * crossings * double(sizeof(Crossing));
    // Links: the body's link nodes and weights (3 each), the system's BoundaryLinks (cell, q,
    // wall velocity u and momentum p per link) and a static body's link cache (cell, q).
    b += links * (3 * 4 + 3 * 8) + links * (8 + 1 + 6 * 8) + links * (8 + 1);
    // The z crossings of the column classification (one per surface element seen from above
    // at most), sorted into a second list, and the column index (4 bytes per x-y column).
    b += 2.5 * body.surface_area * double(sizeof(ColumnCrossing)) +
         4.0 * double(z.fluid.lattice[0] * z.fluid.lattice[1] + 1);
    // Solid cells (raw, current, next or static lists): at most the cells of the body's
    // volume inside the box.
    const double solid = std::min(body.volume, double(cells));
    b += 3.0 * solid * double(sizeof(SolidRecord));
  }
  // The stability guard's wall tensors (6 doubles per node of one body at a time).
  b += 6.0 * 8.0 * double(largest);
  return std::size_t(b);
}

} // namespace capsim::coupling

namespace capsim::modules {
void register_coupling_bounce_back(Registry& registry) {
  ModuleInfo<Coupling> info;
  info.name = "bounce_back";
  info.summary = "Moving linked bounce-back on triangulated body surfaces (Ladd 1994)";
  info.schema = coupling::bounce_back_schema();
  info.create = [](const ParamSet& p, const BuildContext& ctx) -> std::unique_ptr<Coupling> {
    return std::make_unique<coupling::BounceBack>(coupling::BounceBackParams::from(
        p, ctx.key_path.empty() ? std::string("coupling") : ctx.key_path));
  };
  // Without the scene's sizes (a coupling alone) nothing is known beyond the object itself.
  info.memory_estimate = [](const ParamSet&) { return sizeof(coupling::BounceBack); };
  info.scene_memory_estimate = [](const ParamSet&, const SceneSizes& z) {
    return coupling::bounce_back_memory_estimate(z);
  };
  info.doc =
      "Links = lattice segments x -> x + c_q from a fluid to a solid cell that cross a body "
      "surface (triangles; quads split); crossing X = sum lambda_i r_i. Wall velocity "
      "u_w = sum lambda_i v_i; node force F_i = sum_links lambda_i p_link/dt (equal and "
      "opposite). Solid cells by watertight column rasterisation of the surfaces; covered cells "
      "give their momentum to the body, uncovered cells start at equilibrium (rho = mean of fluid "
      "neighbours + ledger correction, u = u_w). average_two_steps averages forces and wall "
      "velocities over two steps (paper). Ladd, JFM 271, 285 (1994); Alexeev, Verberg & Balazs, "
      "Macromolecules 38, 10244 (2005). See docs/modules/coupling_bounce_back.md.";
  registry.add_coupling(std::move(info));
  registry.add_benchmark(
      {"coupling",
       "coupling phases vs fluid phases, paper scene geometry (capsule R=12.5 "
       "above a substrate, 70x40x46)",
       [](const Registry& reg, const std::vector<std::string>& args, std::ostream& out) {
         return coupling::run_benchmark(reg, args, out);
       }});
}
} // namespace capsim::modules
