// Tests of rigid_body without a fluid: shapes and mass properties, the three motions, the
// applied load (a free body in vacuum accelerates at F/M), locked degrees of freedom, exact
// prescribed kinematics, torque-free rotation of an ellipsoid, mesh files, the registry.
#include <capsim/body/rigid_body.hpp>
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

using namespace capsim;
using body::RigidBody;
using body::RigidBodyParams;
using body::RigidShape;

namespace {

constexpr double kPi = std::numbers::pi;

void run(RigidBody& b, int steps, int first = 0) {
  for (int t = first; t < first + steps; ++t) {
    b.nodes().clear_forces();
    b.advance(StepInfo{t, 1.0, 1});
  }
}

double max_speed_error(const RigidBody& b) {
  // node velocities against V + Omega x (x - X)
  const NodeSet& n = b.nodes();
  const Vec3 &X = b.centre(), &V = b.velocity(), &W = b.angular_velocity();
  double e = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double r[3] = {n.x[i] - X[0], n.y[i] - X[1], n.z[i] - X[2]};
    e = std::max({e, std::abs(n.vx[i] - (V[0] + W[1] * r[2] - W[2] * r[1])),
                  std::abs(n.vy[i] - (V[1] + W[2] * r[0] - W[0] * r[2])),
                  std::abs(n.vz[i] - (V[2] + W[0] * r[1] - W[1] * r[0]))});
  }
  return e;
}

std::string write_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p.string();
}

} // namespace

TEST_CASE("sphere and ellipsoid: nodes, outward surface, mass and inertia", "[rigid_body]") {
  RigidBodyParams p;
  p.center = {10, 11, 12};
  p.radius = 5;
  p.subdivisions = 2;
  p.density = 2.0;
  const RigidBody s("ball", p);
  CHECK(s.nodes().size() == 162);
  CHECK(s.surfaces().size() == 1);
  CHECK(s.surfaces()[0].face_count() == 320);
  CHECK(s.mass() == Approx(2.0 * 4.0 / 3.0 * kPi * 125));
  CHECK(s.body_inertia()[0] == Approx(0.4 * s.mass() * 25));
  CHECK(s.node_mass() == Approx(s.mass() / 162));
  CHECK(s.motion() == BodyMotion::fixed);
  CHECK(s.rigid());
  // outward: the signed volume of the triangles about the centre is positive and near 4/3 pi R^3
  const NodeSet& n = s.nodes();
  double vol = 0;
  const auto& f = s.surfaces()[0].faces;
  for (std::size_t k = 0; k < f.size(); k += 3) {
    const auto a = std::size_t(f[k]), b = std::size_t(f[k + 1]), c = std::size_t(f[k + 2]);
    const double ax = n.x[a] - 10, ay = n.y[a] - 11, az = n.z[a] - 12;
    const double bx = n.x[b] - 10, by = n.y[b] - 11, bz = n.z[b] - 12;
    const double cx = n.x[c] - 10, cy = n.y[c] - 11, cz = n.z[c] - 12;
    vol += (ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)) / 6;
  }
  CHECK(vol > 0.9 * 4.0 / 3.0 * kPi * 125);
  CHECK(vol < 4.0 / 3.0 * kPi * 125);
  RigidBodyParams e = p;
  e.shape = RigidShape::ellipsoid;
  e.semi_axes = {4, 2, 1};
  e.density = 1.0;
  const RigidBody el("egg", e);
  const double M = 4.0 / 3.0 * kPi * 8;
  CHECK(el.mass() == Approx(M));
  CHECK(el.body_inertia()[0] == Approx(M / 5 * (4 + 1)));
  CHECK(el.body_inertia()[1] == Approx(M / 5 * (16 + 1)));
  CHECK(el.body_inertia()[2] == Approx(M / 5 * (16 + 4)));
  double xmax = 0, zmax = 0;
  for (std::size_t i = 0; i < el.nodes().size(); ++i) {
    xmax = std::max(xmax, el.nodes().x[i] - 10);
    zmax = std::max(zmax, el.nodes().z[i] - 12);
  }
  CHECK(xmax == Approx(4));
  CHECK(zmax == Approx(1));
}

