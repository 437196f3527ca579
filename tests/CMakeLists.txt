# The test suite. Default suite: `ctest -LE long`. Tiers by label:
#   unit, contract, convergence, validation, regression, packaging; `long` = on demand only.
add_subdirectory(unit)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/contract/CMakeLists.txt)
  add_subdirectory(contract)
endif()
add_subdirectory(integration)
add_subdirectory(regression)
add_subdirectory(packaging)
