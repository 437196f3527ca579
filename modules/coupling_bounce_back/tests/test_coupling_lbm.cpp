// Validation of the bounce_back coupling with the lbm_d3q19 fluid (default suite: small sizes;
// the bigger resolutions are in test_coupling_long.cpp and tools/validation_main.cpp).
// Sources: validation.md sec. 2 -- Hasimoto (1959), Sangani & Acrivos (1982), Zick & Homsy
// (1982) for the sphere array; Ladd (1994) for bounce-back; torque-free sphere in shear rotates
// at gamma/2 (Jeffery 1922).
#include "coupling_cases.hpp"

#include <capsim/core/error.hpp>

#include <catch2/catch.hpp>

#include <iostream>

using namespace capsim;
using namespace capsim::cbtest;

TEST_CASE("momentum of fluid plus a free sphere is conserved in a periodic box") {
  LbmD3Q19Params fp;
  fp.nx = 20;
  fp.ny = 18;
  fp.nz = 16;
  fp.bottom_wall = fp.top_wall = false;
  for (bool avg : {true, false}) {
    // rigid by design: the guard judges the sphere's rigid motion, with or without the average
    Sim s(fp, coupling::BounceBackParams{.average_two_steps = avg});
    auto* sph = s.add(
        std::make_unique<RigidSphere>("sphere", std::array<double, 3>{9.3, 8.7, 7.6}, 4.2, 3));
    const double vol = 4.0 / 3.0 * std::numbers::pi * 4.2 * 4.2 * 4.2;
    sph->set_mass(vol, 0.4 * vol * 4.2 * 4.2);
    sph->mode = RigidSphere::Mode::free;
    sph->V = {0.02, -0.01, 0.005};
    sph->Omega = {0.0, 0.0, 0.002};
    sph->place();
    s.start();
    auto total = [&] {
      double m, px, py, pz;
      s.fluid->totals(m, px, py, pz);
      const auto t = s.cpl->momentum_in_transit();
      return std::array<double, 3>{px + vol * sph->V[0] + t[0], py + vol * sph->V[1] + t[1],
                                   pz + vol * sph->V[2] + t[2]};
    };
    const auto p0 = total();
    CHECK(s.cpl->stability(0).checked);
    CHECK(s.cpl->stability(0).motion == BodyMotion::free);
    CHECK(s.cpl->stability(0).ratio < s.cpl->stability_limit());
    CHECK(s.cpl->stability(0).alpha_body / vol < s.cpl->stability_limit());
    s.run(400);
    const auto p1 = total();
    INFO("avg " << avg << " covered " << s.cpl->stats().covered << " uncovered "
                << s.cpl->stats().uncovered);
    CHECK(s.cpl->stats().covered > 20); // the test exercises covering and uncovering
    for (int a = 0; a < 3; ++a)
      CHECK(std::abs(p1[a] - p0[a]) < 1e-10 * (1 + std::abs(p0[0])));
    // mass_correction spreads the ledger's debt over the fluid (mass_tolerance 1e-6): what is
    // left is at most the tolerance and one step's moving-wall mass of the spinning sphere
    INFO("mass drift " << s.cpl->mass_drift());
    CHECK(std::abs(s.cpl->mass_drift()) < 1e-5);
    CHECK(std::abs(s.cpl->stats().ledger() / s.cpl->stats().mass_initial - s.cpl->mass_drift()) <
          1e-12);
  }
}

// The explicit coupling's guard treats rigid bodies by their motion, not by a node mass: a free
// rigid sphere is judged by its 6 rigid degrees of freedom (6x6 wall response against its mass
// and inertia), a fixed or prescribed one is not judged (the fluid's force does not move it),
// and a too light free one is refused naming the density and the smallest stable mass.
TEST_CASE("coupling guard: rigid bodies are judged by their rigid motion") {
  LbmD3Q19Params fp;
  fp.nx = 16;
  fp.ny = 14;
  fp.nz = 14;
  fp.bottom_wall = fp.top_wall = false;
  const double a = 4.0, vol = 4.0 / 3.0 * std::numbers::pi * a * a * a;
  auto make = [&](RigidSphere::Mode mode, double density, double& ratio, bool& checked) {
    Sim s(fp);
    auto* sph =
        s.add(std::make_unique<RigidSphere>("sphere", std::array<double, 3>{7.3, 6.6, 6.8}, a, 3));
    sph->set_mass(density * vol, 0.4 * density * vol * a * a);
    sph->mode = mode;
    sph->place();
    s.start();
    ratio = s.cpl->stability(0).ratio;
    checked = s.cpl->stability(0).checked;
    // the whole-body criterion is at most the translational one plus the rotational one
    CHECK(s.cpl->stability(0).ratio >= s.cpl->stability(0).alpha_body / (density * vol) * 0.999);
  };
  double ratio = 0;
  bool checked = false;
  make(RigidSphere::Mode::free, 1.0, ratio, checked);
  CHECK(checked);
  CHECK(ratio > 0);
  const double limit = 0.9 * 4.0 / 3.0;
  REQUIRE(ratio < limit);
  // the same sphere, light enough to be unstable: refused, naming the density
  const double light = 0.5 * ratio / limit;
  try {
    make(RigidSphere::Mode::free, light, ratio, checked);
    FAIL("a free rigid sphere of density " << light << " was accepted");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies[0].density");
  }
  // fixed and prescribed spheres of the same (tiny) mass: no criterion, no error
  for (auto mode : {RigidSphere::Mode::pinned, RigidSphere::Mode::prescribed}) {
    CHECK_NOTHROW(make(mode, 1e-6, ratio, checked));
    CHECK_FALSE(checked);
  }
}

