// libFuzzer target: the checkpoint reader, behind the checksum. Each input is restored into a
// small system built once (tests/fuzz/checkpoint_scene.yaml: fluid, capsule, substrate,
// coupling, adhesion) with the CRC check off, so that mutations reach the record parser and
// every module's load_state. An input must either restore or throw capsim::Error.
#include <capsim/capsim.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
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
  // One system for all inputs: every load_state overwrites all it reads, so a failed restore
  // leaves nothing the next input depends on (and building per input would be 30x slower).
  static std::unique_ptr<capsim::System> sys = capsim::build_system(scene, registry, capsim::Log{});
  static capsim::Scheduler scheduler(*sys, scene.run);
  static capsim::io::OutputWriter out(scene, dir);
  try {
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    out.restore_bytes(scheduler, bytes, "fuzz input", /*verify_checksum=*/false);
  } catch (const capsim::Error&) {
  }
  return 0;
}
