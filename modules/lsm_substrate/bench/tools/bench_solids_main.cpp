// capsim_bench_solids: the "solids" benchmark as a standalone program (no driver needed).
//   build/modules/lsm_substrate/capsim_bench_solids [--reps N] [--threads 1,2]
#include <capsim/bench/solids.hpp>

#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    return capsim::bench::run_solids_benchmark(args, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "capsim_bench_solids: " << e.what() << "\n";
    return 1;
  }
}