TEST_CASE("Couette flow over a plate matches the flat-wall result and gives the wall position") {
  for (double h : {2.5, 2.8, 3.0, 3.3}) {
    const auto r = run_couette(h);
    std::cout << fmt::format("couette plate h = {}: fitted wall {:.6f}, expected {:.2f}, wall "
                             "position error h - wall = {:+.3f}, max dev {:.2e}, {:.2f} s\n",
                             h, r.wall_fit, r.wall_expected, h - r.wall_fit, r.max_dev, r.seconds);
    CHECK(r.wall_fit == Approx(r.wall_expected).margin(1e-6));
    CHECK(r.max_dev < 1e-6);
  }
}

TEST_CASE("drag of a simple cubic sphere array (small): hydrodynamic radius and error") {
  // Dilute case fixes a_h; the denser case is checked with it.
  const auto dilute = run_drag(24, 3.0);
  const double ah = fit_radius(dilute);
  const auto dense = run_drag(10, 3.0);
  const double err = drag_error_with(dense, ah);
  std::cout << fmt::format("drag L=24 a=3: c={:.4f} K={:.4f} K_th={:.4f} a_h={:.4f} ({} steps, "
                           "{:.1f} s)\n",
                           dilute.c, dilute.K, dilute.K_theory, ah, dilute.steps, dilute.seconds);
  std::cout << fmt::format("drag L=10 a=3: c={:.4f} K={:.4f} K_th(a)={:.4f}, error with a_h "
                           "{:+.4f} ({} steps, {:.1f} s)\n",
                           dense.c, dense.K, dense.K_theory, err, dense.steps, dense.seconds);
  CHECK(std::abs(ah - 3.0) < 0.6); // Ladd: a_h - a is a fraction of dx
  CHECK(std::abs(err) < 0.05);
}

TEST_CASE("a rotating sphere across any periodic seam feels the force and torque of the same "
          "sphere inside the box") {
  // Fully periodic box, body force on the fluid, a sphere spinning in place (prescribed, so
  // cells are covered and uncovered): shifted by whole lattice vectors across x = 0, y = 0,
  // z = 0, the far faces and the corner, it must have the interior run's links, solid cells,
  // force and torque (the same arithmetic up to the order of the sums).
  LbmD3Q19Params fp;
  fp.nx = 16;
  fp.ny = 14;
  fp.nz = 12;
  fp.bottom_wall = fp.top_wall = false;
  fp.body_force = {2e-5, -1e-5, 5e-6};
  const std::array<double, 3> c0{8.37, 7.21, 6.13};
  struct Result {
    std::array<double, 3> F{}, T{};
    std::size_t links = 0, solid = 0;
    double drift = 0;
  };
  auto run = [&](std::array<int, 3> d) {
    Sim s(fp);
    const std::array<double, 3> c{c0[0] + d[0], c0[1] + d[1], c0[2] + d[2]};
    auto* sph = s.add(std::make_unique<RigidSphere>("sphere", c, 3.9, 3));
    sph->mode = RigidSphere::Mode::prescribed;
    sph->Omega = {0.004, -0.002, 0.006};
    sph->place();
    s.start();
    s.run(80);
    Result r;
    r.F = s.cpl->body_force(0);
    const NodeSet& n = sph->nodes();
    for (std::size_t i = 0; i < n.size(); ++i) {
      const double x[3] = {n.x[i] - c[0], n.y[i] - c[1], n.z[i] - c[2]};
      r.T[0] += x[1] * n.fz[i] - x[2] * n.fy[i];
      r.T[1] += x[2] * n.fx[i] - x[0] * n.fz[i];
      r.T[2] += x[0] * n.fy[i] - x[1] * n.fx[i];
    }
    r.links = s.cpl->stats().links;
    r.solid = s.cpl->stats().solid_cells;
    r.drift = s.cpl->mass_drift();
    return r;
  };
  const Result in = run({0, 0, 0});
  const double Fn = std::hypot(in.F[0], in.F[1], in.F[2]);
  const double Tn = std::hypot(in.T[0], in.T[1], in.T[2]);
  REQUIRE(Fn > 1e-3);
  REQUIRE(Tn > 1e-3);
  for (const auto& d : std::vector<std::array<int, 3>>{
           {-8, 0, 0}, {0, -7, 0}, {0, 0, -6}, {8, 7, 6}, {-8, -7, -6}}) {
    const Result r = run(d);
    INFO("shift (" << d[0] << ", " << d[1] << ", " << d[2] << "): F " << r.F[0] << " " << r.F[1]
                   << " " << r.F[2] << " (inside " << in.F[0] << " " << in.F[1] << " " << in.F[2]
                   << "), T " << r.T[0] << " " << r.T[1] << " " << r.T[2] << " (inside " << in.T[0]
                   << " " << in.T[1] << " " << in.T[2] << "), drift " << r.drift);
    CHECK(r.links == in.links);
    CHECK(r.solid == in.solid);
    for (int a = 0; a < 3; ++a) {
      CHECK(std::abs(r.F[a] - in.F[a]) < 1e-10 * Fn);
      CHECK(std::abs(r.T[a] - in.T[a]) < 1e-10 * Tn);
    }
    CHECK(std::abs(r.drift - in.drift) < 1e-12);
  }
}

