# Integration tests: whole scenes through the registry, build_system and the scheduler.
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate
   AND TARGET capsim::adhesion_bell)
  capsim_add_test(test_leave_out SOURCES test_leave_out.cpp LIBS capsim::capsim LABELS unit)
endif()
if(TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate AND TARGET capsim::adhesion_bell)
  capsim_add_test(test_outputs SOURCES test_outputs.cpp LIBS capsim::capsim nlohmann_json::nlohmann_json LABELS unit)
endif()
