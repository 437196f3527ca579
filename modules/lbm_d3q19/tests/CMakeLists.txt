# Tests of module lbm_d3q19. Default suite: `ctest -LE long`.
capsim_add_test(test_lbm_d3q19_unit SOURCES test_unit.cpp
  LIBS capsim::lbm_d3q19 LABELS unit)
capsim_add_test(test_lbm_d3q19_alloc SOURCES test_alloc.cpp
  LIBS capsim::lbm_d3q19 LABELS unit)
capsim_add_test(test_lbm_d3q19_fields SOURCES test_fields_cache.cpp
  LIBS capsim::lbm_d3q19 LABELS unit)
capsim_add_test(test_lbm_d3q19_validation SOURCES test_validation.cpp
  LIBS capsim::lbm_d3q19 LABELS validation)
capsim_add_test(test_lbm_d3q19_long SOURCES test_long.cpp
  LIBS capsim::lbm_d3q19 LABELS long validation TIMEOUT 3600)
capsim_add_test(test_lbm_d3q19_initial SOURCES test_initial_flow.cpp
  LIBS capsim::lbm_d3q19 LABELS unit validation)
