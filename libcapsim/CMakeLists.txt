# libcapsim: the core (interfaces, registry, parameters, units, random numbers, scene loading,
# the scheduler that owns the time loop, and output writers). Target capsim::core.
set(CAPSIM_CORE_SOURCES
  src/error.cpp
  src/params.cpp
  src/units.cpp
  src/registry.cpp
  src/elastic_body.cpp
  src/interfaces.cpp
  src/state.cpp
  src/checkpoint.cpp
  src/signals.cpp
  src/scene.cpp
  src/study.cpp
  src/scheduler.cpp
  src/files.cpp
  src/vtk.cpp
  src/output.cpp
  src/sweep.cpp
  src/bandwidth.cpp
  src/bench_report.cpp
  src/solid/applied_load.cpp
  src/solid/icosphere.cpp
)
configure_file(version.hpp.in ${CMAKE_BINARY_DIR}/generated/include/capsim/core/version.hpp @ONLY)
add_library(capsim_core ${CAPSIM_CORE_SOURCES})
add_library(capsim::core ALIAS capsim_core)
set_target_properties(capsim_core PROPERTIES EXPORT_NAME core OUTPUT_NAME capsim_core)
target_compile_features(capsim_core PUBLIC cxx_std_20)
target_include_directories(capsim_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated/include>
  $<BUILD_INTERFACE:${CAPSIM_RANDOM123_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# yaml-cpp and nlohmann_json stay private: no public header includes them.
target_link_libraries(capsim_core
  PUBLIC Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX
  PRIVATE ${CAPSIM_YAML_TARGET} nlohmann_json::nlohmann_json ZLIB::ZLIB $<BUILD_INTERFACE:capsim_warnings> $<BUILD_INTERFACE:capsim_tuning>)
install(TARGETS capsim_core EXPORT capsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_BINARY_DIR}/generated/include/capsim/core/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/capsim/core)