TEST_CASE("a dense sphere array across the periodic seams: the fluid's momentum balance is exact "
          "and the drag is the interior one") {
  // a = 3 in an 8^3 box (c = 0.22, 2 dx between neighbours). Centred at (L - 1)/2 + 0.013 the
  // sphere is interior; at + 1 its solid cells reach the layer z = nz - 1, at + 4 it sits
  // across all three seams. The fluid's momentum changes each step by N_fluid g minus what
  // the links give the sphere, to round-off, and the drag coefficient is the same in all three.
  const auto inside = run_drag(8, 3.0, 0.013);
  for (const double offset : {1.013, 4.013}) {
    const auto r = run_drag(8, 3.0, offset);
    std::cout << fmt::format("drag L=8 a=3 offset {}: K = {:.10f} (interior {:.10f}), imbalance "
                             "{:+.2e}, {} steps\n",
                             offset, r.K, inside.K, r.imbalance, r.steps);
    CHECK(r.solid == inside.solid);
    CHECK(r.steps == inside.steps);
    CHECK(std::abs(r.K / inside.K - 1) < 1e-9);
    CHECK(std::abs(r.imbalance) < 1e-3);
  }
  LbmD3Q19Params fp;
  fp.nx = fp.ny = fp.nz = 8;
  fp.bottom_wall = fp.top_wall = false;
  const double g = 1e-5;
  fp.body_force = {g, 0, 0};
  Sim s(fp);
  s.add(
      std::make_unique<RigidSphere>("sphere", std::array<double, 3>{7.013, 7.013, 7.013}, 3.0, 3));
  s.start();
  auto momentum = [&] {
    double m, px, py, pz;
    s.fluid->totals(m, px, py, pz);
    return std::array<double, 4>{px + s.cpl->momentum_in_transit()[0], py, pz, m};
  };
  const auto p0 = momentum();
  const double nf = double(8 * 8 * 8) - double(s.cpl->stats().solid_cells);
  double applied = 0, worst = 0;
  const int steps = 300;
  for (int n = 1; n <= steps; ++n) {
    s.run(1);
    applied += s.cpl->body_force(0)[0];
    const auto p = momentum();
    // p(n) - p(0) = n g N_fluid - (momentum the sphere took)
    worst = std::max(worst, std::abs(p[0] - p0[0] - n * g * nf + applied) / (n * g * nf));
  }
  std::cout << fmt::format("momentum balance across the seams: worst relative error {:.2e} over "
                           "{} steps, mass change {:+.2e}\n",
                           worst, steps, momentum()[3] / p0[3] - 1);
  CHECK(worst < 1e-10);
  CHECK(std::abs(momentum()[3] / p0[3] - 1) < 1e-12); // round-off of 300 steps
}

