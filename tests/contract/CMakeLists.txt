# Contract tests: the same checks over every registered implementation of an interface.
#
# test_contract_adhesion: every adhesion model registered by register_builtin_modules() (so a
# new adhesion module is covered without touching this file) plus the user-model template of
# examples/user_adhesion.
if(TARGET capsim::adhesion_common)
  capsim_add_test(test_contract_adhesion
    SOURCES adhesion_contract.cpp
    LIBS capsim::capsim capsim::adhesion_common
    LABELS contract)
  target_include_directories(test_contract_adhesion PRIVATE ${PROJECT_SOURCE_DIR}/examples/user_adhesion)
  # The documented cut-off behaviour of the models the test knows by name.
  foreach(_m IN ITEMS bell morse)
    if(TARGET capsim::adhesion_${_m})
      string(TOUPPER ${_m} _M)
      target_compile_definitions(test_contract_adhesion PRIVATE CAPSIM_CONTRACT_HAVE_${_M})
    endif()
  endforeach()
endif()
