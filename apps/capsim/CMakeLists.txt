# The capsim driver. Builds in-tree and standalone against an installed capsim:
#   cmake -S apps/capsim -B build-driver -DCMAKE_PREFIX_PATH=<prefix>
# Its command line is parsed with CLI11 (header-only; Debian: libcli11-dev).
cmake_minimum_required(VERSION 3.22)
project(capsim_driver LANGUAGES CXX)
include(GNUInstallDirs)
if(NOT TARGET capsim::capsim)
  find_package(capsim REQUIRED)
endif()
find_package(CLI11 2.1 CONFIG REQUIRED)
add_executable(capsim_driver main.cpp scene_report.cpp sweep_command.cpp calibrate_command.cpp
  bench_scene.cpp)
set_target_properties(capsim_driver PROPERTIES OUTPUT_NAME capsim)
target_compile_features(capsim_driver PRIVATE cxx_std_20)
target_link_libraries(capsim_driver PRIVATE capsim::capsim CLI11::CLI11)
if(TARGET capsim_warnings)
  target_link_libraries(capsim_driver PRIVATE capsim_warnings)
endif()
# Every helper the driver calls lives beside the executable, in the build tree and in the
# install prefix's bin/ (capsim run of a study scene calls capsim-plot-run, capsim sweep --plot
# capsim-plot-sweep; capsim-shell-modes is the breathing-mode analysis of docs/modules).
install(TARGETS capsim_driver RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(helper capsim-plot-run capsim-plot-sweep capsim-shell-modes)
  set(_src ${CMAKE_CURRENT_SOURCE_DIR}/../../tools/${helper})
  if(NOT EXISTS ${_src})
    message(FATAL_ERROR "the driver's helper ${_src} is missing")
  endif()
  add_custom_command(TARGET capsim_driver POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_src}
            $<TARGET_FILE_DIR:capsim_driver>/${helper})
  install(PROGRAMS ${_src} DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
