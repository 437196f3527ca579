capsim_add_test(test_core
  SOURCES test_params.cpp test_scene.cpp test_registry.cpp test_rng.cpp test_units.cpp
          test_scheduler.cpp test_io.cpp test_checkpoint.cpp test_sweep.cpp test_growth_watch.cpp
          test_simd.cpp test_bandwidth.cpp test_bench_report.cpp
  LIBS capsim::capsim nlohmann_json::nlohmann_json
  LABELS unit)
target_compile_definitions(test_core PRIVATE CAPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
