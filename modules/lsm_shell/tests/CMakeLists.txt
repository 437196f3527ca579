capsim_add_test(test_lsm_shell
  SOURCES test_lsm_shell.cpp test_lsm_shell_load.cpp
  LIBS capsim::lsm_shell
  LABELS unit validation)
capsim_add_test(test_lsm_shell_long
  SOURCES test_lsm_shell_long.cpp
  LIBS capsim::lsm_shell
  LABELS long validation
  TIMEOUT 3600)
