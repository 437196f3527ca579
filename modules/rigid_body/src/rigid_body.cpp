// rigid_body: geometry, mass properties, motion, checkpoint and registration of the rigid body.
#include <capsim/body/rigid_body.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>
#include <capsim/solid/icosphere.hpp>

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace capsim::body {

namespace {

constexpr double kPi = std::numbers::pi;

/// 3x3 rotation matrix of the unit quaternion (w, x, y, z).
void rotation(const std::array<double, 4>& q, double R[3][3]) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  R[0][0] = 1 - 2 * (y * y + z * z), R[0][1] = 2 * (x * y - w * z), R[0][2] = 2 * (x * z + w * y);
  R[1][0] = 2 * (x * y + w * z), R[1][1] = 1 - 2 * (x * x + z * z), R[1][2] = 2 * (y * z - w * x);
  R[2][0] = 2 * (x * z - w * y), R[2][1] = 2 * (y * z + w * x), R[2][2] = 1 - 2 * (x * x + y * y);
}

/// q <- exp(theta/2) q: the rotation by the world-frame rotation vector theta, then q.
void rotate(std::array<double, 4>& q, const Vec3& th) {
  const double a = std::sqrt(th[0] * th[0] + th[1] * th[1] + th[2] * th[2]);
  if (a == 0.0) return;
  const double c = std::cos(0.5 * a), s = std::sin(0.5 * a) / a;
  const double dw = c, dx = s * th[0], dy = s * th[1], dz = s * th[2];
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  q[0] = dw * w - dx * x - dy * y - dz * z;
  q[1] = dw * x + w * dx + (dy * z - dz * y);
  q[2] = dw * y + w * dy + (dz * x - dx * z);
  q[3] = dw * z + w * dz + (dx * y - dy * x);
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& c4 : q)
    c4 /= n;
}

const char* shape_name(RigidShape s) {
  return s == RigidShape::sphere ? "sphere" : s == RigidShape::ellipsoid ? "ellipsoid" : "mesh";
}

/// The surface (unit-density mass properties included) of the parameters' shape, body frame
/// with the centre of mass at the origin.
struct Shape {
  SurfaceMesh mesh;
  MassProperties unit; ///< density 1
};

Shape make_shape(const RigidBodyParams& p, const std::string& key_path) {
  Shape s;
  if (p.shape == RigidShape::mesh) {
    const std::string key = key_path.empty() ? "mesh_file" : key_path + ".mesh_file";
    s.mesh = read_surface_mesh(p.mesh_file, key);
    for (Vec3& v : s.mesh.vertices)
      for (double& c : v)
        c *= p.mesh_scale;
    s.unit = polyhedron_mass_properties(s.mesh);
    for (Vec3& v : s.mesh.vertices)
      for (int a = 0; a < 3; ++a)
        v[std::size_t(a)] -= s.unit.centre[std::size_t(a)];
    s.unit.centre = {0, 0, 0};
    return s;
  }
  const solid::Icosphere ico = solid::make_icosphere(p.subdivisions);
  const Vec3 ax = p.shape == RigidShape::sphere ? Vec3{p.radius, p.radius, p.radius} : p.semi_axes;
  s.mesh.vertices.reserve(ico.vertices.size());
  for (const Vec3& v : ico.vertices)
    s.mesh.vertices.push_back({ax[0] * v[0], ax[1] * v[1], ax[2] * v[2]});
  s.mesh.faces = ico.faces;
  // The body the triangulation approximates: analytic mass properties.
  const double a = ax[0], b = ax[1], c = ax[2];
  s.unit.volume = 4.0 / 3.0 * kPi * a * b * c;
  s.unit.inertia = {s.unit.volume / 5 * (b * b + c * c),
                    s.unit.volume / 5 * (a * a + c * c),
                    s.unit.volume / 5 * (a * a + b * b),
                    0,
                    0,
                    0};
  return s;
}

} // namespace

