# solids_bench: the "solids" benchmark (`capsim bench solids`, capsim_bench_solids): one solid
# step of the paper's substrate + shell against the real D3Q19 fluid step of the paper's box,
# measured in the same process. Registered through the module mechanism (folder solids_bench,
# function register_solids_bench), built only when all three modules it times are enabled, so
# that lsm_substrate and lsm_shell stay switchable independently.
if(TARGET capsim::lsm_shell AND TARGET capsim::lbm_d3q19)
  capsim_add_module(solids_bench
    SOURCES src/bench_solids.cpp
    REGISTER register_solids_bench
    HEADERS capsim/bench/solids.hpp
    DEPENDS capsim::lsm_substrate capsim::lsm_shell capsim::lbm_d3q19)
  target_compile_options(capsim_solids_bench PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)

  # Standalone executable, kept at its old place: <build>/modules/lsm_substrate/.
  add_executable(capsim_bench_solids tools/bench_solids_main.cpp)
  target_link_libraries(capsim_bench_solids PRIVATE capsim::solids_bench capsim_warnings
                                                    capsim_tuning)
  set_target_properties(capsim_bench_solids PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/..)

  if(CAPSIM_BUILD_TESTS)
    capsim_add_test(test_lsm_solids_bench
      SOURCES tests/test_lsm_solids_bench.cpp
      LIBS capsim::solids_bench
      LABELS unit)
  endif()
endif()
