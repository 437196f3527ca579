# Adhesion model "bell": stochastic Bell bonds + repulsion (paper eqs. 2-6).
capsim_add_module(adhesion_bell
  SOURCES src/bell.cpp src/bell_options.cpp src/bench.cpp src/register.cpp
  REGISTER register_adhesion_bell
  HEADERS capsim/adhesion/bell.hpp
  DEPENDS capsim::adhesion_common)
# sqrt without errno lets the batched pair loop vectorise (no errno semantics are relied on);
# no trapping math: masked lanes may be evaluated (no FP exceptions are enabled or tested; the
# values are the same).
target_compile_options(capsim_adhesion_bell PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno -fno-trapping-math>)
# The benchmark (src/bench.cpp) times the model on the PointBody node-cloud fixture of the tests
# (tests/support, build tree only: not installed).
target_include_directories(capsim_adhesion_bell PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# `capsim bench adhesion` as a standalone executable.
# It links the builtin module list (defined after all modules), so that it times the real
# lbm_d3q19 step when that module is built, without adhesion_bell depending on it.
add_executable(capsim_bench_adhesion src/bench_main.cpp)
target_link_libraries(capsim_bench_adhesion PRIVATE capsim::builtin capsim_warnings
                                                    capsim_tuning)

if(CAPSIM_BUILD_TESTS)
  # Unit tests: rate laws and probabilities, pair search, parameters, registration.
  # test_bell_kernels.cpp: the vectorised kernels (src/bell_kernels.hpp) against BellBond.
  # test_bell_options.cpp: the model options and the contact observables, by hand.
  # test_bell_periodic.cpp: the periodic pair search and the model across periodic seams.
  capsim_add_test(test_adhesion_bell
    SOURCES tests/test_bell_unit.cpp tests/test_bell_kernels.cpp tests/test_bell_options.cpp
            tests/test_bell_periodic.cpp
    LIBS capsim::adhesion_bell
    LABELS unit)
  target_include_directories(test_adhesion_bell PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(test_adhesion_bell PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno -fno-trapping-math>)
  # Statistics of the stochastic bonds (fixed seeds) and thread/restart determinism.
  capsim_add_test(test_adhesion_bell_stats
    SOURCES tests/test_bell_stats.cpp
    LIBS capsim::adhesion_bell
    LABELS validation)
endif()