double surface_area(const SurfaceMesh& m) {
  double area = 0;
  for (const auto& f : m.faces) {
    const Vec3 &a = m.vertices[std::size_t(f[0])], &b = m.vertices[std::size_t(f[1])],
               &c = m.vertices[std::size_t(f[2])];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return area;
}

// ---------------------------------------------------------------------------------------------
// Mass properties of a closed polyhedron (tetrahedra from the origin; second moments
// int x_i x_j dV = V/20 (sum_k p_k,i p_k,j + s_i s_j) over the vertices p_k of each, s = sum p_k).

MassProperties polyhedron_mass_properties(const SurfaceMesh& m) {
  MassProperties r;
  double vol = 0, c[3] = {0, 0, 0}, S[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (const auto& f : m.faces) {
    const Vec3 &a = m.vertices[std::size_t(f[0])], &b = m.vertices[std::size_t(f[1])],
               &d = m.vertices[std::size_t(f[2])];
    const double v = (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
                      a[2] * (b[0] * d[1] - b[1] * d[0])) /
                     6.0;
    vol += v;
    for (int i = 0; i < 3; ++i)
      c[i] += v * (a[std::size_t(i)] + b[std::size_t(i)] + d[std::size_t(i)]) / 4.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const auto I = std::size_t(i), J = std::size_t(j);
        const double s = (a[I] + b[I] + d[I]) * (a[J] + b[J] + d[J]);
        S[i][j] += v / 20.0 * (a[I] * a[J] + b[I] * b[J] + d[I] * d[J] + s);
      }
  }
  r.volume = vol;
  if (vol <= 0) return r;
  for (int i = 0; i < 3; ++i)
    r.centre[std::size_t(i)] = c[i] / vol;
  double C[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      C[i][j] = S[i][j] - vol * r.centre[std::size_t(i)] * r.centre[std::size_t(j)];
  const double tr = C[0][0] + C[1][1] + C[2][2];
  r.inertia = {tr - C[0][0], tr - C[1][1], tr - C[2][2], -C[0][1], -C[0][2], -C[1][2]};
  return r;
}

// ---------------------------------------------------------------------------------------------
// Parameters

Schema rigid_body_schema() {
  Schema s;
  s.choice("shape", "sphere", {"sphere", "ellipsoid", "mesh"},
           "surface: icosphere sphere or ellipsoid, or a closed mesh from mesh_file");
  s.vec3("center", {16.0, 16.0, 16.0}, -1e9, 1e9, "dx", "initial centre of mass");
  s.real("radius", 4.0, 0.0, 1e6, "dx", "sphere radius R", true);
  s.vec3("semi_axes", {4.0, 4.0, 4.0}, 1e-6, 1e6, "dx",
         "ellipsoid semi-axes a, b, c along x, y, z (body frame = scene axes at the start)");
  s.integer("subdivisions", 3, 0, 7, "1",
            "icosphere level of sphere and ellipsoid: 10*4^s+2 nodes (edges ~ 1.1 R / 2^s)");
  s.text("mesh_file", "", "ASCII STL or OBJ file of a closed surface (shape mesh)");
  s.real("mesh_scale", 1.0, 0.0, 1e9, "dx", "length of one mesh-file unit", true);
  s.real("density", 1.0, 0.0, 1e12, "m/dx^3",
         "mass density (1: the lattice fluid's rest density, neutrally buoyant)", true);
  s.choice("motion", "fixed", {"fixed", "prescribed", "free"},
           "fixed (never moves), prescribed (velocity and angular velocity given), free "
           "(moved by the total force and torque)");
  s.vec3("velocity", {0, 0, 0}, -10, 10, "dx/dt",
         "prescribed: constant part of V(t); free: initial velocity");
  s.vec3("angular_velocity", {0, 0, 0}, -10, 10, "1/dt",
         "prescribed: constant part of Omega(t); free: initial angular velocity");
  s.vec3("oscillation_velocity", {0, 0, 0}, -10, 10, "dx/dt",
         "prescribed: amplitude A of V(t) = velocity + A sin(2 pi f t + phase)");
  s.vec3("oscillation_angular_velocity", {0, 0, 0}, -10, 10, "1/dt",
         "prescribed: amplitude of Omega(t) = angular_velocity + A sin(2 pi f t + phase)");
  s.real("oscillation_frequency", 0.0, 0.0, 0.5, "1/dt", "prescribed: frequency f");
  s.real("oscillation_phase", 0.0, -1e3, 1e3, "rad", "prescribed: phase of the oscillation");
  for (const char* k : {"lock_x", "lock_y", "lock_z"})
    s.boolean(k, false,
              fmt::format("free: hold the velocity along {} at 0", std::string_view(k).substr(5)));
  for (const char* k : {"lock_rx", "lock_ry", "lock_rz"})
    s.boolean(k, false,
              fmt::format("free: hold the angular velocity about {} at 0",
                          std::string_view(k).substr(6)));
  solid::add_applied_load_schema(s);
  for (const char* k : {"velocity", "angular_velocity", "oscillation_velocity",
                        "oscillation_angular_velocity", "oscillation_frequency"})
    s.time_scaling(k, 1);
  return s;
}

RigidBodyParams rigid_body_params(const ParamSet& p, const std::string& path) {
  RigidBodyParams r;
  const std::string& shape = p.text("shape");
  r.shape = shape == "ellipsoid" ? RigidShape::ellipsoid
            : shape == "mesh"    ? RigidShape::mesh
                                 : RigidShape::sphere;
  r.center = p.vec3("center");
  r.radius = p.real("radius");
  r.semi_axes = p.vec3("semi_axes");
  r.subdivisions = static_cast<int>(p.integer("subdivisions"));
  r.mesh_file = p.text("mesh_file");
  r.mesh_scale = p.real("mesh_scale");
  r.density = p.real("density");
  const std::string& m = p.text("motion");
  r.motion = m == "free"         ? BodyMotion::free
             : m == "prescribed" ? BodyMotion::prescribed
                                 : BodyMotion::fixed;
  r.velocity = p.vec3("velocity");
  r.angular_velocity = p.vec3("angular_velocity");
  r.oscillation_velocity = p.vec3("oscillation_velocity");
  r.oscillation_angular_velocity = p.vec3("oscillation_angular_velocity");
  r.oscillation_frequency = p.real("oscillation_frequency");
  r.oscillation_phase = p.real("oscillation_phase");
  const char* locks[6] = {"lock_x", "lock_y", "lock_z", "lock_rx", "lock_ry", "lock_rz"};
  for (std::size_t a = 0; a < 6; ++a)
    r.lock[a] = p.boolean(locks[a]);
  r.load = solid::applied_load_params(p);
  const std::string at = path.empty() ? p.path() : path;
  if (r.shape == RigidShape::mesh && r.mesh_file.empty())
    throw ConfigError(at.empty() ? "mesh_file" : at + ".mesh_file", "\"\"",
                      "the path of an ASCII STL or OBJ file", "", "shape mesh needs a mesh file");
  return r;
}

// ---------------------------------------------------------------------------------------------
// The body

RigidBody::RigidBody(std::string name, const RigidBodyParams& p, std::string key_path)
    : ElasticBody(std::move(name)), p_(p), key_path_(std::move(key_path)) {
  const Shape s = make_shape(p_, key_path_);
  const std::size_t N = s.mesh.vertices.size();
  nodes_.resize(N);
  bx_.resize(N);
  by_.resize(N);
  bz_.resize(N);
  for (std::size_t i = 0; i < N; ++i) {
    bx_[i] = s.mesh.vertices[i][0];
    by_[i] = s.mesh.vertices[i][1];
    bz_[i] = s.mesh.vertices[i][2];
  }
  Surface outer{"outer", 3, {}};
  outer.faces.reserve(3 * s.mesh.faces.size());
  for (const auto& f : s.mesh.faces)
    outer.faces.insert(outer.faces.end(), {f[0], f[1], f[2]});
  surfaces_ = {std::move(outer)};
  adhesive_.resize(N);
  for (std::size_t i = 0; i < N; ++i)
    adhesive_[i] = std::int32_t(i);
  volume_ = s.unit.volume;
  mass_ = p_.density * volume_;
  for (std::size_t k = 0; k < 6; ++k)
    Ib_[k] = p_.density * s.unit.inertia[k];
  X_ = p_.center;
  if (p_.motion == BodyMotion::prescribed) {
    prescribed_motion(0.0, V_, W_);
  } else if (p_.motion == BodyMotion::free) {
    V_ = p_.velocity;
    for (std::size_t a = 0; a < 3; ++a)
      if (p_.lock[a]) V_[a] = 0.0;
    W_ = p_.angular_velocity;
    double I[3][3];
    world_inertia(I);
    for (int a = 0; a < 3; ++a)
      L_[std::size_t(a)] = I[a][0] * W_[0] + I[a][1] * W_[1] + I[a][2] * W_[2];
    omega_from_momentum();
  }
  place_nodes();
}

void RigidBody::world_inertia(double I[3][3]) const {
  double R[3][3];
  rotation(q_, R);
  const double B[3][3] = {
      {Ib_[0], Ib_[3], Ib_[4]}, {Ib_[3], Ib_[1], Ib_[5]}, {Ib_[4], Ib_[5], Ib_[2]}};
  double RB[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      RB[i][j] = R[i][0] * B[0][j] + R[i][1] * B[1][j] + R[i][2] * B[2][j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      I[i][j] = RB[i][0] * R[j][0] + RB[i][1] * R[j][1] + RB[i][2] * R[j][2];
}

// Omega from L on the unlocked rotational components (I_ff Omega_f = L_f), 0 on the locked
// ones, then L := I_w Omega (the locked components of L are what the constraint holds).
void RigidBody::omega_from_momentum() {
  double I[3][3];
  world_inertia(I);
  int idx[3], nf = 0;
  for (int a = 0; a < 3; ++a)
    if (!p_.lock[std::size_t(3 + a)]) idx[nf++] = a;
  W_ = {0, 0, 0};
  if (nf > 0) {
    // at most 3x3: stack storage, no allocation in the time loop
    using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
    using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;
    Mat A(nf, nf);
    Vec b(nf);
    for (int i = 0; i < nf; ++i) {
      b[i] = L_[std::size_t(idx[i])];
      for (int j = 0; j < nf; ++j)
        A(i, j) = I[idx[i]][idx[j]];
    }
    const Vec w = A.ldlt().solve(b);
    for (int i = 0; i < nf; ++i)
      W_[std::size_t(idx[i])] = w[i];
  }
  for (int a = 0; a < 3; ++a)
    if (p_.lock[std::size_t(3 + a)])
      L_[std::size_t(a)] = I[a][0] * W_[0] + I[a][1] * W_[1] + I[a][2] * W_[2];
}

void RigidBody::prescribed_motion(double t, Vec3& v, Vec3& w) const {
  const double s = std::sin(2 * kPi * p_.oscillation_frequency * t + p_.oscillation_phase);
  for (std::size_t a = 0; a < 3; ++a) {
    v[a] = p_.velocity[a] + p_.oscillation_velocity[a] * s;
    w[a] = p_.angular_velocity[a] + p_.oscillation_angular_velocity[a] * s;
  }
}

void RigidBody::place_nodes() {
  double R[3][3];
  rotation(q_, R);
  NodeSet& n = nodes_;
  const std::size_t N = n.size();
  for (std::size_t i = 0; i < N; ++i) {
    const double rx = R[0][0] * bx_[i] + R[0][1] * by_[i] + R[0][2] * bz_[i];
    const double ry = R[1][0] * bx_[i] + R[1][1] * by_[i] + R[1][2] * bz_[i];
    const double rz = R[2][0] * bx_[i] + R[2][1] * by_[i] + R[2][2] * bz_[i];
    n.x[i] = X_[0] + rx;
    n.y[i] = X_[1] + ry;
    n.z[i] = X_[2] + rz;
    n.vx[i] = V_[0] + W_[1] * rz - W_[2] * ry;
    n.vy[i] = V_[1] + W_[2] * rx - W_[0] * rz;
    n.vz[i] = V_[2] + W_[0] * ry - W_[1] * rx;
  }
}

void RigidBody::check_stability(double /*dt*/) const {
  // No springs and no node dynamics: no time step to refuse. The explicit coupling's guard
  // judges a free body's rigid motion (motion(), rigid_inertia()); the coupling's wall Mach
  // stop watches a prescribed body's speed.
}

void RigidBody::advance(const StepInfo& step) {
  // Total node force and its moment about X at t_n.
  const NodeSet& n = nodes_;
  double F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double rx = n.x[i] - X_[0], ry = n.y[i] - X_[1], rz = n.z[i] - X_[2];
    F[0] += n.fx[i];
    F[1] += n.fy[i];
    F[2] += n.fz[i];
    T[0] += ry * n.fz[i] - rz * n.fy[i];
    T[1] += rz * n.fx[i] - rx * n.fz[i];
    T[2] += rx * n.fy[i] - ry * n.fx[i];
  }
  F_ = {F[0], F[1], F[2]};
  T_ = {T[0], T[1], T[2]};
  const double dt = step.dt;
  switch (p_.motion) {
  case BodyMotion::deformable:   // (not a rigid_body motion)
  case BodyMotion::fixed: break; // (nodes re-placed: the rigid shape is restored)
  case BodyMotion::prescribed: {
    const double t0 = double(step.step) * dt, t1 = t0 + dt;
    // exact integrals of V(t) and Omega(t) over [t0, t1]
    const double om = 2 * kPi * p_.oscillation_frequency, ph = p_.oscillation_phase;
    const double I =
        om > 0 ? (std::cos(om * t0 + ph) - std::cos(om * t1 + ph)) / om : std::sin(ph) * dt;
    Vec3 th;
    for (std::size_t a = 0; a < 3; ++a) {
      X_[a] += p_.velocity[a] * dt + p_.oscillation_velocity[a] * I;
      th[a] = p_.angular_velocity[a] * dt + p_.oscillation_angular_velocity[a] * I;
    }
    rotate(q_, th);
    prescribed_motion(t1, V_, W_);
    break;
  }
  case BodyMotion::free: {
    const double f = p_.load.active() ? p_.load.factor(step.step) : 0.0;
    for (std::size_t a = 0; a < 3; ++a) {
      const double Fa = F[a] + f * p_.load.force[a];
      V_[a] = p_.lock[a] ? 0.0 : V_[a] + dt * Fa / mass_;
      X_[a] += dt * V_[a];
      L_[a] += dt * (T[a] + f * p_.load.torque[a]);
    }
    // Rotation by the midpoint rule: Omega at q_n, a half step to q_{n+1/2}, Omega there,
    // the whole step with it (second order for a torque-free asymmetric body; L is exact).
    const std::array<double, 4> q0 = q_;
    omega_from_momentum(); // at q_n
    rotate(q_, {0.5 * dt * W_[0], 0.5 * dt * W_[1], 0.5 * dt * W_[2]});
    omega_from_momentum(); // at q_{n+1/2}
    const Vec3 w_half = W_;
    q_ = q0;
    rotate(q_, {dt * w_half[0], dt * w_half[1], dt * w_half[2]});
    omega_from_momentum(); // at q_{n+1}
    break;
  }
  }
  place_nodes();
}

RigidInertia RigidBody::rigid_inertia() const {
  RigidInertia r;
  r.mass = mass_;
  double I[3][3];
  world_inertia(I);
  r.inertia[0] = I[0][0], r.inertia[1] = I[1][1], r.inertia[2] = I[2][2];
  r.inertia[3] = I[0][1], r.inertia[4] = I[0][2], r.inertia[5] = I[1][2];
  r.centre = X_;
  return r;
}

double RigidBody::kinetic_energy() const {
  double I[3][3];
  world_inertia(I);
  double rot = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      rot += W_[std::size_t(i)] * I[i][j] * W_[std::size_t(j)];
  return 0.5 * mass_ * (V_[0] * V_[0] + V_[1] * V_[1] + V_[2] * V_[2]) + 0.5 * rot;
}

void RigidBody::report(GroupReport& r, const Units& units) const {
  const std::string n = name() + ".";
  r.ok(n + "nodes", double(nodes_.size()),
       fmt::format("{} surface nodes, {} triangles ({})", nodes_.size(), surfaces_[0].face_count(),
                   shape_name(p_.shape)));
  r.ok(n + "volume", volume_,
       fmt::format("body volume [dx^3] ({:.4g} um^3)",
                   volume_ * std::pow(units.length_m(1.0) * 1e6, 3)));
  r.ok(n + "mass", mass_,
       fmt::format("total mass [m] (density {} m/dx^3; motion {})", p_.density,
                   to_string(p_.motion)));
  if (p_.load.active() && p_.motion != BodyMotion::free)
    r.warn(
        n + "load", 0.0, "applied load (load_force, load_torque)",
        fmt::format("motion {} ignores the applied load: use motion: free", to_string(p_.motion)));
}

void RigidBody::observe(Observables& out) const {
  static constexpr const char* ax[3] = {"x", "y", "z"};
  for (std::size_t a = 0; a < 3; ++a)
    out.add(fmt::format("com_{}", ax[a]), "dx", X_[a]);
  for (std::size_t a = 0; a < 3; ++a)
    out.add(fmt::format("vcom_{}", ax[a]), "dx/dt", V_[a]);
  for (std::size_t a = 0; a < 3; ++a)
    out.add(fmt::format("omega_{}", ax[a]), "1/dt", W_[a]);
  for (std::size_t a = 0; a < 3; ++a)
    out.add(fmt::format("force_{}", ax[a]), "m*dx/dt^2", F_[a]);
  for (std::size_t a = 0; a < 3; ++a)
    out.add(fmt::format("torque_{}", ax[a]), "m*dx^2/dt^2", T_[a]);
  out.add("e_kinetic", "m*dx^2/dt^2", kinetic_energy());
}

std::size_t RigidBody::memory_bytes() const {
  std::size_t b = nodes_.memory_bytes() + 3 * bx_.size() * sizeof(double) +
                  adhesive_.size() * sizeof(std::int32_t);
  for (const Surface& s : surfaces_)
    b += s.faces.size() * sizeof(std::int32_t);
  return b;
}

void RigidBody::save_extra_state(StateWriter& out) const {
  double s[22];
  for (std::size_t a = 0; a < 3; ++a) {
    s[a] = X_[a], s[3 + a] = V_[a], s[6 + a] = W_[a], s[9 + a] = L_[a];
    s[12 + a] = F_[a], s[15 + a] = T_[a];
  }
  for (std::size_t k = 0; k < 4; ++k)
    s[18 + k] = q_[k];
  out.put("rigid_state", std::span<const double>(s));
}

void RigidBody::load_extra_state(StateReader& in) {
  double s[22];
  in.get("rigid_state", std::span<double>(s));
  for (std::size_t a = 0; a < 3; ++a) {
    X_[a] = s[a], V_[a] = s[3 + a], W_[a] = s[6 + a], L_[a] = s[9 + a];
    F_[a] = s[12 + a], T_[a] = s[15 + a];
  }
  for (std::size_t k = 0; k < 4; ++k)
    q_[k] = s[18 + k];
}

} // namespace capsim::body

namespace capsim::modules {

void register_rigid_body(Registry& registry) {
  ModuleInfo<ElasticBody> info;
  info.name = "rigid_body";
  info.summary = "Rigid particle or obstacle (sphere, ellipsoid, closed mesh): fixed, "
                 "prescribed or free motion";
  info.schema = body::rigid_body_schema();
  info.create = [](const ParamSet& p, const BuildContext& ctx) -> std::unique_ptr<ElasticBody> {
    return std::make_unique<body::RigidBody>(ctx.name, body::rigid_body_params(p, ctx.key_path),
                                             ctx.key_path);
  };
  // Node count and triangles from the parameters alone (a mesh file is read: cheap).
  auto counts = [](const body::RigidBodyParams& rp, std::size_t& nodes, std::size_t& faces) {
    if (rp.shape == body::RigidShape::mesh) {
      const body::SurfaceMesh m = body::read_surface_mesh(rp.mesh_file, "mesh_file");
      nodes = m.vertices.size();
      faces = m.faces.size();
      return;
    }
    const std::size_t q = std::size_t(1) << (2 * std::size_t(rp.subdivisions));
    nodes = 10 * q + 2;
    faces = 20 * q;
  };
  info.memory_estimate = [counts](const ParamSet& p) {
    std::size_t nodes = 0, faces = 0;
    counts(body::rigid_body_params(p), nodes, faces);
    return nodes * (9 * sizeof(double) + 1) + 3 * nodes * sizeof(double) +
           nodes * sizeof(std::int32_t) + 3 * faces * sizeof(std::int32_t);
  };
  info.sizes = [counts](const ParamSet& p) {
    const body::RigidBodyParams rp = body::rigid_body_params(p);
    ModuleSizes z;
    counts(rp, z.nodes, z.surface_triangles);
    z.adhesive_nodes = z.nodes;
    const double pi = std::numbers::pi;
    if (rp.shape == body::RigidShape::mesh) {
      body::SurfaceMesh m = body::read_surface_mesh(rp.mesh_file, "mesh_file");
      for (Vec3& v : m.vertices)
        for (double& c : v)
          c *= rp.mesh_scale;
      z.surface_area = body::surface_area(m);
      z.volume = body::polyhedron_mass_properties(m).volume;
    } else {
      const Vec3 a = rp.shape == body::RigidShape::sphere ? Vec3{rp.radius, rp.radius, rp.radius}
                                                          : rp.semi_axes;
      // Knud Thomsen's approximation of the ellipsoid's area (exact for a sphere, < 1.1 %)
      const double e = 1.6075;
      z.surface_area = 4 * pi *
                       std::pow((std::pow(a[0] * a[1], e) + std::pow(a[0] * a[2], e) +
                                 std::pow(a[1] * a[2], e)) /
                                    3.0,
                                1.0 / e);
      z.volume = 4.0 / 3.0 * pi * a[0] * a[1] * a[2];
    }
    return z;
  };
  info.properties = [](const ParamSet& p) {
    const body::RigidBodyParams rp = body::rigid_body_params(p);
    Properties props;
    if (rp.shape == body::RigidShape::mesh) return props;
    const Vec3 a =
        rp.shape == body::RigidShape::sphere ? Vec3{rp.radius, rp.radius, rp.radius} : rp.semi_axes;
    props["radius"] = std::cbrt(a[0] * a[1] * a[2]); // volume-equivalent radius
    props["top"] = rp.center[2] + a[2];
    props["bottom"] = rp.center[2] - a[2];
    props["mass"] = rp.density * 4.0 / 3.0 * std::numbers::pi * a[0] * a[1] * a[2];
    return props;
  };
  info.doc = "A rigid body's closed surface (icosphere sphere or ellipsoid, or an ASCII STL / "
             "OBJ mesh), its nodes moving as x_i = X + R(q) b_i, v_i = V + Omega x (x_i - X). "
             "motion: fixed, prescribed (constant + sinusoidal V and Omega, integrated exactly) "
             "or free (semi-implicit Euler of M dV/dt = F, dL/dt = T with the summed node forces "
             "and the applied load; each degree of freedom lockable); mass and inertia from "
             "density (neutrally buoyant by default). See docs/modules/rigid_body.md.";
  registry.add_body(std::move(info));
}

} // namespace capsim::modules
