capsim_add_test(test_lsm_shell
  SOURCES test_lsm_shell.cpp
  LIBS capsim::lsm_shell
  LABELS unit validation)
capsim_add_test(test_lsm_shell_long
  SOURCES test_lsm_shell_long.cpp
  LIBS capsim::lsm_shell
  LABELS long validation)  # only the first label survives catch_discover_tests (see report)
