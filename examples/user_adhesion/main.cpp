// examples/user_adhesion -- register your own adhesion model with one call and run it from YAML.
//
//   user_adhesion SCENE.yaml [OUT_DIR]
//
// The whole difference from the stock `capsim` driver is the line marked (*): after it, the
// scene can say `model: soft_glue` exactly as it would say `model: bell` or `model: morse`,
// with the same validation of its parameters.
#include "soft_glue.hpp"

#include <capsim/capsim.hpp>

#include <fmt/format.h>
#include <iostream>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: user_adhesion SCENE.yaml [OUT_DIR]\n";
    return 2;
  }
  try {
    capsim::Registry registry;
    capsim::register_builtin_modules(registry);
    example::register_soft_glue(registry); // (*) the one call

    std::vector<std::string> sets;
    if (argc > 2) sets.push_back(std::string("output.dir=") + argv[2]);
    const capsim::Scene scene = capsim::load_scene_file(argv[1], registry, sets);
    auto system = capsim::build_system(scene, registry, capsim::Log{});
    capsim::Scheduler scheduler(*system, scene.run);
    capsim::io::OutputWriter output(scene, scene.output.dir);
    scheduler.run(scene.run.steps, &output);
    const auto& capsule = *system->bodies.front();
    std::cout << fmt::format(
        "soft_glue: {} steps, adhesion energy {:.4g}, capsule at z = {:.3f}; outputs in {}/\n",
        scheduler.completed_steps(), system->adhesion.front()->energy(),
        [&] {
          double z = 0;
          for (double v : capsule.nodes().z)
            z += v;
          return z / double(capsule.nodes().size());
        }(),
        scene.output.dir);
    return 0;
  } catch (const capsim::ConfigError& e) {
    std::cerr << "user_adhesion: error in input: " << e.what() << "\n";
    return 2;
  } catch (const capsim::Error& e) {
    std::cerr << "user_adhesion: " << e.what() << "\n";
    return 3;
  }
}
