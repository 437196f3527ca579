// The "solids" benchmark (capsim bench solids, capsim_bench_solids): time per solid step of the
// paper's substrate (72 x 42 x 9) and shell (3 x 642 nodes) for RK4 and velocity Verlet on 1 and
// 2 OpenMP threads, against a D3Q19-sized memory-traffic reference measured in the same
// process: a streaming copy of 19 doubles per cell, read and written, over 70 x 40 x 46 cells.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace capsim::bench {
/// args: --reps N (timed steps per case, default 200), --threads a,b,... (default 1,2).
/// Writes a report to `out`; returns 0, or 2 on bad arguments.
int run_solids_benchmark(const std::vector<std::string>& args, std::ostream& out);
} // namespace capsim::bench
