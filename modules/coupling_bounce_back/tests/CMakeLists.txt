# Tests of module coupling_bounce_back. Default suite: `ctest -LE long`.
capsim_add_test(test_coupling_geometry SOURCES test_geometry.cpp
  LIBS capsim::coupling_bounce_back LABELS unit contract)
if(TARGET capsim::lbm_d3q19)
  capsim_add_test(test_coupling_lbm SOURCES test_coupling_lbm.cpp
    LIBS capsim::coupling_bounce_back capsim::lbm_d3q19 LABELS validation)
  capsim_add_test(test_coupling_long SOURCES test_coupling_long.cpp
    LIBS capsim::coupling_bounce_back capsim::lbm_d3q19 LABELS long TIMEOUT 3600)
# (one label only: cmake/CapsimTesting.cmake passes LABELS "a;b" to catch_discover_tests,
# which splits the list, so a second label is lost and "long" would not be excluded)
endif()
