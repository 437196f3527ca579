// `capsim calibrate shell SCENE.yaml`: the measured elastic moduli of a scene's lsm_shell body
// (capsim/body/lsm_shell_calibration.hpp; docs/validation/shell_moduli.md). The measurement
// is the library's; this verb only loads the scene and prints.
#pragma once

#include <capsim/core/registry.hpp>

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

struct CalibrateOptions {
  std::string what;              ///< "shell"
  std::string scene;             ///< the scene file
  std::string body;              ///< --body NAME (empty: the scene's only lsm_shell)
  std::vector<std::string> sets; ///< --set key.path=value
  double amplitude = 1.0e-4;     ///< --amplitude: strain scale of the first load
  double tolerance = 1.0e-10;    ///< --tolerance: residual force / largest load force
  bool json = false;             ///< --json: one JSON object on stdout
};

/// Adds the `calibrate` subcommand, its arguments stored in `o`.
void add_calibrate_command(CLI::App& app, CalibrateOptions& o);

/// Runs it; returns the exit code (0, or 3 when the relaxation or the fit fails numerically,
/// with the reason on stderr). Throws capsim errors for bad input (a scene without a shell
/// names `bodies`, an unknown --body names `--body`).
int run_calibrate_command(const capsim::Registry& registry, const CalibrateOptions& o);
