// capsim_bench_adhesion: the `adhesion` benchmark as a standalone executable. It registers
// every module of this build (the generated builtin list), so the benchmark times the real
// fluid step whenever lbm_d3q19 is built, exactly as `capsim bench adhesion` does.
#include <capsim/modules.hpp>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  try {
    capsim::Registry registry;
    capsim::register_builtin_modules(registry);
    const capsim::BenchmarkInfo* b = registry.benchmark("adhesion");
    if (!b) {
      std::cerr << "capsim_bench_adhesion: benchmark 'adhesion' not registered\n";
      return 1;
    }
    return b->run(registry, std::vector<std::string>(argv + 1, argv + argc), std::cout);
  } catch (const std::exception& e) {
    std::cerr << "capsim_bench_adhesion: " << e.what() << '\n';
    return 1;
  }
}
