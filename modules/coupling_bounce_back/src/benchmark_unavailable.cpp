// benchmark_unavailable.cpp -- the `coupling` benchmark when the build lacks lbm_d3q19 or
// lsm_shell (the paper's geometry needs both).
#include <capsim/coupling/bounce_back.hpp>

#include <ostream>

namespace capsim::coupling {
int run_benchmark(const std::vector<std::string>&, std::ostream& out) {
  out << "capsim bench coupling: this build has no lbm_d3q19 or lsm_shell module; enable both "
         "(CAPSIM_MODULE_LBM_D3Q19, CAPSIM_MODULE_LSM_SHELL) to run it\n";
  return 2;
}
} // namespace capsim::coupling
