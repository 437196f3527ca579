# lsm_shell: capsule shell as layered triangulated lattice-spring networks (ElasticBody).
capsim_add_module(lsm_shell
  SOURCES src/lsm_shell.cpp src/calibration.cpp
  REGISTER register_lsm_shell
  HEADERS capsim/body/lsm_shell.hpp capsim/body/lsm_shell_calibration.hpp)
# sqrt without errno lets the spring kernels vectorise (no NaN/errno semantics are relied on).
target_compile_options(capsim_lsm_shell PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)

if(CAPSIM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
