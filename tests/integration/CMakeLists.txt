# Integration tests: whole scenes through the registry, build_system and the scheduler.
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate
   AND TARGET capsim::adhesion_bell)
  capsim_add_test(test_leave_out SOURCES test_leave_out.cpp LIBS capsim::capsim LABELS integration)
endif()
if(TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate AND TARGET capsim::adhesion_bell)
  capsim_add_test(test_outputs SOURCES test_outputs.cpp LIBS capsim::capsim nlohmann_json::nlohmann_json LABELS integration)
  target_compile_definitions(test_outputs PRIVATE CAPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate
   AND TARGET capsim::adhesion_bell AND TARGET capsim::adhesion_morse)
  capsim_add_test(test_study SOURCES test_study.cpp LIBS capsim::capsim LABELS integration)
  target_compile_definitions(test_study PRIVATE CAPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# Every output format read back (VTK payloads, .pvd, CSV tables, summary.json, the Bell
# bond-state snapshot) and compared with the state it came from, also after a restart from
# a checkpoint taken between two timeseries rows.
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate
   AND TARGET capsim::coupling_bounce_back AND TARGET capsim::adhesion_bell)
  capsim_add_test(test_read_back SOURCES test_read_back.cpp
    LIBS capsim::capsim nlohmann_json::nlohmann_json LABELS integration)
endif()
# The VTK writers' payloads decoded cell by cell and node by node (a second reader, beside
# test_read_back's).
if(TARGET capsim::lbm_d3q19)
  capsim_add_test(test_vtk_payload SOURCES test_vtk_payload.cpp LIBS capsim::capsim
    LABELS integration)
  target_include_directories(test_vtk_payload PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endif()
# `capsim bench scene`: a fluid-only scene's phases and its ratio to the in-place copy bound,
# as JSON.
if(TARGET capsim::lbm_d3q19 AND TARGET capsim_driver)
  add_test(NAME capsim_bench:scene_json
    COMMAND $<TARGET_FILE:capsim_driver> bench scene
      ${PROJECT_SOURCE_DIR}/examples/shear_channel/scene.yaml --steps 3 --reps 2 --warmup 1
      --threads 1 --json)
  set_tests_properties(capsim_bench:scene_json PROPERTIES
    PASS_REGULAR_EXPRESSION "\"lattice\": \\[70, 40, 46\\].*\"fluid_collide_stream\": [0-9.]+.*\"ratio_to_copy_bound\": [0-9.]+"
    LABELS "integration" TIMEOUT 120)
endif()
# `capsim bench NAME --help` is the benchmark's own help, not the bench verb's.
if(TARGET capsim_driver)
  add_test(NAME capsim_bench:name_help_is_the_benchmarks
    COMMAND $<TARGET_FILE:capsim_driver> bench scene --help)
  set_tests_properties(capsim_bench:name_help_is_the_benchmarks PROPERTIES
    PASS_REGULAR_EXPRESSION "Usage: capsim bench scene" LABELS "integration" TIMEOUT 30)
endif()
