# Adhesion model "morse": Morse potential between the adhesive node sets, with a cut-off.
# Shares the pair search with adhesion_bell through the header-only capsim::adhesion_common.
include(${CMAKE_CURRENT_SOURCE_DIR}/../adhesion_bell/common/adhesion_common.cmake)

capsim_add_module(adhesion_morse
  SOURCES src/morse.cpp
  REGISTER register_adhesion_morse
  HEADERS capsim/adhesion/morse.hpp
  DEPENDS capsim::adhesion_common)

if(CAPSIM_BUILD_TESTS)
  capsim_add_test(test_adhesion_morse
    SOURCES tests/test_morse.cpp
    LIBS capsim::adhesion_morse
    LABELS unit)
endif()
