# lsm_substrate: compliant substrate as a simple cubic lattice-spring solid (ElasticBody).
# Independent of every other module; the "solids" benchmark (substrate + shell vs the D3Q19
# fluid step) lives in bench/ as its own target and builds the modules it times through the
# registry at run time.
capsim_add_module(lsm_substrate
  SOURCES src/lsm_substrate.cpp
  REGISTER register_lsm_substrate
  HEADERS capsim/body/lsm_substrate.hpp)
# sqrt without errno lets the spring kernels vectorise (no NaN/errno semantics are relied on).
target_compile_options(capsim_lsm_substrate PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)

# The solids benchmark library (target capsim_solids_bench, registered like a module) and its
# standalone executable capsim_bench_solids.
add_subdirectory(bench)

# Error-vs-run-time study of the two solid bodies (a tool, not a test): needs the shell too.
if(TARGET capsim::lsm_shell)
  add_executable(capsim_solids_accuracy tools/solids_accuracy.cpp)
  target_link_libraries(capsim_solids_accuracy PRIVATE capsim::lsm_substrate capsim::lsm_shell
                                                       capsim_warnings capsim_tuning)
  # Positions after N steps of the paper's substrate + shell, and their comparison between two
  # builds (checks that a kernel change only moves results by round-off).
  add_executable(capsim_solids_positions tools/solids_positions.cpp)
  target_link_libraries(capsim_solids_positions PRIVATE capsim::lsm_substrate capsim::lsm_shell
                                                        capsim_warnings capsim_tuning)
endif()

if(CAPSIM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