TEST_CASE("free body in vacuum: the applied load accelerates it at F/M and spins it at T/I",
          "[rigid_body][load]") {
  RigidBodyParams p;
  p.center = {0, 0, 0};
  p.radius = 3;
  p.subdivisions = 1;
  p.motion = BodyMotion::free;
  p.load.force = {2e-3, -1e-3, 0};
  p.load.torque = {0, 0, 4e-2};
  RigidBody b("ball", p);
  const double M = b.mass(), I = b.body_inertia()[2];
  const int n = 100;
  run(b, n);
  // semi-implicit Euler: V_n = n F/M, X_n = sum_k V_k = F/M n(n+1)/2
  CHECK(b.velocity()[0] == Approx(n * 2e-3 / M).epsilon(1e-12));
  CHECK(b.velocity()[1] == Approx(-n * 1e-3 / M).epsilon(1e-12));
  CHECK(b.centre()[0] == Approx(2e-3 / M * n * (n + 1) / 2).epsilon(1e-12));
  CHECK(b.angular_velocity()[2] == Approx(n * 4e-2 / I).epsilon(1e-12));
  CHECK(max_speed_error(b) < 1e-15);
  // the sum of the node forces is the hydrodynamic force: zero in vacuum (the load is apart)
  CHECK(b.force()[0] == 0.0);
  // kinetic energy (1/2) M V^2 + (1/2) I w^2
  const double V2 = b.velocity()[0] * b.velocity()[0] + b.velocity()[1] * b.velocity()[1];
  const double w = b.angular_velocity()[2];
  CHECK(b.kinetic_energy() == Approx(0.5 * M * V2 + 0.5 * I * w * w).epsilon(1e-12));
}

TEST_CASE("free body: node forces give force and torque, a ramp gives F ((R+1)/2 + H)",
          "[rigid_body][load]") {
  RigidBodyParams p;
  p.center = {1, 2, 3};
  p.radius = 2;
  p.subdivisions = 1;
  p.motion = BodyMotion::free;
  p.load.force = {0, 0, 5e-3};
  p.load.ramp_steps = 10;
  p.load.hold_steps = 5;
  p.load.start = 3;
  RigidBody b("ball", p);
  run(b, 40);
  // steps 3..12 ramp (sum 5.5), 13..17 full: F (5.5 + 5)
  CHECK(b.mass() * b.velocity()[2] == Approx(5e-3 * (5.5 + 5)).epsilon(1e-12));
  // node forces: a force on one node gives F and r x F
  RigidBody c("ball", p);
  NodeSet& n = c.nodes();
  n.clear_forces();
  n.fx[7] = 1e-3;
  const double ry = n.y[7] - 2, rz = n.z[7] - 3;
  c.advance(StepInfo{0, 1.0, 1});
  CHECK(c.force()[0] == 1e-3);
  CHECK(c.torque()[1] == Approx(rz * 1e-3));
  CHECK(c.torque()[2] == Approx(-ry * 1e-3));
}

TEST_CASE("free body: locked degrees of freedom stay at rest", "[rigid_body]") {
  RigidBodyParams p;
  p.shape = RigidShape::ellipsoid;
  p.semi_axes = {3, 2, 1.5};
  p.center = {0, 0, 0};
  p.subdivisions = 1;
  p.motion = BodyMotion::free;
  p.lock = {false, true, false, true, false, true}; // y, rx, rz
  p.load.force = {1e-3, 1e-3, 1e-3};
  p.load.torque = {1e-2, 1e-2, 1e-2};
  RigidBody b("egg", p);
  run(b, 50);
  CHECK(b.velocity()[1] == 0.0);
  CHECK(b.centre()[1] == 0.0);
  CHECK(b.angular_velocity()[0] == 0.0);
  CHECK(b.angular_velocity()[2] == 0.0);
  CHECK(b.velocity()[0] > 0);
  CHECK(b.angular_velocity()[1] > 0);
  CHECK(max_speed_error(b) < 1e-15);
}

