// rigid_body in a fluid, default suite (small sizes; the resolution series are in
// test_rigid_body_flow_long.cpp, docs/validation/rigid_body.md): prescribed translation against
// the periodic-array drag (Hasimoto 1959; Sangani & Acrivos 1982), prescribed rotation against
// 8 pi mu a^3 Omega / (1 - c), a free sphere's terminal velocity under an applied force, and an
// exact restart of a whole scene (fluid, coupling, free rigid body) from a checkpoint.
#include "rigid_flow_cases.hpp"

#include <capsim/capsim.hpp>

#include <catch2/catch.hpp>

#include <iostream>

using namespace capsim;
using namespace capsim::rbtest;

namespace {
void print(const char* what, const FlowResult& r) {
  std::cout << fmt::format("{}: L {} a {} c {:.4f} measured {:.6g} theory {:.6g} error {:+.4f} "
                           "steps {} wall {:.2f} s\n",
                           what, r.L, r.a, r.c, r.measured, r.theory, r.error, r.steps, r.seconds);
}
} // namespace

// The bounds are the errors measured at a = 3 (docs/validation/rigid_body.md: drag -0.097,
// torque -0.126, terminal velocity +0.063, all from the bounce-back surface lying inside the
// nominal radius) with a margin of about a third; a = 3 dx is the coarsest sphere of the series.
TEST_CASE("rigid_body: a sphere dragged at prescribed velocity has the periodic-array drag") {
  const FlowResult r = run_prescribed_drag(12, 3.0);
  print("drag", r);
  CHECK(std::abs(r.error) < 0.13);
}

TEST_CASE("rigid_body: a rotating sphere has the torque 8 pi mu a^3 Omega / (1 - c)") {
  const FlowResult r = run_prescribed_rotation(12, 3.0);
  print("rotation", r);
  CHECK(std::abs(r.error) < 0.17);
}

TEST_CASE("rigid_body: a free sphere under an applied force reaches the terminal velocity") {
  const FlowResult r = run_terminal_velocity(12, 3.0);
  print("terminal", r);
  CHECK(std::abs(r.error) < 0.09);
}

// The bounds are the errors measured at a = 3 (docs/validation/rigid_body.md) with a margin of
// about a third: the translation is exact by symmetry up to the averaging's noise, the rotation
// carries the coarse sphere's discretisation and the walls' and images' slowing.
TEST_CASE("rigid_body: a free sphere in a channel's Couette flow translates at V/2 and rotates at "
          "gamma_dot/2") {
  const auto [u, w] = run_couette_free(24, 3.0);
  print("couette translation", u);
  print("couette rotation", w);
  CHECK(std::abs(u.error) < 0.0055);
  CHECK(std::abs(w.error) < 0.015);
}

// A whole scene from YAML through the registry: checkpoint at step 37, a second system built
// from the same scene restored from it, both run to step 80: every observable bit for bit.
TEST_CASE("rigid_body: a scene restarted from a checkpoint continues bit for bit") {
  const std::string yaml = R"(run: {seed: 3}
fluid: {model: lbm_d3q19, nx: 16, ny: 14, nz: 14, tau: 0.9, top_wall: false, bottom_wall: false,
        body_force: [-1.0e-6, 0, 0]}
bodies:
  - {name: ball, model: rigid_body, shape: ellipsoid, semi_axes: [3.5, 2.5, 2.0],
     center: [7.6, 6.7, 6.9], subdivisions: 2, motion: free, velocity: [0.01, -0.004, 0.002],
     angular_velocity: [0.001, 0.002, -0.003], load_force: [2.0e-3, 0, 0], load_ramp_steps: 50,
     lock_z: true}
coupling: {model: bounce_back}
)";
  Registry reg;
  register_builtin_modules(reg);
  const Scene scene = load_scene_string(yaml, reg);
  auto observe = [](System& sys) {
    std::vector<double> v;
    for (auto& b : sys.bodies) {
      Observables o;
      b->observe(o);
      v.insert(v.end(), o.values().begin(), o.values().end());
      for (const auto* f : {&b->nodes().x, &b->nodes().vy, &b->nodes().fz})
        v.insert(v.end(), f->begin(), f->end());
    }
    Observables o;
    sys.fluid->observe(o);
    sys.coupling->observe(o);
    v.insert(v.end(), o.values().begin(), o.values().end());
    const auto F = sys.fluid->fields();
    v.insert(v.end(), F.ux.begin(), F.ux.end());
    return v;
  };
  RunConfig rc;
  rc.threads = 1;
  auto a = build_system(scene, reg, Log{});
  Scheduler sa(*a, rc);
  sa.run(37);
  StateWriter w;
  sa.save_state(w);
  sa.run(43);
  const std::vector<double> ref = observe(*a);
  auto b = build_system(scene, reg, Log{});
  Scheduler sb(*b, rc);
  StateReader r(w.bytes(), "checkpoint");
  sb.load_state(r);
  sb.run(43);
  const std::vector<double> got = observe(*b);
  REQUIRE(ref.size() == got.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < ref.size(); ++i)
    if (std::memcmp(&ref[i], &got[i], sizeof(double)) != 0) ++differ;
  CHECK(differ == 0);
  // the body has moved and turned (the check is not of a body at rest)
  Observables o;
  a->bodies[0]->observe(o);
  CHECK(o.values()[0] > 7.6 + 0.03); // moved 0.069 dx
  CHECK(o.values()[5] == 0.0);       // vcom_z locked
}

// The coupling's guard judges a free rigid_body by its rigid motion: neutrally buoyant is
// accepted, a hundredth of it refused at bodies[0].density; fixed and prescribed are not judged.
TEST_CASE("rigid_body: the coupling guard judges a free rigid body by its density") {
  Registry reg;
  register_builtin_modules(reg);
  auto scene = [](const std::string& body) {
    return "run: {seed: 1}\nfluid: {model: lbm_d3q19, nx: 12, ny: 12, nz: 12, top_wall: false, "
           "bottom_wall: false}\nbodies:\n  - {name: ball, model: rigid_body, center: [5.5, 5.5, "
           "5.5], radius: 3, " +
           body + "}\ncoupling: {model: bounce_back}\n";
  };
  auto start = [&](const std::string& body) {
    auto sys = build_system(load_scene_string(scene(body), reg), reg, Log{});
    Scheduler s(*sys, RunConfig{});
    s.initialise();
    return static_cast<const coupling::BounceBack*>(sys->coupling.get())->stability(0);
  };
  const auto ok = start("motion: free");
  CHECK(ok.checked);
  CHECK(ok.motion == BodyMotion::free);
  CHECK(ok.ratio < ok.limit);
  try {
    start("motion: free, density: 0.01");
    FAIL("a free rigid body of density 0.01 was accepted");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies[0].density");
  }
  CHECK_FALSE(start("motion: fixed, density: 0.01").checked);
  CHECK_FALSE(start("motion: prescribed, density: 0.01, velocity: [0.01, 0, 0]").checked);
}
