# libFuzzer targets (clang only): the scene loader and the checkpoint reader. Build with the
# `fuzz` preset and run them with tools/fuzz.sh SECONDS (the opt-in CI step: .ci/fuzz).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CAPSIM_BUILD_FUZZERS needs clang (cmake --preset fuzz)")
endif()
foreach(_f fuzz_scene_loader fuzz_checkpoint)
  add_executable(${_f} ${_f}.cpp)
  target_link_libraries(${_f} PRIVATE capsim::builtin capsim_warnings)
  target_compile_options(${_f} PRIVATE -fsanitize=fuzzer)
  target_link_options(${_f} PRIVATE -fsanitize=fuzzer)
endforeach()
target_compile_definitions(fuzz_checkpoint PRIVATE
  CAPSIM_FUZZ_SCENE="${CMAKE_CURRENT_SOURCE_DIR}/checkpoint_scene.yaml")
