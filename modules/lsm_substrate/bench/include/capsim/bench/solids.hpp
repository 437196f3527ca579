// capsim/bench/solids.hpp -- the "solids" benchmark (target capsim::solids_bench; `capsim bench
// solids`, standalone capsim_bench_solids): time per solid step of the paper's substrate
// (72 x 42 x 9) and shell (3 x 642 nodes) for RK4 and velocity Verlet, against two references
// measured in the same process with the same thread count, after each repetition:
//   fluid:  the real D3Q19 step of the paper's 70 x 40 x 46 box (lbm_d3q19, tau = 1,
//           apply_boundaries + collide_stream) -- the reference the target is stated against;
//   bound:  the in-place copy bound of the same lattice (capsim/core/bandwidth.hpp: one array,
//           19 doubles read + 19 written per cell, 304 B/cell).
// The report (capsim/core/bench_report.hpp) has one line per case (rk4/substrate, rk4/shell,
// rk4/total, verlet/... at each thread count), or one JSON object with --json.
// The bodies and the fluid are built through the factories of the registry the benchmark runs
// from (lsm_substrate, lsm_shell, lbm_d3q19), so the library links no module.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace capsim {
class Registry;
}

namespace capsim::bench {
/// args: --steps N (solid steps per repetition, default 1), --reps N (repetitions, default
/// 200), --threads N or a,b,... (default: OMP_NUM_THREADS when set, else 1 and 2), --json,
/// --help. Writes the report to `out`; returns 0, 2 on bad arguments or when `registry` lacks
/// one of the three modules.
int run_solids_benchmark(const Registry& registry, const std::vector<std::string>& args,
                         std::ostream& out);
} // namespace capsim::bench

namespace capsim::modules {
/// Registers the benchmark "solids".
void register_solids_bench(Registry& registry);
} // namespace capsim::modules
