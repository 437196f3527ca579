// examples/pull_off -- the comparison-study example: the same capsule pressed onto the same
// substrate and pulled off by the same ramped load, once with Bell bonds and once with Morse
// adhesion. Solids only: the scenes have no fluid section, so no fluid is built.
//
//   pull_off OUT_DIR SCENE.yaml [SCENE.yaml ...] [--set key=value ...]
//
// Each scene runs into OUT_DIR/<scene file stem>/ (timeseries.csv, summary.json, ...). Plot:
//   /usr/bin/python3 examples/pull_off/plot.py OUT_DIR
// What to copy from here: (1) register the builtin modules, (2) register your own model with
// one call (register_ramp_pull, in ramp_pull.hpp), (3) load, build, run each scene with the
// standard OutputWriter, and compare runs that differ in one key only.
#include "ramp_pull.hpp"

#include <capsim/capsim.hpp>

#include <filesystem>
#include <fmt/format.h>
#include <iostream>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: pull_off OUT_DIR SCENE.yaml [SCENE.yaml ...] [--set key=value ...]\n";
    return 2;
  }
  const std::string out_dir = argv[1];
  std::vector<std::string> scenes, sets;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--set" && i + 1 < argc)
      sets.push_back(argv[++i]);
    else
      scenes.push_back(a);
  }
  try {
    capsim::Registry registry;
    capsim::register_builtin_modules(registry);
    example::register_ramp_pull(registry); // the user-defined model: one call

    for (const auto& file : scenes) {
      const std::string name = std::filesystem::path(file).stem().string();
      auto overrides = sets;
      overrides.push_back("output.dir=" + out_dir + "/" + name);
      const capsim::Scene scene = capsim::load_scene_file(file, registry, overrides);
      auto system = capsim::build_system(scene, registry, capsim::Log{});
      capsim::Scheduler scheduler(*system, scene.run);
      capsim::io::OutputWriter output(scene, scene.output.dir);
      scheduler.run(scene.run.steps, &output);
      std::cout << fmt::format("{}: {} steps in {:.2f} s -> {}/\n", name,
                               scheduler.completed_steps(), scheduler.total_seconds(),
                               scene.output.dir);
    }
    std::cout << fmt::format("plot: /usr/bin/python3 examples/pull_off/plot.py {}\n", out_dir);
    return 0;
  } catch (const capsim::ConfigError& e) {
    std::cerr << "pull_off: error in input: " << e.what() << "\n";
    return 2;
  } catch (const capsim::Error& e) {
    std::cerr << "pull_off: " << e.what() << "\n";
    return 3;
  }
}
