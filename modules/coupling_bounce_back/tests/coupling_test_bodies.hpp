// coupling_test_bodies.hpp -- test doubles for the bounce_back coupling (tests and tools only):
//   GeomFluid   a Fluid that only has flags and D3Q19 directions (geometry tests, no LBM);
//   RigidSphere a triangulated sphere (icosphere), optionally with an inner layer (a shell of
//               given thickness enclosing fluid), that is pinned, moves with a prescribed
//               velocity, or moves freely as a rigid body under the hydrodynamic force/torque;
//   Plate       a flat quad surface (normal up) spanning the periodic box, at rest or sliding.
#pragma once

#include <capsim/core/error.hpp>
#include <capsim/interfaces/elastic_body.hpp>
#include <capsim/interfaces/fluid.hpp>
#include <capsim/solid/icosphere.hpp>

#include <array>
#include <cmath>
#include <utility>
#include <vector>

namespace capsim::cbtest {

inline constexpr int kC[19][3] = {{0, 0, 0},   {1, 0, 0},  {0, 1, 0},   {0, 0, 1},   {1, 1, 0},
                                  {1, -1, 0},  {1, 0, 1},  {1, 0, -1},  {0, 1, 1},   {0, 1, -1},
                                  {-1, 0, 0},  {0, -1, 0}, {0, 0, -1},  {-1, -1, 0}, {-1, 1, 0},
                                  {-1, 0, -1}, {-1, 0, 1}, {0, -1, -1}, {0, -1, 1}};

/// Geometry-only fluid: flags, directions, weights; every cell at rho = 1, u = 0. z_periodic:
/// no walls (periodic in z too).
class GeomFluid final : public Fluid {
public:
  GeomFluid(int nx, int ny, int nz, bool z_periodic = false)
      : e_{nx, ny, nz}, z_periodic_(z_periodic) {
    flags_.assign(e_.cells(), cell_fluid);
    regions_.assign(e_.cells(), 0);
    rho_.assign(e_.cells(), 1.0);
    u_.assign(e_.cells(), 0.0);
  }
  std::string_view model() const override { return "geom"; }
  GridExtent extent() const override { return e_; }
  bool periodic_z() const override { return z_periodic_; }
  int directions() const override { return 19; }
  std::span<const int> direction(int q) const override { return {kC[q], 3}; }
  double weight(int q) const override {
    return q == 0 ? 1.0 / 3 : (q <= 3 || (q >= 10 && q <= 12) ? 1.0 / 18 : 1.0 / 36);
  }
  void apply_boundaries(const StepInfo&, BoundaryLinks*) override {}
  void collide_stream(const StepInfo&) override {}
  FluidFields fields() const override { return {rho_, u_, u_, u_, flags_}; }
  std::span<std::uint8_t> cell_flags() override { return flags_; }
  void reinitialise(std::span<const std::int64_t> cells, std::span<const double>,
                    std::span<const double>, std::span<const double>,
                    std::span<const double>) override {
    reinitialised += cells.size();
  }
  std::span<std::uint16_t> cell_regions() override { return regions_; }
  void add_density(std::span<const double> drho) override {
    if (density_added.size() < drho.size()) density_added.resize(drho.size(), 0.0);
    for (std::size_t r = 0; r < drho.size(); ++r)
      density_added[r] += drho[r];
  }
  std::int64_t find_non_finite() const override { return -1; }
  void totals(double& m, double& px, double& py, double& pz) const override {
    m = 0;
    for (std::size_t i = 0; i < flags_.size(); ++i)
      if (flags_[i] == cell_fluid)
        m += 1.0 + (regions_[i] < density_added.size() ? density_added[regions_[i]] : 0.0);
    px = py = pz = 0;
  }
  void report(GroupReport&, const Units&) const override {}
  void observe(Observables&) const override {}
  std::size_t memory_bytes() const override { return 0; }
  std::size_t reinitialised = 0;
  std::vector<double> density_added; // per region label

private:
  GridExtent e_;
  bool z_periodic_;
  std::vector<std::uint8_t> flags_;
  std::vector<std::uint16_t> regions_;
  std::vector<double> rho_, u_;
};

/// Unit icosphere subdivided `level` times, faces counter-clockwise seen from outside (the
/// core's generator, capsim/solid/icosphere.hpp).
inline void icosphere(int level, std::vector<std::array<double, 3>>& v,
                      std::vector<std::array<std::int32_t, 3>>& f) {
  solid::Icosphere s = solid::make_icosphere(level);
  v = std::move(s.vertices);
  f = std::move(s.faces);
}

/// Rigid triangulated sphere. mode: pinned (never moves), prescribed (moves with V, Omega),
/// free (rigid-body dynamics under the external forces, mass M, inertia I).
class RigidSphere final : public ElasticBody {
public:
  enum class Mode { pinned, prescribed, free };
  RigidSphere(std::string name, std::array<double, 3> centre, double radius, int level,
              double inner_radius = 0.0)
      : ElasticBody(std::move(name)), c_(centre) {
    std::vector<std::array<double, 3>> v;
    std::vector<std::array<std::int32_t, 3>> f;
    icosphere(level, v, f);
    const std::size_t nv = v.size();
    const int layers = inner_radius > 0 ? 2 : 1;
    nodes_.resize(nv * std::size_t(layers));
    r0_.resize(nodes_.size());
    for (int l = 0; l < layers; ++l)
      for (std::size_t i = 0; i < nv; ++i) {
        const double r = l == 0 ? radius : inner_radius;
        r0_[l * nv + i] = {r * v[i][0], r * v[i][1], r * v[i][2]};
      }
    Surface outer{"outer", 3, {}};
    for (auto& x : f)
      outer.faces.insert(outer.faces.end(), {x[0], x[1], x[2]});
    surfaces_.push_back(outer);
    if (layers == 2) {
      Surface inner{"inner", 3, {}};
      const auto o = std::int32_t(nv);
      for (auto& x : f)
        inner.faces.insert(inner.faces.end(), {x[0] + o, x[2] + o, x[1] + o});
      surfaces_.push_back(inner);
    }
    for (std::size_t i = 0; i < nv; ++i)
      adhesive_.push_back(std::int32_t(i));
    place();
  }
  std::string_view model() const override { return "rigid_sphere"; }
  std::span<const Surface> surfaces() const override { return surfaces_; }
  std::span<const std::int32_t> adhesive_nodes() const override { return adhesive_; }
  // Rigid by design: the coupling's guard reads motion() and rigid_inertia(); the node mass is
  // the mass shared over the nodes.
  double node_mass() const override { return mass_ / double(nodes_.size()); }
  BodyMotion motion() const override {
    return mode == Mode::free         ? BodyMotion::free
           : mode == Mode::prescribed ? BodyMotion::prescribed
                                      : BodyMotion::fixed;
  }
  RigidInertia rigid_inertia() const override {
    RigidInertia r;
    r.mass = mass_;
    r.inertia[0] = r.inertia[1] = r.inertia[2] = inertia_;
    r.centre = {c_[0], c_[1], c_[2]};
    return r;
  }
  double kinetic_energy() const override {
    return 0.5 * mass_ * (V[0] * V[0] + V[1] * V[1] + V[2] * V[2]) +
           0.5 * inertia_ * (Omega[0] * Omega[0] + Omega[1] * Omega[1] + Omega[2] * Omega[2]);
  }
  void check_stability(double) const override {}
  void advance(const StepInfo& s) override {
    if (mode == Mode::pinned) return;
    if (mode == Mode::free) {
      std::array<double, 3> F{}, T{};
      for (std::size_t i = 0; i < nodes_.size(); ++i) {
        const double f[3] = {nodes_.fx[i], nodes_.fy[i], nodes_.fz[i]};
        const double r[3] = {nodes_.x[i] - c_[0], nodes_.y[i] - c_[1], nodes_.z[i] - c_[2]};
        for (int a = 0; a < 3; ++a)
          F[a] += f[a];
        T[0] += r[1] * f[2] - r[2] * f[1];
        T[1] += r[2] * f[0] - r[0] * f[2];
        T[2] += r[0] * f[1] - r[1] * f[0];
      }
      for (int a = 0; a < 3; ++a) {
        V[a] += s.dt * (F[a] + external[a]) / mass_;
        Omega[a] += s.dt * T[a] / inertia_;
      }
    }
    for (int a = 0; a < 3; ++a)
      c_[a] += s.dt * V[a];
    // rotate by Omega dt (Rodrigues)
    const double w = std::sqrt(Omega[0] * Omega[0] + Omega[1] * Omega[1] + Omega[2] * Omega[2]);
    if (w > 0) {
      const double th = w * s.dt, k[3] = {Omega[0] / w, Omega[1] / w, Omega[2] / w};
      const double ct = std::cos(th), st = std::sin(th);
      double Rk[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const double K = (i == j ? 0.0 : (((i + 1) % 3 == j) ? -k[3 - i - j] : k[3 - i - j]));
          Rk[i][j] = (i == j ? ct : 0.0) + st * K + (1 - ct) * k[i] * k[j];
        }
      for (auto& r : r0_) {
        const std::array<double, 3> p = r;
        for (int i = 0; i < 3; ++i)
          r[i] = Rk[i][0] * p[0] + Rk[i][1] * p[1] + Rk[i][2] * p[2];
      }
      angle += th;
    }
    place();
  }
  double elastic_energy() const override { return 0; }
  void report(GroupReport&, const Units&) const override {}
  void observe(Observables& out) const override { out.add("x", "dx", c_[0]); }
  std::size_t memory_bytes() const override { return nodes_.memory_bytes(); }

