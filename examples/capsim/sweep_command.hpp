// `capsim sweep`: runs the runs of a sweep file (capsim/io/sweep.hpp) as child processes of
// this driver, at most `workers` at a time, and aggregates their results (docs/sweep.md).
#pragma once

#include <capsim/core/registry.hpp>

#include <string>

struct SweepOptions {
  std::string file;       ///< the sweep file
  std::string self;       ///< this executable (children are `self run ...`)
  long long workers = -1; ///< --workers (-1: the sweep file's)
  long long only = -1;    ///< --only ID (-1: every run)
  bool aggregate = false; ///< --aggregate: only re-aggregate
  bool slurm = false;     ///< --slurm: only write the job-array script
  bool plot = false;      ///< --plot: call capsim-plot-sweep after aggregating
  std::string time;       ///< --time for the Slurm script
};

/// Returns the driver's exit code: 0 all runs completed, 5 stopped by SIGINT/SIGTERM (re-run
/// to continue), else the exit code of the first failed run. Throws capsim errors.
int run_sweep_command(const capsim::Registry& registry, const SweepOptions& options);