TEST_CASE("free sphere in simple shear rotates at gamma/2 and moves with the fluid") {
  // average_two_steps: true gives Omega/(gamma/2) = 1.57 for this light rigid sphere (solid
  // interior, density 1): an open defect of the force averaging, reported, kept visible here.
  for (bool avg : {false, true}) {
    const auto r = run_shear(24, 3.0, 0.02, 3000, avg);
    std::cout << fmt::format("shear n=24 a=3 average_two_steps={}: Omega/(gamma/2) = {:.4f}, "
                             "slip = {:+.2e}, {:.1f} s\n",
                             avg, r.omega_ratio, r.slip, r.seconds);
    CHECK(r.body_ratio < r.body_limit); // rigid-body stability criterion
    CHECK(r.omega_ratio == Approx(1.0).margin(0.05));
    CHECK(std::abs(r.slip) < 0.02);
  }
}

TEST_CASE("two-step averaging smooths the force on a moving sphere, keeps its mean") {
  // A sphere dragged at constant velocity through a periodic box: the force jumps when links
  // appear or vanish. Averaging over two steps halves the step-to-step jumps.
  LbmD3Q19Params fp;
  fp.nx = 24;
  fp.ny = fp.nz = 16;
  fp.bottom_wall = fp.top_wall = false;
  double mean[2], jump[2];
  for (int avg = 0; avg < 2; ++avg) {
    Sim s(fp, coupling::BounceBackParams{.average_two_steps = avg == 1});
    auto* sph = s.add(
        std::make_unique<RigidSphere>("sphere", std::array<double, 3>{8.2, 7.7, 7.4}, 4.0, 3));
    sph->mode = RigidSphere::Mode::prescribed;
    sph->V = {0.01, 0, 0};
    sph->place();
    s.start();
    s.run(300);
    double sum = 0, sj = 0, prev = 0;
    const int n = 400;
    for (int i = 0; i < n; ++i) {
      s.run(1);
      const double f = s.cpl->body_force(0)[0];
      sum += f;
      if (i > 0) sj += std::abs(f - prev);
      prev = f;
    }
    mean[avg] = sum / n;
    jump[avg] = sj / (n - 1);
  }
  std::cout << fmt::format("averaging: mean Fx off {:.4e} on {:.4e}; mean |dF| off {:.3e} on "
                           "{:.3e}\n",
                           mean[0], mean[1], jump[0], jump[1]);
  CHECK(mean[1] == Approx(mean[0]).epsilon(0.02));
  CHECK(jump[1] < 0.75 * jump[0]);
}

TEST_CASE("extreme cases stop with a clear message or run") {
  SECTION("wall velocity beyond the Mach limit") {
    LbmD3Q19Params fp;
    fp.nx = fp.ny = fp.nz = 16;
    fp.bottom_wall = fp.top_wall = false;
    Sim s(fp);
    auto* sph =
        s.add(std::make_unique<RigidSphere>("sphere", std::array<double, 3>{8, 8, 8}, 4.0, 2));
    sph->mode = RigidSphere::Mode::prescribed;
    sph->V = {0.2, 0, 0}; // Ma 0.35: runs
    sph->place();
    s.start();
    s.run(20);
    sph->V = {0.3, 0, 0}; // Ma 0.52 > 0.5
    CHECK_THROWS_AS(s.run(5), NumericalInstability);
  }
  SECTION("sphere placed through the wall") {
    LbmD3Q19Params fp;
    fp.nx = fp.ny = fp.nz = 16;
    Sim s(fp);
    s.add(std::make_unique<RigidSphere>("sphere", std::array<double, 3>{8, 8, 3.0}, 4.0, 2));
    CHECK_THROWS_AS(s.start(), ConfigError);
  }
  SECTION("sphere touching the plate runs") {
    LbmD3Q19Params fp;
    fp.nx = fp.ny = 16;
    fp.nz = 16;
    fp.top_wall_velocity = 0.01;
    Sim s(fp);
    s.add(std::make_unique<Plate>("plate", 17, 17, 2.5));
    s.add(std::make_unique<RigidSphere>("sphere", std::array<double, 3>{8, 8, 6.3}, 4.0, 3));
    s.start();
    s.run(200);
    CHECK(s.fluid->find_non_finite() < 0);
    CHECK(s.cpl->body_links(1) > 0);
  }
  SECTION("crushed shell (material thinner than a link) is detected") {
    LbmD3Q19Params fp;
    fp.nx = fp.ny = fp.nz = 20;
    fp.bottom_wall = fp.top_wall = false;
    Sim s(fp);
    s.add(std::make_unique<RigidSphere>("shell", std::array<double, 3>{10.1, 9.9, 10.2}, 6.0, 3,
                                        5.6));
    CHECK_THROWS_AS(s.start(), NumericalInstability);
  }
}
