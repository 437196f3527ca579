# lsm_substrate: compliant substrate as a simple cubic lattice-spring solid (ElasticBody), plus
# the "solids" benchmark (substrate + shell, so this module links lsm_shell).
if(NOT TARGET capsim_lsm_shell)
  message(FATAL_ERROR "lsm_substrate needs lsm_shell (its solids benchmark times both): "
                      "enable CAPSIM_MODULE_LSM_SHELL")
endif()
capsim_add_module(lsm_substrate
  SOURCES src/lsm_substrate.cpp src/bench_solids.cpp
  REGISTER register_lsm_substrate
  HEADERS capsim/body/lsm_substrate.hpp
  DEPENDS capsim::lsm_shell)
# sqrt without errno lets the spring kernels vectorise (no NaN/errno semantics are relied on).
target_compile_options(capsim_lsm_substrate PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)

# Tools (not tests): the standalone benchmark and the error-vs-run-time study.
add_executable(capsim_bench_solids tools/bench_solids_main.cpp)
target_include_directories(capsim_bench_solids PRIVATE src)
target_link_libraries(capsim_bench_solids PRIVATE capsim::lsm_substrate capsim_warnings capsim_tuning)
target_compile_options(capsim_bench_solids PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)
add_executable(capsim_solids_accuracy tools/solids_accuracy.cpp)
target_link_libraries(capsim_solids_accuracy PRIVATE capsim::lsm_substrate capsim_warnings capsim_tuning)

if(CAPSIM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
