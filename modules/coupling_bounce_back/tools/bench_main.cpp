// capsim_bench_coupling: the `capsim bench coupling` benchmark as a standalone program. It
// registers every module of this build (the generated builtin list), exactly as the driver
// does, so the benchmark finds the fluid and the shell it builds through the registry.
//   capsim_bench_coupling [--steps N] [--reps N] [--threads N] [--warmup N] [--static] [--json]
//                         [--frozen] [--hash N]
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
    const capsim::BenchmarkInfo* bench = registry.benchmark("coupling");
    if (!bench) {
      std::cerr << "capsim_bench_coupling: benchmark 'coupling' not registered\n";
      return 1;
    }
    return bench->run(registry, std::vector<std::string>(argv + 1, argv + argc), std::cout);
  } catch (const std::exception& e) {
    std::cerr << "capsim_bench_coupling: " << e.what() << "\n";
    return 1;
  }
}
