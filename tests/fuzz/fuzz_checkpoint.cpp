// libFuzzer target: the checkpoint reader, behind the checksum. Each input is restored into a
// freshly built small system (tests/fuzz/checkpoint_scene.yaml: fluid, capsule, substrate,
// coupling, adhesion) with the CRC check off, so that mutations reach the record parser and
// every module's load_state. An input must either restore or throw capsim::Error.
#include <capsim/capsim.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <unistd.h>

#ifndef CAPSIM_FUZZ_SCENE
#error "CAPSIM_FUZZ_SCENE must name the scene file"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const capsim::Registry registry = [] {
    capsim::Registry r;
    capsim::register_builtin_modules(r);
    return r;
  }();
  static const std::string dir =
      (std::filesystem::temp_directory_path() / ("capsim_fuzz_" + std::to_string(::getpid())))
          .string();
  static const capsim::Scene scene = [] {
    capsim::Scene s = capsim::load_scene_file(CAPSIM_FUZZ_SCENE, registry);
    s.output.dir = dir;
    s.output.timeseries_interval = 0;
    return s;
  }();
  try {
    auto sys = capsim::build_system(scene, registry, capsim::Log{});
    capsim::Scheduler scheduler(*sys, scene.run);
    capsim::io::OutputWriter out(scene, dir);
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    out.restore_bytes(scheduler, bytes, "fuzz input", /*verify_checksum=*/false);
  } catch (const capsim::Error&) {
  }
  return 0;
}
