# Regression tests of the driver: a corpus of bad scene files (each must exit 2 with a clear
# message) and a deliberately unstable scene (exit 3, outputs before the failure kept).
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND TARGET capsim::adhesion_bell)
  add_test(NAME regression:driver_bad_input_and_blowup
    COMMAND ${CMAKE_COMMAND} -DDRIVER=$<TARGET_FILE:capsim_driver>
      -DBAD_DIR=${CMAKE_CURRENT_SOURCE_DIR}/bad_scenes
      -DBLOWUP=${CMAKE_CURRENT_SOURCE_DIR}/blowup.yaml
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_driver_cases.cmake)
  set_tests_properties(regression:driver_bad_input_and_blowup PROPERTIES LABELS "regression" TIMEOUT 600)
endif()
