// Adhesion across the periodic seams of the fluid box, at the scene level: build_system passes
// the fluid's period to the adhesion, so a capsule carried across a seam keeps as many bonds
// (every candidate pair bonded, k_on = k_off = 0: deterministic; the capsule's centre is off
// the lattice's symmetry points, so that no pair lies within round-off of r_cut) as it has in the
// interior, and a substrate wider than the period anchors each site once. A solids-only scene (no
// fluid, nothing periodic) keeps plain distances: the substrate's free edge.
#include <capsim/adhesion/bell.hpp>
#include <capsim/capsim.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <set>
#include <string>
#include <tuple>
#include <vector>

using namespace capsim;

namespace {
// A 16 x 14 box and an 18 x 16 substrate from -0.5 (two rows of images along x and y).
std::string scene(bool with_fluid) {
  std::string s = R"(
run: {steps: 10, seed: 3}
bodies:
  - {name: capsule, model: lsm_shell, center: [8.13, 7.29, 6.0], radius: 3.5, layers: 2,
     layer_spacing: 1.5, subdivisions: 2, k: 0.05, mass: 3.0}
  - {name: substrate, model: lsm_substrate, nx: 18, ny: 16, nz: 3, origin: [-0.5, -0.5, -0.5],
     k: 0.01}
adhesion:
  - {name: glue, model: bell, between: [capsule, substrate], k_on: 0, k_off: 0}
)";
  if (with_fluid)
    s += "fluid: {model: lbm_d3q19, nx: 16, ny: 14, nz: 12, tau: 1.0}\n"
         "coupling: {model: bounce_back}\n";
  return s;
}

struct Rolled {
  std::vector<std::size_t> bonds; // bond count after each whole-dx shift along x
  bool distinct_sites = true;     // no two bonds of a capsule node anchor at images of one site
};

Rolled roll(bool with_fluid, int shifts, double dy) {
  Registry reg;
  register_builtin_modules(reg);
  auto sys = build_system(load_scene_string(scene(with_fluid), reg), reg, Log{});
  auto* bell = dynamic_cast<adhesion::BellAdhesion*>(sys->adhesion.at(0).get());
  REQUIRE(bell);
  NodeSet& cap = sys->body("capsule")->nodes();
  const NodeSet& sub = sys->body("substrate")->nodes();
  for (std::size_t i = 0; i < cap.size(); ++i)
    cap.y[i] += dy;
  const std::vector<double> x0 = cap.x;
  Rolled out;
  for (int k = 0; k <= shifts; ++k) {
    for (std::size_t i = 0; i < cap.size(); ++i)
      cap.x[i] = x0[i] + k;
    bell->form_all_bonds();
    out.bonds.push_back(bell->bond_count());
    std::set<std::tuple<std::int32_t, long, long>> seen;
    for (std::size_t b = 0; b < bell->bond_count(); ++b) {
      const auto j = std::size_t(bell->bond_nodes_b()[b]);
      const long sx = std::lround(sub.x[j] + 0.5) % 16, sy = std::lround(sub.y[j] + 0.5) % 14;
      if (!seen.insert({bell->bond_nodes_a()[b], sx, sy}).second) out.distinct_sites = false;
    }
    // One step of the scene's adhesion through the interface (forces, no topology change).
    const StepInfo step{k, 1.0, 1};
    for (auto* body : {sys->body("capsule"), sys->body("substrate")})
      body->nodes().clear_forces();
    sys->adhesion[0]->compute_forces(step);
    sys->adhesion[0]->apply_topology(step);
    REQUIRE(bell->bond_count() == out.bonds.back());
  }
  return out;
}
} // namespace

TEST_CASE("a capsule carried across the periodic seams keeps its bond count",
          "[integration][adhesion]") {
  // A full period (16 dx) along x, at the middle of y and across the y seam.
  for (const double dy : {0.0, 6.5}) {
    INFO("capsule centre y = " << 7.29 + dy);
    const Rolled r = roll(true, 16, dy);
    REQUIRE(r.bonds.front() > 50);
    for (std::size_t k = 0; k < r.bonds.size(); ++k) {
      INFO("shift " << k << " dx");
      CHECK(r.bonds[k] == r.bonds.front());
    }
    CHECK(r.distinct_sites);
  }
}

TEST_CASE("a solids-only scene keeps plain distances (no period without a fluid)",
          "[integration][adhesion]") {
  const Rolled r = roll(false, 8, 0.0);
  REQUIRE(r.bonds.front() > 50);
  CHECK(r.bonds.back() < r.bonds.front()); // centre at x = 16.13: over the substrate's free edge
}
