// "Leave out what a scene does not need": a scene builds only the modules it names, and
// allocates nothing for the others. Every allocation made while building is counted by a
// replacement of the global operator new in this test executable.
#include <capsim/capsim.hpp>

#include "alloc_counter.hpp"

#include <catch2/catch.hpp>

namespace {
auto& g_bytes = capsim::test::g_alloc_bytes;
auto& g_counting = capsim::test::g_alloc_enabled;
// Allocation sizes are checked only where the counter works (not under AddressSanitizer).
bool counted() {
  return capsim::test::alloc_counting();
}
} // namespace

using namespace capsim;

namespace {
const Registry& registry() {
  static const Registry r = [] {
    Registry x;
    register_builtin_modules(x);
    return x;
  }();
  return r;
}

struct Built {
  std::unique_ptr<System> system;
  std::size_t bytes;
};
Built build(const std::string& yaml) {
  const Scene scene = load_scene_string(yaml, registry());
  g_counting = false;
  g_counting = false;
  g_bytes = 0;
  g_counting = true;
  auto sys = build_system(scene, registry(), Log{});
  g_counting = false;
  return {std::move(sys), g_bytes.load()};
}
} // namespace

TEST_CASE("a fluid-only scene builds the fluid and nothing else", "[leave-out]") {
  const auto b = build("fluid: {model: lbm_d3q19, nx: 32, ny: 24, nz: 20}");
  REQUIRE(b.system->fluid);
  CHECK(b.system->bodies.empty());
  CHECK(!b.system->coupling);
  CHECK(b.system->adhesion.empty());
  CHECK(b.system->links.size() == 0);
  const std::size_t fluid = b.system->fluid->memory_bytes();
  INFO("allocated while building: " << b.bytes << " bytes; fluid arrays: " << fluid);
  // Everything allocated is the fluid's own arrays plus bookkeeping of a few kilobytes.
  if (counted()) {
    CHECK(b.bytes >= fluid);
    CHECK(b.bytes < fluid + 16384);
  }
}

TEST_CASE("a solids-only scene builds no fluid and no coupling", "[leave-out]") {
  const auto b = build(R"(
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 12, 9.5], radius: 6.0, subdivisions: 2}
  - {name: substrate, model: lsm_substrate, nx: 24, ny: 24, nz: 4}
adhesion:
  - {model: bell, between: [capsule, substrate]}
)");
  CHECK(!b.system->fluid);
  CHECK(!b.system->coupling);
  REQUIRE(b.system->bodies.size() == 2);
  REQUIRE(b.system->adhesion.size() == 1);
  std::size_t modules = 0;
  for (const auto& body : b.system->bodies)
    modules += body->memory_bytes();
  for (const auto& a : b.system->adhesion)
    modules += a->memory_bytes();
  INFO("allocated while building: " << b.bytes << " bytes; module arrays: " << modules);
  // No fluid-sized allocation: the 24x24x4 bodies' arrays and bookkeeping only (a fluid for
  // this box would be 19 x 2 lattices of 8-byte values per cell).
  if (counted()) CHECK(b.bytes < 2 * modules + 65536);
  // And running it steps only the solids.
  Scheduler s(*b.system, RunConfig{});
  s.run(5);
  CHECK(s.phase_seconds()[int(Phase::fluid_collide_stream)] < 1e-3);
}

TEST_CASE("an empty scene builds nothing and runs", "[leave-out]") {
  const auto b = build("run: {steps: 3}");
  CHECK(!b.system->fluid);
  CHECK(b.system->bodies.empty());
  if (counted()) CHECK(b.bytes < 4096);
  Scheduler s(*b.system, RunConfig{});
  s.run(3);
  CHECK(s.completed_steps() == 3);
}
