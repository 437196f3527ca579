// capsim/bench/solids.hpp -- the "solids" benchmark (target capsim::solids_bench; `capsim bench
// solids`, standalone capsim_bench_solids): time per solid step of the paper's substrate
// (72 x 42 x 9) and shell (3 x 642 nodes) for RK4 and velocity Verlet on 1 and 2 OpenMP threads,
// against two references measured in the same process with the same thread count:
//   fluid:  the real D3Q19 step of the paper's 70 x 40 x 46 box (capsim::LbmD3Q19, tau = 1,
//           apply_boundaries + collide_stream) -- the reference the target is stated against;
//   copy:   a pure streaming copy of 19 doubles per cell, read and written, over the same box.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace capsim {
class Registry;
}

namespace capsim::bench {
/// args: --reps N (timed steps per case, default 200), --threads a,b,... (default 1,2).
/// Writes a report to `out`; returns 0, or 2 on bad arguments.
int run_solids_benchmark(const std::vector<std::string>& args, std::ostream& out);
} // namespace capsim::bench

namespace capsim::modules {
/// Registers the benchmark "solids".
void register_solids_bench(Registry& registry);
} // namespace capsim::modules
