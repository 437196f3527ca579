// capsim_bench_adhesion: the `adhesion` benchmark as a standalone executable.
#include <capsim/adhesion/bell.hpp>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

int main(int argc, char **argv) {
  try {
    return capsim::adhesion::run_adhesion_benchmark(std::vector<std::string>(argv + 1, argv + argc),
                                                    std::cout);
  } catch (const std::exception &e) {
    std::cerr << "capsim_bench_adhesion: " << e.what() << '\n';
    return 1;
  }
}
