# Integration tests: whole scenes through the registry, build_system and the scheduler.
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate
   AND TARGET capsim::adhesion_bell)
  capsim_add_test(test_leave_out SOURCES test_leave_out.cpp LIBS capsim::capsim LABELS integration)
endif()
# Adhesion across the fluid box's periodic seams (the period passed by build_system).
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate
   AND TARGET capsim::coupling_bounce_back AND TARGET capsim::adhesion_bell)
  capsim_add_test(test_periodic_adhesion SOURCES test_periodic_adhesion.cpp LIBS capsim::capsim
    LABELS integration TIMEOUT 60)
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
# `capsim bench solids|adhesion|coupling --json`: the fields of the report, both references
# named (the fluid step and the in-place copy bound with its traffic model), positive finite
# ratios, one table line per case, and the threads honoured: --threads 1 reports 1, and
# OMP_NUM_THREADS=1 or 2 without --threads reports that count (check_bench_json.py).
if(Python3_FOUND AND TARGET capsim_driver AND TARGET capsim::lbm_d3q19 AND
   TARGET capsim::lsm_shell AND TARGET capsim::lsm_substrate AND
   TARGET capsim::coupling_bounce_back AND TARGET capsim::adhesion_bell)
  set(_bench_small_solids --steps 1 --reps 1)
  set(_bench_small_adhesion --steps 2 --reps 1 --patch 8)
  set(_bench_small_coupling --steps 1 --reps 1 --warmup 1)
  foreach(_bench solids adhesion coupling)
    add_test(NAME capsim_bench:${_bench}_json_threads_1
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_bench_json.py
        --driver $<TARGET_FILE:capsim_driver> --bench ${_bench} --threads 1 --table --
        ${_bench_small_${_bench}} --threads 1)
    foreach(_n 1 2)
      add_test(NAME capsim_bench:${_bench}_json_omp_num_threads_${_n}
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_bench_json.py
          --driver $<TARGET_FILE:capsim_driver> --bench ${_bench} --threads ${_n} --
          ${_bench_small_${_bench}})
      set_tests_properties(capsim_bench:${_bench}_json_omp_num_threads_${_n} PROPERTIES
        ENVIRONMENT "OMP_NUM_THREADS=${_n}" LABELS "integration" TIMEOUT 60)
    endforeach()
    set_tests_properties(capsim_bench:${_bench}_json_threads_1 PROPERTIES
      LABELS "integration" TIMEOUT 60)
    # `capsim bench NAME --help` lists the options, --threads and --json among them.
    add_test(NAME capsim_bench:${_bench}_help
      COMMAND $<TARGET_FILE:capsim_driver> bench ${_bench} --help)
    set_tests_properties(capsim_bench:${_bench}_help PROPERTIES
      PASS_REGULAR_EXPRESSION "--threads N.*--json" LABELS "integration" TIMEOUT 30)
  endforeach()
endif()
