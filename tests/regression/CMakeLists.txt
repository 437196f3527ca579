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

# Exact restart, end to end (docs/checkpoint.md): split + restart with another thread count,
# SIGTERM + restart, SIGKILL at random moments + restarts; every output byte compared.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND AND TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND
   TARGET capsim::lsm_substrate AND TARGET capsim::coupling_bounce_back AND
   TARGET capsim::adhesion_bell)
  add_test(NAME regression:restart_exact
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/restart_cases.py
      --driver $<TARGET_FILE:capsim_driver> --scene ${CMAKE_CURRENT_SOURCE_DIR}/restart_scene.yaml
      --work ${CMAKE_CURRENT_BINARY_DIR}/restart --steps 600 --checkpoint-interval 50 --kills 5)
  set_tests_properties(regression:restart_exact PROPERTIES LABELS "regression" TIMEOUT 900)
endif()

# Outputs that fail or vanish, files that are not files, a late blow-up, stale temporaries
# (tests/regression/integrity_cases.py): each ends with its exit code, never with `completed`.
if(Python3_FOUND AND TARGET capsim::lbm_d3q19)
  add_test(NAME regression:integrity
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/integrity_cases.py
      --driver $<TARGET_FILE:capsim_driver> --blowup ${CMAKE_CURRENT_SOURCE_DIR}/blowup.yaml
      --work ${CMAKE_CURRENT_BINARY_DIR}/integrity)
  set_tests_properties(regression:integrity PROPERTIES LABELS "regression" TIMEOUT 300)
endif()

# `capsim sweep` end to end (docs/sweep.md): a tiny fluid-only sweep with 2 workers, re-runs
# that redo nothing, --only, SIGTERM + continue (bit-identical to an uninterrupted run), a
# numerical failure, bad sweep files, --slurm, and --plot where a python3 has matplotlib.
# The first of the found python3 and /usr/bin/python3 that imports `module`, or "".
function(capsim_python_with module out)
  set(_found "")
  foreach(_py IN ITEMS ${Python3_EXECUTABLE} /usr/bin/python3)
    if(NOT _found AND EXISTS ${_py})
      execute_process(COMMAND ${_py} -c "import ${module}" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
      if(_rc EQUAL 0)
        set(_found ${_py})
      endif()
    endif()
  endforeach()
  set(${out} "${_found}" PARENT_SCOPE)
endfunction()

if(Python3_FOUND AND TARGET capsim::lbm_d3q19)
  capsim_python_with(matplotlib _plot_python)
  set(_plot_args "")
  if(_plot_python)
    set(_plot_args --python ${_plot_python})
  endif()
  add_test(NAME regression:sweep
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_cases.py
      --driver $<TARGET_FILE:capsim_driver> --work ${CMAKE_CURRENT_BINARY_DIR}/sweep ${_plot_args})
  set_tests_properties(regression:sweep PROPERTIES LABELS "regression" TIMEOUT 300)
endif()

# The soft heavy shell's breathing mode is the inner layer's uniform radial motion
# (docs/modules/coupling_bounce_back.md, "Soft shells"), found by tools/capsim-shell-modes on
# a snapshot; needs a python with numpy.
if(Python3_FOUND AND TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND
   TARGET capsim::coupling_bounce_back)
  capsim_python_with(numpy _np_python)
  if(_np_python)
    add_test(NAME regression:shell_breathing_mode
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/shell_modes_case.py
        --driver $<TARGET_FILE:capsim_driver> --source ${PROJECT_SOURCE_DIR}
        --work ${CMAKE_CURRENT_BINARY_DIR}/shell_modes --python ${_np_python})
    set_tests_properties(regression:shell_breathing_mode PROPERTIES LABELS "regression" TIMEOUT 300)
  endif()
endif()

# What a new user meets first (help, plot helpers, units under time compression, warnings of
# check, output folders, sweep checks, .vtp in the periodic box, bench threads, the Slurm
# script, small output details): one test per case of driver_usability_cases.py.
if(Python3_FOUND AND TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND
   TARGET capsim::lsm_substrate AND TARGET capsim::coupling_bounce_back AND
   TARGET capsim::adhesion_bell AND TARGET capsim::adhesion_morse)
  capsim_python_with(matplotlib _usability_python)
  set(_usability_args "")
  if(_usability_python)
    set(_usability_args --python ${_usability_python})
  endif()
  foreach(case help helpers units warnings overwrite check_sweep vtp bench slurm small readme regime
                from)
    add_test(NAME regression:usability_${case}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/driver_usability_cases.py
        --driver $<TARGET_FILE:capsim_driver> --source ${PROJECT_SOURCE_DIR}
        --work ${CMAKE_CURRENT_BINARY_DIR}/usability/${case} --case ${case} ${_usability_args})
    set_tests_properties(regression:usability_${case} PROPERTIES LABELS "regression" TIMEOUT 300)
  endforeach()
endif()

# `capsim check`'s memory estimate within 25 % of the peak resident set of a 3-step run of every
# shipped scene, and check not allocating the lattice (tests/regression/memory_estimate_cases.py).
if(Python3_FOUND AND TARGET capsim::lbm_d3q19 AND TARGET capsim::lsm_shell AND
   TARGET capsim::lsm_substrate AND TARGET capsim::coupling_bounce_back AND
   TARGET capsim::adhesion_bell)
  set(_examples ${CMAKE_CURRENT_SOURCE_DIR}/../../examples)
  add_test(NAME regression:driver_memory_estimate
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/memory_estimate_cases.py
      --driver $<TARGET_FILE:capsim_driver> --work ${CMAKE_CURRENT_BINARY_DIR}/memory_estimate
      ${_examples}/paper/paper.yaml ${_examples}/paper/demo.yaml
      ${_examples}/paper/capsule_alone.yaml ${_examples}/shear_channel/scene.yaml)
  set_tests_properties(regression:driver_memory_estimate PROPERTIES LABELS "regression" TIMEOUT 300)
endif()
