# capsim_add_test(<name> SOURCES ... [LIBS ...] [LABELS ...])
#   A Catch2 test executable; each TEST_CASE becomes one CTest test named "<name>:<case>".
#   LABELS: unit, contract, convergence, validation, regression, packaging; add "long" for runs
#   that are not part of the default suite (`ctest -LE long` is the default suite).
include(Catch)
function(capsim_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE Catch2::Catch2WithMain capsim_warnings capsim_tuning ${T_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  # Several labels form a CMake list; escape its ';' so catch_discover_tests passes it whole.
  string(REPLACE ";" "\\;" labels "${T_LABELS}")
  # A case name with ';' is cut in two by CMake's list syntax, and each half then matches no
  # test case; `--warn NoTests` makes such a test fail instead of passing with "No tests ran".
  catch_discover_tests(${name} TEST_PREFIX "${name}:" EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS "${labels}" TIMEOUT ${T_TIMEOUT}
    DISCOVERY_TIMEOUT 60)
endfunction()
