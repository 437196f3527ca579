#include <capsim/interfaces/elastic_body.hpp>

#include <cmath>

namespace capsim {

const char* to_string(BodyMotion m) {
  switch (m) {
  case BodyMotion::deformable: return "deformable";
  case BodyMotion::fixed: return "fixed";
  case BodyMotion::prescribed: return "prescribed";
  case BodyMotion::free: return "free";
  }
  return "?";
}

double ElasticBody::kinetic_energy() const {
  const NodeSet& n = nodes_;
  double e = 0;
  for (std::size_t i = 0; i < n.size(); ++i)
    e += n.vx[i] * n.vx[i] + n.vy[i] * n.vy[i] + n.vz[i] * n.vz[i];
  return 0.5 * node_mass() * e;
}

std::int64_t ElasticBody::find_non_finite() const {
  const NodeSet& n = nodes_;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double s = n.x[i] + n.y[i] + n.z[i] + n.vx[i] + n.vy[i] + n.vz[i];
    if (!std::isfinite(s)) return static_cast<std::int64_t>(i);
  }
  return -1;
}

} // namespace capsim

namespace capsim {

void ElasticBody::save_state(StateWriter& out) const {
  const NodeSet& n = nodes_;
  out.put_value<std::uint64_t>("nodes", n.size());
  out.put("x", n.x);
  out.put("y", n.y);
  out.put("z", n.z);
  out.put("vx", n.vx);
  out.put("vy", n.vy);
  out.put("vz", n.vz);
  out.put("fx", n.fx);
  out.put("fy", n.fy);
  out.put("fz", n.fz);
  out.put("fixed", n.fixed);
  save_extra_state(out);
}

void ElasticBody::load_state(StateReader& in) {
  NodeSet& n = nodes_;
  const auto count = in.get_value<std::uint64_t>("nodes");
  if (count != n.size())
    in.fail("body '" + name() + "' has " + std::to_string(n.size()) + " nodes, the checkpoint " +
            std::to_string(count) + " (a checkpoint of a different scene?)");
  in.get("x", n.x);
  in.get("y", n.y);
  in.get("z", n.z);
  in.get("vx", n.vx);
  in.get("vy", n.vy);
  in.get("vz", n.vz);
  in.get("fx", n.fx);
  in.get("fy", n.fy);
  in.get("fz", n.fz);
  in.get("fixed", n.fixed);
  load_extra_state(in);
  on_state_loaded();
}

} // namespace capsim