  void set_mass(double m, double inertia) {
    mass_ = m;
    inertia_ = inertia;
  }
  const std::array<double, 3>& centre() const { return c_; }
  void place() {
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      const auto& r = r0_[i];
      nodes_.x[i] = c_[0] + r[0];
      nodes_.y[i] = c_[1] + r[1];
      nodes_.z[i] = c_[2] + r[2];
      nodes_.vx[i] = V[0] + Omega[1] * r[2] - Omega[2] * r[1];
      nodes_.vy[i] = V[1] + Omega[2] * r[0] - Omega[0] * r[2];
      nodes_.vz[i] = V[2] + Omega[0] * r[1] - Omega[1] * r[0];
    }
  }
  Mode mode = Mode::pinned;
  std::array<double, 3> V{}, Omega{}, external{};
  double angle = 0;

private:
  std::array<double, 3> c_;
  std::vector<std::array<double, 3>> r0_;
  std::vector<Surface> surfaces_;
  std::vector<std::int32_t> adhesive_;
  double mass_ = 1, inertia_ = 1;
};

/// Flat quad surface z = height over x in [x0, x0 + nx], y in [y0, y0 + ny] (node spacing 1),
/// normal up; nodes move with velocity (vx, 0, 0) but stay in place (an infinite sliding plate).
class Plate final : public ElasticBody {
public:
  Plate(std::string name, int nx, int ny, double height, double x0 = -1.0, double y0 = -1.0)
      : ElasticBody(std::move(name)), mx_(nx + 1), my_(ny + 1) {
    nodes_.resize(std::size_t(mx_) * std::size_t(my_));
    for (int j = 0; j < my_; ++j)
      for (int i = 0; i < mx_; ++i) {
        const std::size_t n = std::size_t(i + mx_ * j);
        nodes_.x[n] = x0 + i;
        nodes_.y[n] = y0 + j;
        nodes_.z[n] = height;
        nodes_.fixed[n] = 1;
      }
    Surface top{"top", 4, {}};
    for (int j = 0; j + 1 < my_; ++j)
      for (int i = 0; i + 1 < mx_; ++i) {
        const std::int32_t a = i + mx_ * j;
        top.faces.insert(top.faces.end(), {a, a + 1, a + 1 + mx_, a + mx_}); // counter-clockwise
      }
    surfaces_.push_back(top);
  }
  std::string_view model() const override { return "plate"; }
  std::span<const Surface> surfaces() const override { return surfaces_; }
  std::span<const std::int32_t> adhesive_nodes() const override { return {}; }
  double node_mass() const override { return 1; }
  void check_stability(double) const override {}
  void advance(const StepInfo&) override {}
  double elastic_energy() const override { return 0; }
  void report(GroupReport&, const Units&) const override {}
  void observe(Observables&) const override {}
  std::size_t memory_bytes() const override { return nodes_.memory_bytes(); }
  void set_velocity(double vx) {
    for (auto& v : nodes_.vx)
      v = vx;
  }
  void set_height(std::size_t n, double z) { nodes_.z[n] = z; }

private:
  int mx_, my_;
  std::vector<Surface> surfaces_;
};

} // namespace capsim::cbtest
