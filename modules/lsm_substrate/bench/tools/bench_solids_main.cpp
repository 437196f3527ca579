// capsim_bench_solids: the "solids" benchmark as a standalone program (no driver needed). It
// registers every module of this build (the generated builtin list), exactly as the driver
// does, so the benchmark finds the bodies and the fluid it builds through the registry.
//   build/modules/lsm_substrate/capsim_bench_solids [--steps N] [--reps N] [--threads 1,2] [--json]
#include <capsim/core/registry.hpp>
#include <capsim/modules.hpp>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  try {
    capsim::Registry registry;
    capsim::register_builtin_modules(registry);
    const capsim::BenchmarkInfo* bench = registry.benchmark("solids");
    if (!bench) {
      std::cerr << "capsim_bench_solids: benchmark 'solids' not registered\n";
      return 1;
    }
    return bench->run(registry, std::vector<std::string>(argv + 1, argv + argc), std::cout);
  } catch (const std::exception& e) {
    std::cerr << "capsim_bench_solids: " << e.what() << "\n";
    return 1;
  }
}
