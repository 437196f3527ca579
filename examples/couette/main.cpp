// examples/couette -- a scene built in C++ instead of YAML, run, and checked against theory.
//
// Plane Couette flow: a fluid between a wall at rest (z = -1/2) and a wall moving in x at V
// (z = nz - 1/2). At steady state the velocity is linear, u_x(z) = V (z + 1/2) / nz, and with
// mid-grid bounce-back the lattice Boltzmann solution is exact to round-off (see
// docs/validation/fluid.md). This driver shows the three steps every capsim program takes:
//   1. a Registry with the modules it may use,
//   2. a Scene (here filled with designated initialisers and validated ParamSets),
//   3. build_system + Scheduler::run, then reading the results through the Fluid interface.
// Build it in-tree (target couette_example) or standalone against an installed capsim:
//   cmake -S examples/couette -B build-couette -DCMAKE_PREFIX_PATH=<prefix> && cmake --build
//   build-couette
#include <capsim/capsim.hpp>

#include <cmath>
#include <cstdio>
#include <fmt/format.h>

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 4000;
  try {
    // 1. Registry: every module compiled into libcapsim.
    capsim::Registry registry;
    capsim::register_builtin_modules(registry);

    // 2. Scene: the same validation as a YAML file (a bad value throws ConfigError here).
    const auto& lbm = registry.fluid("lbm_d3q19");
    const double V = 1e-3;
    capsim::Scene scene;
    scene.run.steps = steps;
    scene.fluid = capsim::ModuleSpec{.name = "fluid",
                                     .model = "lbm_d3q19",
                                     .key_path = "fluid",
                                     .params = capsim::ParamSet::from(lbm.schema,
                                                                      {{"nx", std::int64_t(4)},
                                                                       {"ny", std::int64_t(4)},
                                                                       {"nz", std::int64_t(16)},
                                                                       {"tau", 0.8},
                                                                       {"top_wall_velocity", V}},
                                                                      "fluid")};

    // 3. Build only what the scene names (here: the fluid), then run.
    auto system = capsim::build_system(scene, registry, capsim::Log{});
    capsim::Scheduler scheduler(*system, scene.run);
    scheduler.run(scene.run.steps);

    // Read the velocity profile through the interface and compare with the exact solution.
    const auto grid = system->fluid->extent();
    const auto fields = system->fluid->fields();
    double max_err = 0;
    for (int z = 0; z < grid.nz; ++z) {
      const double exact = V * (z + 0.5) / grid.nz;
      const double u = fields.ux[std::size_t(grid.index(0, 0, z))];
      max_err = std::fmax(max_err, std::fabs(u - exact) / V);
    }
    std::printf(
        "%s",
        fmt::format("Couette flow after {} steps: max |u - u_exact| / V = {:.3e} ({:.3f} s)\n",
                    steps, max_err, scheduler.total_seconds())
            .c_str());
    // Converged long runs reach round-off; a short run is still relaxing.
    return max_err < 1e-2 ? 0 : 1;
  } catch (const capsim::Error& e) {
    std::fprintf(stderr, "couette: %s\n", e.what());
    return 2;
  }
}
