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
endif()
