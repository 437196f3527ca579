// Unit tests of the Morse adhesion: the potential against its formula, both cut-off
// treatments, parameter checks, registration, a single pair's forces.
#include "point_body.hpp"
#include <capsim/adhesion/morse.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <catch2/catch.hpp>

#include <cmath>

using namespace capsim;
using namespace capsim::adhesion;

TEST_CASE("Morse potential: formula, minimum, cut-off treatments") {
  MorseParams p{};
  const MorsePotential raw(p);
  // U(r) = D[(1 - e)^2 - 1], e = exp(-(r - r0)/lambda).
  for (double r : {0.5, 1.5, 2.0, 2.3, 3.0}) {
    const double e = std::exp(-(r - p.r0) / p.lambda);
    CHECK(raw.raw_energy(r) == Approx(p.D * ((1 - e) * (1 - e) - 1)).epsilon(1e-13));
    const double h = 1e-6;
    CHECK(raw.raw_force(r) == Approx(-(raw.raw_energy(r + h) - raw.raw_energy(r - h)) / (2 * h))
                                  .epsilon(1e-7)
                                  .margin(1e-8 * p.D / p.lambda));
  }
  CHECK(raw.raw_energy(p.r0) == Approx(-p.D));
  CHECK(raw.raw_force(p.r0) == 0.0);
  // Curvature at r0: 2D/lambda^2 = the Bell kappa 3e-7 with the defaults.
  CHECK(2 * p.D / (p.lambda * p.lambda) == Approx(3e-7));

  // shift_energy: U(r_cut^-) -> 0, force jumps by -U'(r_cut) (documented 0.072 D/dx).
  const MorsePotential se(p);
  CHECK(se.energy(p.r_cut * (1 - 1e-12)) == Approx(0.0).margin(1e-10 * p.D));
  CHECK(se.energy(p.r_cut) == 0.0);
  CHECK(se.force(p.r_cut) == 0.0);
  CHECK(std::abs(se.force_jump()) / p.D == Approx(0.0719).epsilon(1e-3));
  CHECK(se.force(p.r_cut * (1 - 1e-12)) == Approx(se.force_jump()).epsilon(1e-9));

  // shift_force: energy and force continuous; well shallower by 0.18 D.
  p.shift_force = true;
  const MorsePotential sf(p);
  CHECK(sf.energy(p.r_cut * (1 - 1e-12)) == Approx(0.0).margin(1e-10 * p.D));
  CHECK(sf.force(p.r_cut * (1 - 1e-12)) == Approx(0.0).margin(1e-10 * p.D));
  CHECK(sf.force_jump() == 0.0);
  CHECK((sf.energy(p.r0) - raw.raw_energy(p.r0)) / p.D == Approx(0.180).epsilon(2e-3));
  for (double r : {0.7, 2.2, 3.5}) {
    const double h = 1e-6;
    CHECK(sf.force(r) == Approx(-(sf.energy(r + h) - sf.energy(r - h)) / (2 * h))
                             .epsilon(1e-7)
                             .margin(1e-8 * p.D / p.lambda));
  }
  // Overlapping nodes: capped exponent, finite.
  MorseParams tight{};
  tight.lambda = 1e-3;
  const MorsePotential t(tight);
  CHECK(std::isfinite(t.energy(0.0)));
  CHECK(std::isfinite(t.force(0.0)));
}

TEST_CASE("Morse parameters: r_cut must exceed r0, errors name the key") {
  MorseParams p{};
  p.r_cut = 1.5;
  try {
    MorseAdhesion m(p, "adhesion[1]");
    FAIL("no ConfigError");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "adhesion[1].r_cut");
  }
  p = MorseParams{};
  p.lambda = -1;
  CHECK_THROWS_AS(MorseAdhesion(p), ConfigError);
  const Schema& s = MorseParams::schema();
  CHECK_THROWS_AS(ParamSet::from(s, {{"cutoff", std::string("smooth")}}), ConfigError);
  CHECK(MorseParams::from(ParamSet::from(s, {{"cutoff", std::string("shift_force")}})).shift_force);
}

TEST_CASE("Morse: a single pair, registration, observables") {
  Registry reg;
  modules::register_adhesion_morse(reg);
  const auto& info = reg.adhesion("morse");
  const BuildContext ctx{"adhesion[0]", "adhesion[0]", nullptr, 1, 1, nullptr};
  auto model = info.create(ParamSet::from(info.schema, {}), ctx);
  PointBody a("capsule"), b("substrate");
  a.add(1, 2, 3.0 + 2.6);
  b.add(1, 2, 3.0);
  b.add(1, 2 + 10, 3.0); // out of range
  model->bind(a, b);
  const StepInfo step{0, 1.0, 1};
  model->compute_forces(step);
  model->apply_topology(step);
  const MorsePotential pot{MorseParams{}};
  CHECK(a.nodes().fz[0] == Approx(pot.force(2.6)).epsilon(1e-14));
  CHECK(b.nodes().fz[0] == Approx(-pot.force(2.6)).epsilon(1e-14));
  CHECK(b.nodes().fz[1] == 0.0);
  CHECK(a.nodes().fz[0] < 0); // attractive beyond r0
  CHECK(model->energy() == Approx(pot.energy(2.6)));
  Observables obs;
  model->observe(obs);
  CHECK(obs.names().at(0) == "pairs_in_range");
  CHECK(obs.values().at(0) == 1.0);
  GroupReport rep;
  model->report(rep, Units::paper());
  CHECK_FALSE(rep.has_warnings());
}