TEST_CASE("free ellipsoid without torque: angular momentum exact, energy nearly", "[rigid_body]") {
  RigidBodyParams p;
  p.shape = RigidShape::ellipsoid;
  p.semi_axes = {3, 2, 1};
  p.center = {0, 0, 0};
  p.subdivisions = 1;
  p.motion = BodyMotion::free;
  p.angular_velocity = {1e-3, 2e-2, 1e-3}; // near the unstable intermediate axis
  RigidBody b("egg", p);
  const RigidInertia i0 = b.rigid_inertia();
  auto L = [](const RigidBody& r) {
    const RigidInertia in = r.rigid_inertia();
    const Vec3& w = r.angular_velocity();
    return Vec3{in.inertia[0] * w[0] + in.inertia[3] * w[1] + in.inertia[4] * w[2],
                in.inertia[3] * w[0] + in.inertia[1] * w[1] + in.inertia[5] * w[2],
                in.inertia[4] * w[0] + in.inertia[5] * w[1] + in.inertia[2] * w[2]};
  };
  const Vec3 L0 = L(b);
  const double e0 = b.kinetic_energy();
  run(b, 2000);
  const Vec3 L1 = L(b);
  for (std::size_t a = 0; a < 3; ++a)
    CHECK(L1[a] == Approx(L0[a]).margin(1e-12 * std::abs(L0[1])));
  // midpoint rotation: the energy error is second order (first order: +8 % here)
  CHECK(b.kinetic_energy() == Approx(e0).epsilon(1e-5));
  CHECK(b.rigid_inertia().mass == i0.mass);
  // it has turned (the inertia tensor in the world frame changed)
  CHECK(std::abs(b.rigid_inertia().inertia[0] - i0.inertia[0]) > 1e-3 * i0.inertia[0]);
}

TEST_CASE("prescribed motion: exact position and rotation of an oscillation", "[rigid_body]") {
  RigidBodyParams p;
  p.center = {5, 5, 5};
  p.radius = 2;
  p.subdivisions = 1;
  p.motion = BodyMotion::prescribed;
  p.velocity = {1e-3, 0, 0};
  p.oscillation_velocity = {0, 2e-2, 0};
  p.angular_velocity = {0, 0, 1e-2};
  p.oscillation_frequency = 1.0 / 400;
  p.oscillation_phase = 0.3;
  RigidBody b("osc", p);
  const NodeSet start = b.nodes();
  const int n = 250;
  run(b, n);
  const double w = 2 * kPi / 400;
  CHECK(b.centre()[0] == Approx(5 + 1e-3 * n).epsilon(1e-13));
  CHECK(b.centre()[1] ==
        Approx(5 + 2e-2 * (std::cos(0.3) - std::cos(w * n + 0.3)) / w).epsilon(1e-12));
  CHECK(b.velocity()[1] == Approx(2e-2 * std::sin(w * n + 0.3)).epsilon(1e-12));
  CHECK(max_speed_error(b) < 1e-15);
  // rotated by 1e-2 n about z: node 0's offset turned by that angle
  const double a0 = std::atan2(start.y[0] - 5, start.x[0] - 5);
  const double a1 = std::atan2(b.nodes().y[0] - b.centre()[1], b.nodes().x[0] - b.centre()[0]);
  CHECK(std::remainder(a1 - a0 - 1e-2 * n, 2 * kPi) == Approx(0).margin(1e-12));
  // forces do not move it
  RigidBody c("osc", p);
  for (int t = 0; t < n; ++t) {
    c.nodes().clear_forces();
    for (auto& f : c.nodes().fx)
      f = 1.0;
    c.advance(StepInfo{t, 1.0, 1});
  }
  CHECK(c.centre()[0] == b.centre()[0]);
  // fixed: never moves
  p.motion = BodyMotion::fixed;
  RigidBody d("wall", p);
  run(d, 10);
  CHECK(d.centre()[0] == 5.0);
  CHECK(d.kinetic_energy() == 0.0);
}

