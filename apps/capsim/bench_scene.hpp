// `capsim bench scene SCENE.yaml`: the time per step of a whole scene, in all and per phase,
// against the in-place copy bound of the scene's lattice measured in the same process.
#pragma once

#include <capsim/core/registry.hpp>

#include <ostream>
#include <string>
#include <vector>

/// The benchmark's entry (registered as "scene" by the driver). Returns an exit code.
int run_scene_benchmark(const capsim::Registry& registry, const std::vector<std::string>& args,
                        std::ostream& out);