namespace {
PeriodicBox morse_box(double lx, double ly) {
  PeriodicBox b;
  b.length[0] = lx;
  b.length[1] = ly;
  return b;
}
struct MorseRun {
  std::vector<double> fa, fb;
  double energy = 0, pairs = 0;
};
// One step of the default Morse model between a few capsule nodes at (x, y) + offsets and a
// substrate of nx x ny nodes spaced 1 dx from -0.5, in `box`.
MorseRun morse_step(double x, double y, int nx, int ny, const PeriodicBox& box) {
  MorseAdhesion model{MorseParams{}};
  PointBody a("capsule"), b("substrate");
  for (int k = 0; k < 5; ++k)
    a.add(x + 0.7 * k, y - 0.4 * k, 2.3 + 0.2 * k);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      b.add(-0.5 + i, -0.5 + j, 0.0);
  model.set_period(box);
  model.bind(a, b);
  const StepInfo step{0, 1.0, 1};
  model.compute_forces(step);
  MorseRun out;
  for (std::size_t i = 0; i < a.nodes().size(); ++i)
    out.fa.insert(out.fa.end(), {a.nodes().fx[i], a.nodes().fy[i], a.nodes().fz[i]});
  for (std::size_t i = 0; i < b.nodes().size(); ++i)
    out.fb.insert(out.fb.end(), {b.nodes().fx[i], b.nodes().fy[i], b.nodes().fz[i]});
  out.energy = model.energy();
  Observables obs;
  model.observe(obs);
  out.pairs = obs.values().at(0);
  return out;
}
} // namespace

TEST_CASE("Morse in a periodic box: a pair across the seam, one period away, each site once") {
  // A pair across the x seam of a 50-wide box: the minimum image (dx = -0.5) acts.
  {
    MorseAdhesion model{MorseParams{}};
    PointBody a("capsule"), b("substrate");
    a.add(49.8, 5.0, 2.5);
    b.add(0.3, 5.0, 0.0);
    model.set_period(morse_box(50, 32));
    model.bind(a, b);
    model.compute_forces(StepInfo{0, 1.0, 1});
    const double dx = -0.5, dz = 2.5, r = std::hypot(dx, dz);
    const MorsePotential pot{MorseParams{}};
    CHECK(pot.force(r) < 0); // attractive: the capsule node is pulled towards +x, over the seam
    CHECK(a.nodes().fx[0] == Approx(pot.force(r) * dx / r).epsilon(1e-12));
    CHECK(a.nodes().fx[0] > 0);
    CHECK(b.nodes().fx[0] == Approx(-pot.force(r) * dx / r).epsilon(1e-12));
    CHECK(model.energy() == Approx(pot.energy(r)).epsilon(1e-12));
  }
  // 52 x 34 substrate nodes over a 50 x 32 period.
  const PeriodicBox box = morse_box(50, 32);
  const MorseRun interior = morse_step(21.1, 16.2, 52, 34, box);
  REQUIRE(interior.pairs > 30);
  for (const auto& [x, y] : {std::pair{48.1, 16.2}, std::pair{71.1, 16.2}, std::pair{-0.9, 0.2},
                             std::pair{46.1, -15.8}}) {
    INFO("capsule at " << x << ", " << y);
    CHECK(morse_step(x, y, 52, 34, box).pairs == interior.pairs); // each site once
  }
  // One period away: the same forces and energy.
  const MorseRun seam = morse_step(48.1, 31.2, 52, 34, box);
  const MorseRun moved = morse_step(48.1 + 50, 31.2 - 32, 52, 34, box);
  CHECK(moved.pairs == seam.pairs);
  CHECK(moved.energy == Approx(seam.energy).epsilon(1e-10));
  for (std::size_t k = 0; k < seam.fa.size(); ++k)
    CHECK(moved.fa[k] == Approx(seam.fa[k]).margin(1e-16));
  for (std::size_t k = 0; k < seam.fb.size(); ++k)
    CHECK(moved.fb[k] == Approx(seam.fb[k]).margin(1e-16));
  // Without a period: plain distances, the substrate's free edge.
  CHECK(morse_step(49.1, 16.2, 52, 34, PeriodicBox{}).pairs < interior.pairs);
}
