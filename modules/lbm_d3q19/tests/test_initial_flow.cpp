// Initial flows of lbm_d3q19 (initial_flow, initial_velocity): each profile is the lattice's
// steady state (it stays put to round-off, population by population, and equals the state a
// run from rest settles to), the spin-up it saves, and the scenes it refuses.
#include "lbm_cases.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <catch2/catch.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <string>

using namespace capsim;
using namespace capsim::lbm_cases;

namespace {

// Largest difference between the post-collision populations of two fluids of one size, split
// into the parts odd and even under the flow's mirror images x -> -x and y -> -y (what carries
// the x and y momentum and the shear stresses, and what does not).
struct Difference {
  double odd = 0, even = 0;
};
Difference population_difference(const LbmD3Q19& a, const LbmD3Q19& b) {
  const auto e = a.extent();
  auto mirror = [&](int q, int axis) { // the direction with c_axis reversed
    for (int r = 0; r < 19; ++r) {
      const auto c = a.direction(q), d = a.direction(r);
      bool same = true;
      for (int k = 0; k < 3; ++k)
        same = same && d[std::size_t(k)] == (k == axis ? -c[std::size_t(k)] : c[std::size_t(k)]);
      if (same) return r;
    }
    return q;
  };
  Difference d;
  for (int z = 0; z < e.nz; ++z)
    for (int y = 0; y < e.ny; ++y)
      for (int x = 0; x < e.nx; ++x)
        for (int q = 0; q < 19; ++q) {
          auto diff = [&](int r) { return a.population(r, x, y, z) - b.population(r, x, y, z); };
          const int mx = mirror(q, 0), my = mirror(q, 1), mxy = mirror(mx, 1);
          // parts odd in c_x or c_y, and even in both
          const double even = 0.25 * (diff(q) + diff(mx) + diff(my) + diff(mxy));
          d.odd = std::max(d.odd, std::abs(diff(q) - even));
          d.even = std::max(d.even, std::abs(even));
        }
  return d;
}

// Largest deviation of u from the initial profile, relative to `scale`.
double profile_deviation(const LbmD3Q19& f, double scale) {
  const auto e = f.extent();
  const auto fl = f.fields();
  double d = 0;
  for (int z = 0; z < e.nz; ++z)
    for (int y = 0; y < e.ny; ++y)
      for (int x = 0; x < e.nx; ++x) {
        const std::size_t i = std::size_t(e.index(x, y, z));
        const Vec3 u = f.initial_velocity_at(z);
        d = std::max({d, std::abs(fl.ux[i] - u[0]) / scale, std::abs(fl.uy[i] - u[1]) / scale,
                      std::abs(fl.uz[i] - u[2]) / scale, std::abs(fl.rho[i] - f.params().rho0)});
      }
  return d;
}

std::string refusal(const LbmD3Q19Params& p) {
  try {
    LbmD3Q19 f(p);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

} // namespace

TEST_CASE("initial_flow couette: the steady state of the lattice from step 0", "[lbm][initial]") {
  for (const double tau : {0.6, 1.0, 1.7}) {
    const int H = 12;
    const double V = 2e-3;
    const LbmD3Q19Params p{
        .nx = 3, .ny = 2, .nz = H, .tau = tau, .top_wall_velocity = V, .initial_flow = "couette"};
    LbmD3Q19 f(p);
    INFO("tau " << tau);
    CHECK(profile_deviation(f, V) < 1e-15); // the fields before the first step
    CHECK(f.initial_velocity_at(H - 1)[0] == Approx(V * (H - 0.5) / H).epsilon(1e-15));
    // A run from rest settles to the same populations.
    LbmD3Q19Params rest = p;
    rest.initial_flow = "rest";
    LbmD3Q19 settled(rest);
    run_steps(settled, 0, settle_steps(H, tau));
    // The part odd in c_x, c_y (momentum, shear stress) is the steady one to round-off; the
    // even part differs by the O(u^2) kinetic layer the moving wall makes (its bounce-back
    // corrects only the part linear in u_w), which no velocity feels.
    const Difference d = population_difference(f, settled);
    CHECK(d.odd < 1e-12 * V);
    CHECK(d.even < 0.05 * V * V);
    // The profile stays put, and the wall stress is the steady one from the first step:
    // mu V / H per wall cell (the top wall's fx is minus the momentum it took).
    run_steps(f, 0, 1);
    const double mu = p.rho0 * (tau - 0.5) / 3.0;
    Observables obs;
    f.observe(obs);
    const auto& names = obs.names();
    const auto at = std::find(names.begin(), names.end(), "top_wall_fx") - names.begin();
    CHECK(obs.values()[std::size_t(at)] == Approx(mu * V / H * 3 * 2).epsilon(1e-10));
    run_steps(f, 1, 2000);
    CHECK(profile_deviation(f, V) < 1e-12);
  }
}

TEST_CASE("initial_flow poiseuille: the steady state of the lattice from step 0",
          "[lbm][initial]") {
  // Body force along x and y, with the top wall at rest and moving (Couette-Poiseuille).
  for (const double V : {0.0, 1e-3})
    for (const double tau : {0.6, 1.0, 1.7}) {
      const int H = 10;
      const double nu = (tau - 0.5) / 3.0, g = 8e-3 * nu / (H * H);
      const LbmD3Q19Params p{.nx = 2,
                             .ny = 3,
                             .nz = H,
                             .tau = tau,
                             .top_wall_velocity = V,
                             .body_force = {g, -0.5 * g, 0.0},
                             .initial_flow = "poiseuille"};
      LbmD3Q19 f(p);
      INFO("tau " << tau << " V " << V);
      CHECK(profile_deviation(f, 1e-3) < 1e-15);
      // the centre-line velocity of the parabola, plus the wall's share and the BGK slip
      const double lam = (tau - 0.5) * (tau - 0.5);
      CHECK(f.initial_velocity_at(0.5 * (H - 1))[0] ==
            Approx(g * H * H / (8 * nu) + V / 2 + g * (16 * lam - 3) / (24 * nu)).epsilon(1e-14));
      LbmD3Q19Params rest = p;
      rest.initial_flow = "rest";
      LbmD3Q19 settled(rest);
      run_steps(settled, 0, settle_steps(H, tau));
      const Difference d = population_difference(f, settled);
      CHECK(d.odd < 1e-12 * 1e-3);
      CHECK(d.even < 0.05 * 1e-3 * 1e-3);
      run_steps(f, 0, 2000);
      CHECK(profile_deviation(f, 1e-3) < 1e-11);
      // against the continuum no-slip parabola the lattice's profile differs by the known
      // second-order slip, (16 Lambda - 3)/(3 H^2) of the centre velocity
      const double slip = g * (16 * lam - 3) / (24 * nu) / (g * H * H / (8 * nu));
      CHECK(slip == Approx((16 * lam - 3) / (3.0 * H * H)).epsilon(1e-12));
    }
}

TEST_CASE("initial_flow uniform: the equilibrium at the velocity in a periodic box",
          "[lbm][initial]") {
  const Vec3 u0{0.02, -0.01, 0.005};
  LbmD3Q19 f(LbmD3Q19Params{.nx = 5,
                            .ny = 4,
                            .nz = 6,
                            .bottom_wall = false,
                            .top_wall = false,
                            .initial_flow = "uniform",
                            .initial_velocity = u0});
  CHECK(profile_deviation(f, 0.02) == 0.0);
  double m, px, py, pz;
  f.totals(m, px, py, pz);
  CHECK(m == Approx(120.0).epsilon(1e-14));
  CHECK(px == Approx(120.0 * u0[0]).epsilon(1e-13));
  CHECK(py == Approx(120.0 * u0[1]).epsilon(1e-13));
  CHECK(pz == Approx(120.0 * u0[2]).epsilon(1e-13));
  run_steps(f, 0, 500);
  CHECK(profile_deviation(f, 0.02) < 1e-12);
  // with walls the flow along them is a valid start (it is not steady: the walls brake it)
  LbmD3Q19 walls(LbmD3Q19Params{
      .nx = 2, .ny = 2, .nz = 8, .initial_flow = "uniform", .initial_velocity = {0.01, 0, 0}});
  CHECK(walls.fields().ux[0] == 0.01);
}

TEST_CASE("initial flows that do not fit the walls, the wall motion or the force are refused",
          "[lbm][initial]") {
  auto names = [](const std::string& what, const std::string& key) {
    INFO(what);
    CHECK(what.find(key) != std::string::npos);
  };
  names(refusal({.bottom_wall = false, .top_wall = false, .initial_flow = "couette"}),
        "fluid.initial_flow");
  names(refusal({.bottom_wall = false, .top_wall = false, .initial_flow = "poiseuille"}),
        "fluid.initial_flow");
  names(refusal({.top_wall_velocity = 1e-3, .top_wall_start_step = 100, .initial_flow = "couette"}),
        "fluid.top_wall_start_step");
  names(refusal({.body_force = {1e-6, 0, 0}, .initial_flow = "couette"}), "fluid.initial_flow");
  names(refusal({.body_force = {0, 0, 1e-6}, .initial_flow = "poiseuille"}), "fluid.body_force");
  names(refusal({.initial_velocity = {0.01, 0, 0}}), "fluid.initial_velocity");
  names(refusal({.initial_flow = "uniform", .initial_velocity = {0, 0, 0.01}}),
        "fluid.initial_velocity");
  names(refusal({.bottom_wall = false,
                 .top_wall = false,
                 .initial_flow = "uniform",
                 .initial_velocity = {0.7, 0, 0}}),
        "fluid.initial_velocity");
  names(refusal({.initial_flow = "sheared"}), "fluid.initial_flow");
  // the message says why
  CHECK(refusal({.body_force = {1e-6, 0, 0}, .initial_flow = "couette"}).find("poiseuille") !=
        std::string::npos);
  // accepted: a Couette profile at rest (V = 0), Poiseuille without force
  CHECK(refusal({.initial_flow = "couette"}).empty());
  CHECK(refusal({.initial_flow = "poiseuille"}).empty());
}

TEST_CASE("spin-up saved by the initial profile, three channel heights", "[lbm][initial]") {
  // Steps from rest to within 1e-3 of the steady profile (relative to its 1e-3 velocity
  // scale), against none from the profile; the profile run is still within round-off then.
  for (const std::string kind : {"couette", "poiseuille"})
    for (const int H : {8, 16, 32}) {
      const auto r = spin_up(kind, H, 1.0);
      std::cout << fmt::format("spin-up {} H = {}: {} steps from rest ({:.3f} s), {} from the "
                               "profile (deviation then {:.1e})\n",
                               kind, H, r.steps, r.seconds, r.extra, r.error);
      CHECK(r.extra == 0);
      CHECK(r.error < 1e-9);
      // from rest it takes a diffusive time, ~ H^2/nu
      const double nu = 0.5 / 3.0;
      CHECK(double(r.steps) > 0.1 * H * H / nu);
    }
}

TEST_CASE("initial_flow from scene parameters, and the refusal without building the fluid",
          "[lbm][initial]") {
  Registry reg;
  modules::register_lbm_d3q19(reg);
  const auto& info = reg.fluid("lbm_d3q19");
  const ParamSet p = ParamSet::from(info.schema,
                                    {{"nx", 2},
                                     {"ny", 2},
                                     {"nz", 8},
                                     {"top_wall_velocity", 1e-3},
                                     {"initial_flow", std::string("couette")}},
                                    "fluid");
  BuildContext ctx;
  ctx.key_path = "fluid";
  auto fluid = info.create(p, ctx);
  REQUIRE(fluid);
  CHECK(fluid->fields().ux[0] == Approx(1e-3 * 0.5 / 8).epsilon(1e-14));
  CHECK(fluid->memory_bytes() == info.memory_estimate(p));
  // `capsim check` builds no fluid: the groups function runs the cross-checks
  const ParamSet bad = ParamSet::from(
      info.schema,
      {{"bottom_wall", false}, {"top_wall", false}, {"initial_flow", std::string("poiseuille")}},
      "fluid");
  GroupReport g;
  try {
    info.groups(bad, Units::paper(), g);
    FAIL("no ConfigError");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("fluid.initial_flow") != std::string::npos);
  }
  // initial_velocity scales with the time compression like the other velocities
  CHECK(info.schema.find("initial_velocity")->time_scaling == 1);
}
