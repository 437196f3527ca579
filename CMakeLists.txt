cmake_minimum_required(VERSION 3.22)
project(capsim VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Elastic microcapsules in flow over compliant adhesive substrates")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CAPSIM_BUILD_TESTS "Build the test suite" ON)
option(CAPSIM_BUILD_EXAMPLES "Build the example drivers" ON)
option(CAPSIM_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(CAPSIM_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(CAPSIM_BUILD_FUZZERS "Build the libFuzzer targets (clang only; preset `fuzz`)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(CapsimDependencies)
include(CapsimPython) # option CAPSIM_PYTHON_BINDINGS: the capsim Python package
include(CapsimModule)
if(CAPSIM_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2.13 REQUIRED)
  include(CapsimTesting)
endif()

add_subdirectory(libcapsim)

# Modules: one folder each, one line each. The order is the registration order.
capsim_module_option(LBM_D3Q19 lbm_d3q19 "D3Q19 BGK lattice Boltzmann fluid")
capsim_module_option(LSM_SHELL lsm_shell "Capsule shell: triangulated lattice-spring layers")
capsim_module_option(LSM_SUBSTRATE lsm_substrate "Compliant substrate: cubic lattice-spring solid")
capsim_module_option(ADHESION_BELL adhesion_bell "Stochastic Bell-model bonds with repulsion")
capsim_module_option(ADHESION_MORSE adhesion_morse "Morse-potential adhesion")
capsim_module_option(COUPLING_BOUNCE_BACK coupling_bounce_back "Moving linked bounce-back fluid-structure coupling")
capsim_module_option(RIGID_BODY rigid_body "Rigid particle or obstacle: fixed, prescribed or free motion")

# Shared adhesion machinery (capsim::adhesion_common, not a module): built when any adhesion_*
# module is on, before the modules that use it.
foreach(_m IN LISTS CAPSIM_ALL_MODULES)
  string(TOUPPER "${_m}" _M)
  if(_m MATCHES "^adhesion_" AND CAPSIM_MODULE_${_M} AND NOT TARGET capsim::adhesion_common)
    add_subdirectory(modules/adhesion_common)
  endif()
endforeach()

foreach(_m IN LISTS CAPSIM_ALL_MODULES)
  string(TOUPPER "${_m}" _M)
  if(CAPSIM_MODULE_${_M} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/modules/${_m}/CMakeLists.txt)
    add_subdirectory(modules/${_m})
  endif()
endforeach()

capsim_generate_builtin()

# The capsim Python package (python/, docs/python.md) and its pytest suite (tests/python).
if(CAPSIM_PYTHON_BINDINGS)
  add_subdirectory(python)
  if(CAPSIM_BUILD_TESTS)
    add_subdirectory(tests/python)
  endif()
endif()

# The capsim driver (apps/capsim): the tests and the README's commands use it.
add_subdirectory(apps)
# The parameter tables of docs/modules/*.md, generated from the schemas (target module_tables).
add_subdirectory(tools/module_tables)

if(CAPSIM_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(CAPSIM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CAPSIM_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

include(CapsimInstall)
