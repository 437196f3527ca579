// capsim_bench_coupling: the `capsim bench coupling` benchmark as a standalone program.
//   capsim_bench_coupling [--steps N] [--reps N] [--threads N] [--warmup N]
#include <capsim/coupling/bounce_back.hpp>

#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    return capsim::coupling::run_benchmark(args, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "capsim_bench_coupling: " << e.what() << "\n";
    return 1;
  }
}
