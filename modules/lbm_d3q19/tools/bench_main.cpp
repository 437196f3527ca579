// capsim_bench_lbm: runs the registered `lbm` benchmark, exactly as `capsim bench lbm` will.
//   capsim_bench_lbm [--json] [--quick] [--steps N] [--reps N]
#include <capsim/core/registry.hpp>
#include <capsim/fluid/lbm_d3q19.hpp>

#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  capsim::Registry registry;
  capsim::modules::register_lbm_d3q19(registry);
  const capsim::BenchmarkInfo* bench = registry.benchmark("lbm");
  if (!bench) {
    std::cerr << "benchmark 'lbm' not registered\n";
    return 1;
  }
  return bench->run(registry, std::vector<std::string>(argv + 1, argv + argc), std::cout);
}
