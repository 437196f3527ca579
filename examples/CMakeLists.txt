# Example drivers and scenes. Each driver folder also builds standalone against an installed
# capsim, and each example runs in CTest with a tiny step count.
if(TARGET capsim::lbm_d3q19)
  add_subdirectory(couette)
  if(CAPSIM_BUILD_TESTS)
    add_test(NAME example:couette COMMAND couette_example 3000)
    add_test(NAME example:demo_scene_check
             COMMAND capsim_driver check ${CMAKE_CURRENT_SOURCE_DIR}/shear_channel/scene.yaml)
    add_test(NAME example:demo_scene_run
             COMMAND capsim_driver run ${CMAKE_CURRENT_SOURCE_DIR}/shear_channel/scene.yaml --steps 20
                     --out ${CMAKE_CURRENT_BINARY_DIR}/demo-out --overwrite --quiet)
    set_tests_properties(example:couette example:demo_scene_check example:demo_scene_run
                         PROPERTIES LABELS "example" TIMEOUT 300)
  endif()
endif()
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::rigid_body AND TARGET capsim::coupling_bounce_back
   AND CAPSIM_BUILD_TESTS)
  add_test(NAME example:rigid_sphere_run
           COMMAND capsim_driver run ${CMAKE_CURRENT_SOURCE_DIR}/rigid_sphere/scene.yaml --steps 20
                   --out ${CMAKE_CURRENT_BINARY_DIR}/rigid-sphere-out --overwrite --quiet)
  set_tests_properties(example:rigid_sphere_run PROPERTIES LABELS "example" TIMEOUT 300)
endif()
if(TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate AND TARGET capsim::adhesion_bell
   AND TARGET capsim::adhesion_morse)
  add_subdirectory(pull_off)
  if(CAPSIM_BUILD_TESTS)
    add_test(NAME example:pull_off
             COMMAND pull_off_example ${CMAKE_CURRENT_BINARY_DIR}/pull-off-out
                     ${CMAKE_CURRENT_SOURCE_DIR}/pull_off/bell.yaml
                     ${CMAKE_CURRENT_SOURCE_DIR}/pull_off/morse.yaml --set run.steps=200)
    set_tests_properties(example:pull_off PROPERTIES LABELS "example" TIMEOUT 300)
  endif()
endif()
if(TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate AND TARGET capsim::adhesion_common)
  add_subdirectory(user_adhesion)
  if(CAPSIM_BUILD_TESTS)
    add_test(NAME example:user_adhesion
             COMMAND user_adhesion_example ${CMAKE_CURRENT_SOURCE_DIR}/user_adhesion/scene.yaml
                     ${CMAKE_CURRENT_BINARY_DIR}/user-adhesion-out)
    set_tests_properties(example:user_adhesion PROPERTIES LABELS "example" TIMEOUT 300)
  endif()
endif()
