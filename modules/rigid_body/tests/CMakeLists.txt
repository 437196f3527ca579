# Tests of module rigid_body. Default suite: `ctest -LE long`.
capsim_add_test(test_rigid_body SOURCES test_rigid_body.cpp
  LIBS capsim::rigid_body LABELS unit)
# The ElasticBody contract checks rigid_body through the in-tree suite (tests/contract,
# test_contract_body), with the small instance of tests/contract/contract.cpp.
# Validation in a fluid (docs/validation/rigid_body.md): the theory functions of the coupling's
# tests (coupling_cases.hpp) are reused, not copied.
if(TARGET capsim::lbm_d3q19 AND TARGET capsim::coupling_bounce_back)
  foreach(_t IN ITEMS test_rigid_body_flow test_rigid_body_flow_long)
    if(_t STREQUAL test_rigid_body_flow)
      capsim_add_test(${_t} SOURCES test_rigid_body_flow.cpp
        LIBS capsim::rigid_body capsim::lbm_d3q19 capsim::coupling_bounce_back capsim::capsim
        LABELS validation)
    else()
      capsim_add_test(${_t} SOURCES test_rigid_body_flow_long.cpp
        LIBS capsim::rigid_body capsim::lbm_d3q19 capsim::coupling_bounce_back capsim::capsim
        LABELS long validation TIMEOUT 3600)
    endif()
    target_include_directories(${_t} PRIVATE
      ${PROJECT_SOURCE_DIR}/modules/coupling_bounce_back/tests)
  endforeach()
endif()
