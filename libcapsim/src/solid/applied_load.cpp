// The prescribed load of capsim/solid/applied_load.hpp: schema fragment, time profile and its
// minimum-norm distribution over a body's nodes.
#include <capsim/solid/applied_load.hpp>

#include <capsim/core/error.hpp>

#include <Eigen/Dense>

#include <cmath>

namespace capsim::solid {

bool AppliedLoad::active() const {
  for (int a = 0; a < 3; ++a)
    if (force[std::size_t(a)] != 0.0 || torque[std::size_t(a)] != 0.0) return true;
  return false;
}

double AppliedLoad::factor(std::int64_t step) const {
  if (step < start) return 0.0;
  const std::int64_t k = step - start;
  if (ramp_steps > 0 && k < ramp_steps) return double(k + 1) / double(ramp_steps);
  if (hold_steps > 0 && k >= ramp_steps + hold_steps) return 0.0;
  return 1.0;
}

void add_applied_load_schema(Schema& s) {
  s.vec3("load_force", {0, 0, 0}, -1e12, 1e12, "m*dx/dt^2",
         "prescribed external force on the body (total; applied with the load's time profile)");
  s.vec3("load_torque", {0, 0, 0}, -1e12, 1e12, "m*dx^2/dt^2",
         "prescribed external torque about the body's centre of mass");
  s.integer("load_start", 0, 0, std::int64_t(1e15), "steps", "first step of the load");
  s.integer("load_ramp_steps", 0, 0, std::int64_t(1e15), "steps",
            "the load rises linearly from 0 to full over this many steps (0: full at once)");
  s.integer("load_hold_steps", 0, 0, std::int64_t(1e15), "steps",
            "steps at full load after the ramp, then the load is off (0: for ever)");
  s.time_scaling("load_force", 1);
  s.time_scaling("load_torque", 1);
  s.time_scaling("load_start", -1);
  s.time_scaling("load_ramp_steps", -1);
  s.time_scaling("load_hold_steps", -1);
}

AppliedLoad applied_load_params(const ParamSet& p) {
  AppliedLoad l;
  l.force = p.vec3("load_force");
  l.torque = p.vec3("load_torque");
  l.start = p.integer("load_start");
  l.ramp_steps = p.integer("load_ramp_steps");
  l.hold_steps = p.integer("load_hold_steps");
  return l;
}

void distribute_load(NodeSet& n, const Vec3& F, const Vec3& T) {
  const std::size_t N = n.size();
  double cnt = 0, cx = 0, cy = 0, cz = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (n.fixed[i]) continue;
    cx += n.x[i];
    cy += n.y[i];
    cz += n.z[i];
    cnt += 1;
  }
  if (cnt == 0) return;
  cx /= cnt, cy /= cnt, cz /= cnt;
  double mx = 0, my = 0, mz = 0; // mu = J^-1 T
  if (T[0] != 0.0 || T[1] != 0.0 || T[2] != 0.0) {
    double jxx = 0, jyy = 0, jzz = 0, jxy = 0, jxz = 0, jyz = 0;
    for (std::size_t i = 0; i < N; ++i) {
      if (n.fixed[i]) continue;
      const double rx = n.x[i] - cx, ry = n.y[i] - cy, rz = n.z[i] - cz;
      jxx += ry * ry + rz * rz;
      jyy += rx * rx + rz * rz;
      jzz += rx * rx + ry * ry;
      jxy -= rx * ry;
      jxz -= rx * rz;
      jyz -= ry * rz;
    }
    Eigen::Matrix3d J;
    J << jxx, jxy, jxz, jxy, jyy, jyz, jxz, jyz, jzz;
    const double tr = J.trace() / 3.0;
    CAPSIM_CHECK(J.determinant() > 1e-12 * tr * tr * tr,
                 "applied load: a torque needs free nodes that are not all on one line");
    const Eigen::Vector3d mu = J.ldlt().solve(Eigen::Vector3d(T[0], T[1], T[2]));
    mx = mu[0], my = mu[1], mz = mu[2];
  }
  const double fx = F[0] / cnt, fy = F[1] / cnt, fz = F[2] / cnt;
  for (std::size_t i = 0; i < N; ++i) {
    if (n.fixed[i]) continue;
    const double rx = n.x[i] - cx, ry = n.y[i] - cy, rz = n.z[i] - cz;
    n.fx[i] += fx + (my * rz - mz * ry);
    n.fy[i] += fy + (mz * rx - mx * rz);
    n.fz[i] += fz + (mx * ry - my * rx);
  }
}

} // namespace capsim::solid
