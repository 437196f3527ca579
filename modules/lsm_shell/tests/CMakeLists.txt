capsim_add_test(test_lsm_shell
  SOURCES test_lsm_shell.cpp test_lsm_shell_load.cpp
  LIBS capsim::lsm_shell
  LABELS unit validation)
capsim_add_test(test_lsm_shell_long
  SOURCES test_lsm_shell_long.cpp
  LIBS capsim::lsm_shell
  LABELS long validation
  TIMEOUT 3600)
capsim_add_test(test_shell_calibration
  SOURCES test_shell_calibration.cpp
  LIBS capsim::lsm_shell
  LABELS unit validation)
# The verb (apps/capsim): the error for a scene without a shell names the key `bodies`; the
# paper's shell prints its moduli as JSON.
add_test(NAME capsim_calibrate:scene_without_shell_names_bodies
  COMMAND $<TARGET_FILE:capsim_driver> calibrate shell ${CMAKE_CURRENT_SOURCE_DIR}/no_shell.yaml)
set_tests_properties(capsim_calibrate:scene_without_shell_names_bodies PROPERTIES
  PASS_REGULAR_EXPRESSION "error in input: invalid value for 'bodies'.*lsm_shell"
  LABELS "unit" TIMEOUT 60)
add_test(NAME capsim_calibrate:paper_shell_json
  COMMAND $<TARGET_FILE:capsim_driver> calibrate shell
    ${PROJECT_SOURCE_DIR}/examples/paper/paper.yaml --body capsule --json)
set_tests_properties(capsim_calibrate:paper_shell_json PROPERTIES
  PASS_REGULAR_EXPRESSION "\"G_s\": [0-9.e-]+,.*\"modes\": \\[.*\"l\": 4"
  LABELS "unit;validation" TIMEOUT 120)
capsim_add_test(test_shell_calibration_long
  SOURCES test_shell_calibration_long.cpp
  LIBS capsim::lsm_shell
  LABELS long validation
  TIMEOUT 1800)