TEST_CASE("mesh files: OBJ cube and STL tetrahedron, mass properties, bad meshes",
          "[rigid_body][mesh]") {
  // unit cube [0,1]^3 as quads (fanned), mixed orientation is refused, outward is kept
  const std::string cube_obj = R"(# cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
)";
  const std::string cube = write_file("capsim_rigid_cube.obj", cube_obj);
  const body::SurfaceMesh m = body::read_surface_mesh(cube, "bodies[0].mesh_file");
  CHECK(m.vertices.size() == 8);
  CHECK(m.faces.size() == 12);
  const body::MassProperties mp = body::polyhedron_mass_properties(m);
  CHECK(mp.volume == Approx(1.0));
  CHECK(mp.centre[0] == Approx(0.5));
  CHECK(mp.inertia[0] == Approx(1.0 / 6));
  CHECK(mp.inertia[3] == Approx(0).margin(1e-14));
  RigidBodyParams p;
  p.shape = RigidShape::mesh;
  p.mesh_file = cube;
  p.mesh_scale = 4;
  p.center = {10, 10, 10};
  p.density = 0.5;
  const RigidBody b("box", p);
  CHECK(b.mass() == Approx(0.5 * 64));
  CHECK(b.body_inertia()[2] == Approx(0.5 * 64 * 32 / 12.0));
  double xmin = 1e9;
  for (double x : b.nodes().x)
    xmin = std::min(xmin, x);
  CHECK(xmin == Approx(8.0));
  // inward-wound STL tetrahedron: reoriented outward
  const std::string tet = write_file("capsim_rigid_tet.stl", R"(solid tet
facet normal 0 0 0
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 1 0
 endloop
endfacet
facet normal 0 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 1
  vertex 1 0 0
 endloop
endfacet
facet normal 0 0 0
 outer loop
  vertex 0 0 0
  vertex 0 1 0
  vertex 0 0 1
 endloop
endfacet
facet normal 0 0 0
 outer loop
  vertex 1 0 0
  vertex 0 0 1
  vertex 0 1 0
 endloop
endfacet
endsolid tet
)");
  const body::SurfaceMesh t = body::read_surface_mesh(tet, "k");
  CHECK(t.vertices.size() == 4);
  CHECK(body::polyhedron_mass_properties(t).volume == Approx(1.0 / 6));
  // an open surface (the cube without its last face) is refused at the key
  const std::string open =
      write_file("capsim_rigid_open.obj", cube_obj.substr(0, cube_obj.rfind("f 4 1 5 8")));
  try {
    (void)body::read_surface_mesh(open, "bodies[0].mesh_file");
    FAIL("an open surface was accepted");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies[0].mesh_file");
  }
  CHECK_THROWS_AS(body::read_surface_mesh("/nonexistent/capsim.obj", "k"), IoError);
}

TEST_CASE("registry: schema, motions, mesh key check, memory and sizes", "[rigid_body]") {
  Registry reg;
  modules::register_rigid_body(reg);
  const auto& info = reg.body("rigid_body");
  for (const char* key :
       {"shape", "center", "radius", "semi_axes", "subdivisions", "mesh_file", "density", "motion",
        "velocity", "angular_velocity", "oscillation_frequency", "lock_x", "lock_rz", "load_force",
        "load_torque", "load_ramp_steps"})
    CHECK(info.schema.find(key) != nullptr);
  BuildContext ctx;
  ctx.name = "ball";
  ctx.key_path = "bodies[0]";
  const ParamSet ps = ParamSet::from(
      info.schema, {{"motion", std::string("free")}, {"lock_z", true}, {"radius", 3.0}},
      "bodies[0]");
  auto b = info.create(ps, ctx);
  CHECK(b->motion() == BodyMotion::free);
  CHECK(b->memory_bytes() <= info.memory_estimate(ps));
  CHECK(info.sizes(ps).nodes == b->nodes().size());
  CHECK(info.sizes(ps).volume == Approx(4.0 / 3.0 * kPi * 27));
  GroupReport r;
  b->report(r, Units::paper());
  CHECK(r.find("ball.mass") != nullptr);
  try {
    info.create(ParamSet::from(info.schema, {{"shape", std::string("mesh")}}, "bodies[0]"), ctx);
    FAIL("shape mesh without a file was accepted");
  } catch (const ConfigError& e) {
    CHECK(e.key_path() == "bodies[0].mesh_file");
  }
  CHECK_THROWS_AS(ParamSet::from(info.schema, {{"motion", std::string("rolling")}}, "b"),
                  ConfigError);
  CHECK_THROWS_AS(ParamSet::from(info.schema, {{"density", 0.0}}, "b"), ConfigError);
}
