capsim_add_test(test_lsm_substrate
  SOURCES test_lsm_substrate.cpp
  LIBS capsim::lsm_substrate
  LABELS unit validation)
