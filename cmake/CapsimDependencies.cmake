# All third-party dependencies in one place, all from Debian packages.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(ZLIB REQUIRED) # crc32 of checkpoint files
find_path(CAPSIM_RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED
          DOC "Random123 headers (Debian: librandom123-dev)")

# Debian 12's yaml-cpp 0.7 exports `yaml-cpp`, newer releases `yaml-cpp::yaml-cpp`.
if(TARGET yaml-cpp::yaml-cpp)
  set(CAPSIM_YAML_TARGET yaml-cpp::yaml-cpp)
elseif(TARGET yaml-cpp)
  set(CAPSIM_YAML_TARGET yaml-cpp)
else()
  message(FATAL_ERROR "yaml-cpp found but it exports no known target")
endif()

# Warnings for every capsim target.
add_library(capsim_warnings INTERFACE)
target_compile_options(capsim_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor>
  $<$<AND:$<BOOL:${CAPSIM_WARNINGS_AS_ERRORS}>,$<CXX_COMPILER_ID:GNU,Clang>>:-Werror>)
add_library(capsim_tuning INTERFACE)
if(CAPSIM_NATIVE)
  target_compile_options(capsim_tuning INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-march=native>)
  # GCC 12's AVX-512 intrinsic headers raise false -Wmaybe-uninitialized warnings wherever
  # Eigen's vectorised kernels are inlined (GCC bug 105593, fixed in GCC 13).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(capsim_warnings INTERFACE -Wno-maybe-uninitialized)
  endif()
endif()
