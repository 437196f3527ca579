# capsim_module_option(<NAME> <folder> <doc>): declares CAPSIM_MODULE_<NAME> (ON by default).
# capsim_add_module(<folder> SOURCES ... REGISTER <function> [DEPENDS targets...]):
#   builds target capsim_<folder> (alias capsim::<folder>) and records the registration
#   function `void capsim::modules::<function>(capsim::Registry&)` for the generated list.
set(CAPSIM_ALL_MODULES "" CACHE INTERNAL "")
set(CAPSIM_ENABLED_MODULES "" CACHE INTERNAL "")
set(CAPSIM_REGISTER_FUNCTIONS "" CACHE INTERNAL "")
set(CAPSIM_MODULE_HEADERS "" CACHE INTERNAL "")

macro(capsim_module_option NAME folder doc)
  option(CAPSIM_MODULE_${NAME} "Build module ${folder}: ${doc}" ON)
  list(APPEND CAPSIM_ALL_MODULES ${folder})
  set(CAPSIM_ALL_MODULES "${CAPSIM_ALL_MODULES}" CACHE INTERNAL "")
endmacro()

function(capsim_add_module folder)
  cmake_parse_arguments(M "" "REGISTER" "SOURCES;DEPENDS;HEADERS" ${ARGN})
  set(tgt capsim_${folder})
  add_library(${tgt} ${M_SOURCES})
  add_library(capsim::${folder} ALIAS ${tgt})
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${folder} OUTPUT_NAME capsim_${folder})
  target_include_directories(${tgt} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${tgt} PUBLIC capsim::core ${M_DEPENDS} PRIVATE $<BUILD_INTERFACE:capsim_warnings> $<BUILD_INTERFACE:capsim_tuning>)
  install(TARGETS ${tgt} EXPORT capsimTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(CAPSIM_ENABLED_MODULES "${CAPSIM_ENABLED_MODULES};${folder}" CACHE INTERNAL "")
  set(CAPSIM_REGISTER_FUNCTIONS "${CAPSIM_REGISTER_FUNCTIONS};${M_REGISTER}" CACHE INTERNAL "")
  set(CAPSIM_MODULE_HEADERS "${CAPSIM_MODULE_HEADERS};${M_HEADERS}" CACHE INTERNAL "")
endfunction()

# Generates the one translation unit that calls every enabled module's registration function,
# plus <capsim/modules.hpp> that includes the enabled modules' public headers.
function(capsim_generate_builtin)
  set(decls "")
  set(calls "")
  set(names "")
  set(includes "")
  foreach(fn IN LISTS CAPSIM_REGISTER_FUNCTIONS)
    if(fn)
      string(APPEND decls "void ${fn}(Registry&);\n")
      string(APPEND calls "  modules::${fn}(registry);\n")
    endif()
  endforeach()
  foreach(m IN LISTS CAPSIM_ENABLED_MODULES)
    if(m)
      string(APPEND names "    \"${m}\",\n")
    endif()
  endforeach()
  foreach(h IN LISTS CAPSIM_MODULE_HEADERS)
    if(h)
      string(APPEND includes "#include <${h}>\n")
    endif()
  endforeach()
  set(gen ${CMAKE_BINARY_DIR}/generated)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/builtin_modules.cpp.in ${gen}/builtin_modules.cpp @ONLY)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/modules.hpp.in ${gen}/include/capsim/modules.hpp @ONLY)
  add_library(capsim_builtin ${gen}/builtin_modules.cpp)
  add_library(capsim::builtin ALIAS capsim_builtin)
  set_target_properties(capsim_builtin PROPERTIES EXPORT_NAME builtin)
  target_include_directories(capsim_builtin PUBLIC
    $<BUILD_INTERFACE:${gen}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set(mods "")
  foreach(m IN LISTS CAPSIM_ENABLED_MODULES)
    if(m)
      list(APPEND mods capsim::${m})
    endif()
  endforeach()
  target_link_libraries(capsim_builtin PUBLIC capsim::core ${mods} PRIVATE $<BUILD_INTERFACE:capsim_warnings>)
  # The umbrella target users link: core + every enabled module + the builtin list.
  add_library(capsim_umbrella INTERFACE)
  add_library(capsim::capsim ALIAS capsim_umbrella)
  set_target_properties(capsim_umbrella PROPERTIES EXPORT_NAME capsim)
  target_link_libraries(capsim_umbrella INTERFACE capsim::builtin)
  install(TARGETS capsim_builtin capsim_umbrella EXPORT capsimTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(FILES ${gen}/include/capsim/modules.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/capsim)
endfunction()
