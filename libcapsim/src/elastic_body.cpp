#include <capsim/interfaces/elastic_body.hpp>

#include <cmath>

namespace capsim {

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
