# rigid_body: a rigid particle or obstacle (sphere, ellipsoid, closed mesh) with fixed,
# prescribed or free motion (ElasticBody with motion() != deformable).
capsim_add_module(rigid_body
  SOURCES src/rigid_body.cpp src/mesh_io.cpp
  REGISTER register_rigid_body
  HEADERS capsim/body/rigid_body.hpp)

if(CAPSIM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
