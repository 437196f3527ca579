# Module lbm_d3q19: D3Q19 BGK lattice-Boltzmann fluid (capsim::lbm_d3q19).
capsim_add_module(lbm_d3q19
  SOURCES src/lbm_d3q19.cpp src/initial_flow.cpp src/benchmark.cpp
  REGISTER register_lbm_d3q19
  HEADERS capsim/fluid/lbm_d3q19.hpp)

# Developer tools, not part of the test suite:
#   capsim_bench_lbm       -- the `capsim bench lbm` benchmark without the driver
#   capsim_lbm_validation  -- writes the validation CSV that tools/plot_validation.py plots
add_executable(capsim_bench_lbm tools/bench_main.cpp)
target_link_libraries(capsim_bench_lbm PRIVATE capsim::lbm_d3q19 capsim_warnings capsim_tuning)
add_executable(capsim_lbm_validation tools/validation_main.cpp)
target_include_directories(capsim_lbm_validation PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
target_link_libraries(capsim_lbm_validation PRIVATE capsim::lbm_d3q19 capsim_warnings capsim_tuning)

if(CAPSIM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
