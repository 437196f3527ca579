# Module coupling_bounce_back: moving linked bounce-back fluid-structure coupling
# (capsim::coupling_bounce_back). The `coupling` benchmark needs a fluid and a shell to run the
# paper's geometry; without lbm_d3q19 and lsm_shell in the build it registers a benchmark that
# says so (a separate source file, no #ifdef).
set(_cbb_sources src/bounce_back.cpp)
set(_cbb_deps "")
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell)
  list(APPEND _cbb_sources src/benchmark.cpp)
  set(_cbb_deps capsim::lbm_d3q19 capsim::lsm_shell)
else()
  list(APPEND _cbb_sources src/benchmark_unavailable.cpp)
endif()
capsim_add_module(coupling_bounce_back
  SOURCES ${_cbb_sources}
  REGISTER register_coupling_bounce_back
  HEADERS capsim/coupling/bounce_back.hpp
  DEPENDS ${_cbb_deps})

# Developer tools (not tests):
#   capsim_bench_coupling       -- `capsim bench coupling` without the driver
#   capsim_coupling_validation  -- prints the validation tables of docs/validation/coupling.md
add_executable(capsim_bench_coupling tools/bench_main.cpp)
target_link_libraries(capsim_bench_coupling PRIVATE capsim::coupling_bounce_back capsim_warnings
                      capsim_tuning)
if(TARGET capsim::lbm_d3q19)
  add_executable(capsim_coupling_validation tools/validation_main.cpp)
  target_include_directories(capsim_coupling_validation PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(capsim_coupling_validation PRIVATE capsim::coupling_bounce_back
                        capsim::lbm_d3q19 capsim_warnings capsim_tuning)
  if(TARGET capsim::lsm_shell)
    target_link_libraries(capsim_coupling_validation PRIVATE capsim::lsm_shell)
  endif()
endif()

if(CAPSIM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
