// libFuzzer target: the scene loader. Any input must either load or throw capsim::Error (a
// ConfigError naming the key); anything else escaping -- another exception, a crash, a leak,
// undefined behaviour, a huge allocation -- is a bug the fuzzer reports.
#include <capsim/capsim.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const capsim::Registry registry = [] {
    capsim::Registry r;
    capsim::register_builtin_modules(r);
    return r;
  }();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const capsim::Scene scene = capsim::load_scene_string(text, registry);
    (void)capsim::estimate_memory(scene, registry);
    (void)capsim::to_yaml(scene);
  } catch (const capsim::Error&) {
  }
  return 0;
}
