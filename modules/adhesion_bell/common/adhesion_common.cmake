# capsim::adhesion_common -- header-only machinery shared by the adhesion models (cell-list
# pair search, deterministic chunked loops, the exponential repulsion, and the PointBody
# fixture for tests and benchmarks). Not a registered module. Included by every adhesion
# module's CMakeLists.txt; the guard makes it define the target once, whichever module is on.
include_guard(GLOBAL)
add_library(capsim_adhesion_common INTERFACE)
add_library(capsim::adhesion_common ALIAS capsim_adhesion_common)
set_target_properties(capsim_adhesion_common PROPERTIES EXPORT_NAME adhesion_common)
target_include_directories(capsim_adhesion_common INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_LIST_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(capsim_adhesion_common INTERFACE capsim::core)
install(TARGETS capsim_adhesion_common EXPORT capsimTargets)
install(DIRECTORY ${CMAKE_CURRENT_LIST_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
