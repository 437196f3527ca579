// lsm_shell: geometry, spring network, integration and registration of the capsule shell.
#include <capsim/body/lsm_shell.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace capsim::body {

// ---------------------------------------------------------------------------------------------
// Spring network

void SpringNetwork::clear(std::size_t nodes) {
  nodes_ = nodes;
  a_.clear();
  b_.clear();
  rest_.clear();
  k_.clear();
  offset_.clear();
  nbr_.clear();
  nrest_.clear();
  nk_.clear();
}

void SpringNetwork::add(std::int32_t a, std::int32_t b, double rest, double k) {
  CAPSIM_CHECK(a != b && a >= 0 && b >= 0 && std::size_t(a) < nodes_ && std::size_t(b) < nodes_,
               "spring end out of range");
  a_.push_back(a);
  b_.push_back(b);
  rest_.push_back(rest);
  k_.push_back(k);
}

void SpringNetwork::finalize() {
  offset_.assign(nodes_ + 1, 0);
  for (std::size_t s = 0; s < a_.size(); ++s) {
    ++offset_[std::size_t(a_[s]) + 1];
    ++offset_[std::size_t(b_[s]) + 1];
  }
  for (std::size_t i = 0; i < nodes_; ++i)
    offset_[i + 1] += offset_[i];
  nbr_.assign(std::size_t(offset_[nodes_]), 0);
  nrest_.assign(nbr_.size(), 0.0);
  nk_.assign(nbr_.size(), 0.0);
  std::vector<std::int32_t> fill(offset_.begin(), offset_.end() - 1);
  for (std::size_t s = 0; s < a_.size(); ++s) {
    for (int side = 0; side < 2; ++side) {
      const std::int32_t i = side ? b_[s] : a_[s], j = side ? a_[s] : b_[s];
      const auto slot = std::size_t(fill[std::size_t(i)]++);
      nbr_[slot] = j;
      nrest_[slot] = rest_[s];
      nk_[slot] = k_[s];
    }
  }
  // Blocked transpose: block b holds nodes [b*W, b*W + W), slot q of lane l at
  // block_offset_[b] + q*W + l. A padding slot (past a node's degree, or a lane past the last
  // node) is a zero-stiffness spring to the node's first neighbour (another node for a node
  // without springs), at non-zero distance, so it adds +-0 to the sums.
  constexpr int W = kLanes;
  const std::size_t blocks = (nodes_ + W - 1) / W;
  block_offset_.assign(blocks + 1, 0);
  for (std::size_t b = 0; b < blocks; ++b) {
    std::int32_t deg = 0;
    for (std::size_t i = b * W; i < std::min(nodes_, b * W + W); ++i)
      deg = std::max(deg, offset_[i + 1] - offset_[i]);
    block_offset_[b + 1] = block_offset_[b] + deg * W;
  }
  block_nbr_.assign(std::size_t(block_offset_[blocks]), 0);
  block_rest_.assign(block_nbr_.size(), 1.0);
  block_k_.assign(block_nbr_.size(), 0.0);
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::int32_t deg = (block_offset_[b + 1] - block_offset_[b]) / W;
    for (int l = 0; l < W; ++l) {
      const std::size_t i = b * W + std::size_t(l);
      // A lane past the last node repeats the last node (its result is not stored).
      const std::size_t node = std::min(i, nodes_ - 1);
      const std::int32_t n0 = offset_[node], n1 = offset_[node + 1];
      for (std::int32_t q = 0; q < deg; ++q) {
        const auto slot = std::size_t(block_offset_[b] + q * W + l);
        if (n1 == n0) { // no springs: pad with another node
          block_nbr_[slot] = std::int32_t((node + 1) % nodes_);
          continue;
        }
        const std::int32_t src = q < n1 - n0 ? n0 + q : n0; // padding: the first neighbour, k = 0
        block_nbr_[slot] = nbr_[std::size_t(src)];
        if (q < n1 - n0) {
          block_rest_[slot] = nrest_[std::size_t(src)];
          block_k_[slot] = nk_[std::size_t(src)];
        }
      }
    }
  }
}

void SpringNetwork::forces(const double* x, const double* y, const double* z, double* fx,
                           double* fy, double* fz, int threads) const {
#pragma omp parallel num_threads(threads) if (threads > 1 && nodes_ > 512)
  forces_team(x, y, z, fx, fy, fz);
}

// F_i = sum_j -k_ij (r_ij - l_ij) / r_ij * (x_i - x_j), kLanes nodes per SIMD vector, each lane
// summing its own node's springs in CSR order.
void SpringNetwork::forces_team(const double* x, const double* y, const double* z, double* fx,
                                double* fy, double* fz) const {
  constexpr int W = kLanes;
  const auto n = static_cast<std::ptrdiff_t>(nodes_);
  const auto blocks = static_cast<std::ptrdiff_t>(block_offset_.size()) - 1;
  const std::int32_t* boff = block_offset_.data();
#pragma omp for schedule(static)
  for (std::ptrdiff_t b = 0; b < blocks; ++b) {
    const std::ptrdiff_t i0 = b * W;
    const std::ptrdiff_t len = std::min<std::ptrdiff_t>(W, n - i0);
    const std::int32_t deg = (boff[b + 1] - boff[b]) / W;
    double xi[W], yi[W], zi[W], sx[W], sy[W], sz[W];
    for (int l = 0; l < W; ++l) {
      const std::ptrdiff_t i = std::min(i0 + l, n - 1);
      xi[l] = x[i];
      yi[l] = y[i];
      zi[l] = z[i];
      sx[l] = sy[l] = sz[l] = 0.0;
    }
    const std::int32_t* __restrict nb = block_nbr_.data() + boff[b];
    const double* __restrict l0 = block_rest_.data() + boff[b];
    const double* __restrict kk = block_k_.data() + boff[b];
    for (std::int32_t q = 0; q < deg; ++q) {
#pragma omp simd
      for (int l = 0; l < W; ++l) {
        const std::int32_t j = nb[q * W + l];
        const double dx = xi[l] - x[j], dy = yi[l] - y[j], dz = zi[l] - z[j];
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double c = -kk[q * W + l] * (r - l0[q * W + l]) / r;
        sx[l] += c * dx;
        sy[l] += c * dy;
        sz[l] += c * dz;
      }
    }
    for (std::ptrdiff_t l = 0; l < len; ++l) {
      fx[i0 + l] = sx[l];
      fy[i0 + l] = sy[l];
      fz[i0 + l] = sz[l];
    }
  }
}

double SpringNetwork::energy(const double* x, const double* y, const double* z) const {
  double e = 0;
  for (std::size_t s = 0; s < a_.size(); ++s) {
    const auto i = std::size_t(a_[s]), j = std::size_t(b_[s]);
    const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz) - rest_[s];
    e += 0.5 * k_[s] * d * d;
  }
  return e;
}

double SpringNetwork::gershgorin() const {
  double m = 0;
  for (std::size_t i = 0; i < nodes_; ++i) {
    double s = 0;
    for (std::int32_t q = offset_[i]; q < offset_[i + 1]; ++q)
      s += 2.0 * nk_[std::size_t(q)];
    m = std::max(m, s);
  }
  return m;
}

std::size_t SpringNetwork::memory_bytes() const {
  return a_.size() * (2 * sizeof(std::int32_t) + 2 * sizeof(double)) +
         offset_.size() * sizeof(std::int32_t) +
         nbr_.size() * (sizeof(std::int32_t) + 2 * sizeof(double)) +
         block_offset_.size() * sizeof(std::int32_t) +
         block_nbr_.size() * (sizeof(std::int32_t) + 2 * sizeof(double));
}

// ---------------------------------------------------------------------------------------------
// Parameters

Schema lsm_shell_schema() {
  Schema s;
  s.vec3("center", {35.0, 20.0, 16.0}, -1e9, 1e9, "dx", "centre of the undeformed shell");
  s.real("radius", 12.5, 0.0, 1e6, "dx", "outer radius R (paper 12.5 dx)", true);
  s.integer("layers", 3, 1, 16, "1", "concentric node layers (paper 3)");
  s.real("layer_spacing", 1.5, 0.0, 1e6, "dx", "radial distance between layers (paper 1.5 dx)",
         true);
  s.integer("subdivisions", 3, 0, 7, "1", "icosahedron subdivision level: 10*4^s+2 nodes/layer");
  s.real("k", 1.0e-4, 0.0, 1e6, "m*dt^-2", "spring constant k_cap (paper 0.8e-4 .. 1e-4)", true);
  s.real("mass", 1.0, 0.0, 1e12, "m", "node mass M (paper 1)", true);
  s.choice("integrator", "rk4", {"rk4", "verlet"},
           "time integrator: rk4 (paper, 4th order) or verlet (velocity Verlet, 2nd order)");
  s.integer("substeps", 1, 1, 100000, "1", "integrator sub-steps per fluid step");
  s.real("damping", 0.0, 0.0, 1e6, "m/dt", "velocity damping gamma: force -gamma*v (0: none)");
  s.real("internal_damping", 0.0, 0.0, 1e6, "m/dt",
         "damping of the velocity relative to the shell's rigid motion: force "
         "-gamma_int*(v - V - Omega x r) (0: none); no drag on translation or rotation");
  solid::add_applied_load_schema(s);
  return s;
}

ShellParams lsm_shell_params(const ParamSet& p, const std::string& path) {
  ShellParams r;
  r.center = p.vec3("center");
  r.radius = p.real("radius");
  r.layers = static_cast<int>(p.integer("layers"));
  r.layer_spacing = p.real("layer_spacing");
  r.subdivisions = static_cast<int>(p.integer("subdivisions"));
  r.k = p.real("k");
  r.integrator.mass = p.real("mass");
  r.integrator.method = solid::parse_method(p.text("integrator"));
  r.integrator.substeps = static_cast<int>(p.integer("substeps"));
  r.integrator.damping = p.real("damping");
  r.integrator.internal_damping = p.real("internal_damping");
  r.load = solid::applied_load_params(p);
  const double inner = r.radius - (r.layers - 1) * r.layer_spacing;
  if (inner <= 0.0) {
    // Named after the section the user wrote (the values know it when the caller does not),
    // and after radius when it is the implausible one (a radius in metres).
    const std::string at = path.empty() ? p.path() : path;
    const auto key = [&at](const char* k) { return at.empty() ? std::string(k) : at + "." + k; };
    if (r.radius < 1.0)
      throw ConfigError(key("radius"), fmt::format("{}", r.radius),
                        fmt::format("> {} for {} layers {} apart", (r.layers - 1) * r.layer_spacing,
                                    r.layers, r.layer_spacing),
                        "dx",
                        fmt::format("radius and layer_spacing are in lattice units (dx), not "
                                    "metres; the innermost layer would have radius {}",
                                    inner));
    throw ConfigError(key("layer_spacing"), fmt::format("{}", r.layer_spacing),
                      fmt::format("(0, {}) for radius {} and {} layers",
                                  r.layers > 1 ? r.radius / (r.layers - 1) : r.radius, r.radius,
                                  r.layers),
                      "dx", fmt::format("the innermost layer would have radius {}", inner));
  }
  return r;
}

std::size_t lsm_shell_memory_estimate(const ShellParams& p) {
  const std::size_t s = std::size_t(p.subdivisions);
  const std::size_t per = 10 * (std::size_t(1) << (2 * s)) + 2;
  const std::size_t edges = 30 * (std::size_t(1) << (2 * s));
  const std::size_t faces = 20 * (std::size_t(1) << (2 * s));
  const std::size_t L = std::size_t(p.layers);
  const std::size_t nodes = per * L;
  const std::size_t springs = L * edges + (L - 1) * (per + 2 * edges);
  const std::size_t work = p.integrator.internal_damping > 0 ? 18 : 15; // integrator arrays
  // Blocked CSR: each block of kLanes nodes padded to the largest degree of the layers it
  // touches (a layer-l node has d in-layer springs and d + 1 to each adjacent layer; d <= 6,
  // d = 5 on the bare icosahedron).
  const std::size_t W = body::SpringNetwork::kLanes, d = s == 0 ? 5 : 6;
  const std::size_t blocks = (nodes + W - 1) / W;
  std::size_t slots = 0;
  for (std::size_t b = 0; b < blocks; ++b) {
    std::size_t deg = 0;
    for (std::size_t l = b * W / per; l <= std::min(nodes - 1, b * W + W - 1) / per; ++l)
      deg = std::max(deg, d + (l > 0 ? d + 1 : 0) + (l + 1 < L ? d + 1 : 0));
    slots += deg * W;
  }
  return nodes * (9 * sizeof(double) + 1) + nodes * work * sizeof(double) +
         springs * (2 * sizeof(std::int32_t) + 2 * sizeof(double)) +
         (nodes + 1) * sizeof(std::int32_t) +
         2 * springs * (sizeof(std::int32_t) + 2 * sizeof(double)) +
         (blocks + 1) * sizeof(std::int32_t) + slots * (sizeof(std::int32_t) + 2 * sizeof(double)) +
         2 * faces * 3 * sizeof(std::int32_t) + per * sizeof(std::int32_t);
}

// ---------------------------------------------------------------------------------------------
// The body

LsmShell::LsmShell(std::string name, const ShellParams& p, std::string key_path)
    : SpringBody(std::move(name)), p_(p), key_path_(std::move(key_path)) {
  const Icosphere ico = make_icosphere(p_.subdivisions);
  per_layer_ = ico.vertices.size();
  const std::size_t L = std::size_t(p_.layers);
  nodes_.resize(per_layer_ * L);
  for (std::size_t l = 0; l < L; ++l) {
    const double r = p_.radius - double(l) * p_.layer_spacing;
    for (std::size_t i = 0; i < per_layer_; ++i) {
      const std::size_t n = l * per_layer_ + i;
      nodes_.x[n] = p_.center[0] + r * ico.vertices[i][0];
      nodes_.y[n] = p_.center[1] + r * ico.vertices[i][1];
      nodes_.z[n] = p_.center[2] + r * ico.vertices[i][2];
    }
  }
  net_.clear(nodes_.size());
  auto dist = [this](std::size_t a, std::size_t b) {
    const double dx = nodes_.x[a] - nodes_.x[b], dy = nodes_.y[a] - nodes_.y[b],
                 dz = nodes_.z[a] - nodes_.z[b];
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  auto spring = [&](std::size_t a, std::size_t b) {
    net_.add(std::int32_t(a), std::int32_t(b), dist(a, b), p_.k);
  };
  for (std::size_t l = 0; l < L; ++l)
    for (const auto& e : ico.edges)
      spring(l * per_layer_ + std::size_t(e[0]), l * per_layer_ + std::size_t(e[1]));
  for (std::size_t l = 0; l + 1 < L; ++l) {
    const std::size_t o = l * per_layer_, u = (l + 1) * per_layer_;
    for (std::size_t i = 0; i < per_layer_; ++i)
      spring(o + i, u + i);
    for (const auto& e : ico.edges) {
      spring(o + std::size_t(e[0]), u + std::size_t(e[1]));
      spring(o + std::size_t(e[1]), u + std::size_t(e[0]));
    }
  }
  net_.finalize();
  double sum = 0;
  for (std::size_t s = 0; s < net_.spring_count(); ++s)
    sum += net_.rest(s);
  l_cap_ = sum / double(net_.spring_count());

  Surface outer{"outer", 3, {}}, inner{"inner", 3, {}};
  const std::int32_t last = std::int32_t((L - 1) * per_layer_);
  for (const auto& f : ico.faces) {
    outer.faces.insert(outer.faces.end(), {f[0], f[1], f[2]});
    inner.faces.insert(inner.faces.end(), {last + f[0], last + f[2], last + f[1]});
  }
  surfaces_ = {std::move(outer), std::move(inner)};
  adhesive_.resize(per_layer_);
  for (std::size_t i = 0; i < per_layer_; ++i)
    adhesive_[i] = std::int32_t(i);

  prepare_integrator(net_.gershgorin());
}

// The gather reads the positions of any node, so a node's stage update may only run once the
// whole team has finished: the blocks' omp for ends with the barrier, then every thread hands
// over its share of the nodes.
void LsmShell::internal_forces_team(const double* x, const double* y, const double* z, double* fx,
                                    double* fy, double* fz, solid::RangeDone done) const {
  net_.forces_team(x, y, z, fx, fy, fz);
  const auto n = static_cast<std::ptrdiff_t>(nodes_.size());
  const std::ptrdiff_t t = omp_get_thread_num(), nt = omp_get_num_threads();
  done(n * t / nt, n * (t + 1) / nt);
}

void LsmShell::set_integrator(const solid::Settings& s) {
  change_integrator(p_.integrator, s, net_.gershgorin());
}

void LsmShell::advance(const StepInfo& step) {
  if (p_.load.active()) {
    const double f = p_.load.factor(step.step);
    if (f != 0.0)
      solid::distribute_load(nodes_,
                             {f * p_.load.force[0], f * p_.load.force[1], f * p_.load.force[2]},
                             {f * p_.load.torque[0], f * p_.load.torque[1], f * p_.load.torque[2]});
  }
  SpringBody::advance(step);
}

double LsmShell::elastic_energy() const {
  return net_.energy(nodes_.x.data(), nodes_.y.data(), nodes_.z.data());
}

void LsmShell::report(GroupReport& r, const Units& units) const {
  const std::string n = name() + ".";
  const double E = young_modulus();
  r.ok(n + "l_cap", l_cap_,
       fmt::format("mean equilibrium spring length [dx] over {} springs ({:.3g} um)",
                   net_.spring_count(), units.length_m(l_cap_) * 1e6));
  r.ok(n + "E_cap", E,
       fmt::format("shell Young's modulus 5 k/(2 l_cap) [m/(dx dt^2)] = {:.4g} Pa",
                   units.pressure_Pa(E)));
  r.ok(n + "nodes", double(nodes_.size()),
       fmt::format("{} layers x {} nodes", p_.layers, per_layer_));
  report_stability(r);
}

void LsmShell::observe(Observables& out) const {
  const NodeSet& s = nodes_;
  const std::size_t N = s.size();
  const solid::RigidMotion m = solid::rigid_motion(s); // a shell has no fixed nodes
  const double* c = m.X;
  const double* v = m.V;
  const double* w = m.Omega;
  double rg = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const double dx = s.x[i] - c[0], dy = s.y[i] - c[1], dz = s.z[i] - c[2];
    rg += dx * dx + dy * dy + dz * dz;
  }
  double rm = 0;
  for (std::size_t i = 0; i < per_layer_; ++i) {
    const double dx = s.x[i] - c[0], dy = s.y[i] - c[1], dz = s.z[i] - c[2];
    rm += std::sqrt(dx * dx + dy * dy + dz * dz);
  }
  rm /= double(per_layer_);
  out.add("com_x", "dx", c[0]);
  out.add("com_y", "dx", c[1]);
  out.add("com_z", "dx", c[2]);
  out.add("vcom_x", "dx/dt", v[0]);
  out.add("vcom_y", "dx/dt", v[1]);
  out.add("vcom_z", "dx/dt", v[2]);
  out.add("omega_x", "1/dt", w[0]);
  out.add("omega_y", "1/dt", w[1]);
  out.add("omega_z", "1/dt", w[2]);
  out.add("r_mean", "dx", rm);
  out.add("r_gyr", "dx", std::sqrt(rg / double(N)));
  out.add("e_elastic", "m*dx^2/dt^2", elastic_energy());
  out.add("e_kinetic", "m*dx^2/dt^2", kinetic_energy());
}

std::size_t LsmShell::memory_bytes() const {
  std::size_t b = nodes_.memory_bytes() + net_.memory_bytes() + integrator_memory_bytes() +
                  adhesive_.size() * sizeof(std::int32_t);
  for (const Surface& s : surfaces_)
    b += s.faces.size() * sizeof(std::int32_t);
  return b;
}

} // namespace capsim::body

namespace capsim::modules {

void register_lsm_shell(Registry& registry) {
  ModuleInfo<ElasticBody> info;
  info.name = "lsm_shell";
  info.summary = "Capsule shell: concentric triangulated (icosphere) lattice-spring layers";
  info.schema = body::lsm_shell_schema();
  info.create = [](const ParamSet& p, const BuildContext& ctx) -> std::unique_ptr<ElasticBody> {
    return std::make_unique<body::LsmShell>(ctx.name, body::lsm_shell_params(p, ctx.key_path),
                                            ctx.key_path);
  };
  info.memory_estimate = [](const ParamSet& p) {
    return body::lsm_shell_memory_estimate(body::lsm_shell_params(p));
  };
  // The outer and the inner layer are its surfaces (icosphere triangles); the outer layer's
  // nodes are adhesive; the outer sphere bounds the solid cells.
  info.sizes = [](const ParamSet& p) {
    const body::ShellParams sp = body::lsm_shell_params(p);
    const std::size_t q = std::size_t(1) << (2 * std::size_t(sp.subdivisions));
    const double pi = 3.14159265358979323846;
    const double inner = sp.radius - double(sp.layers - 1) * sp.layer_spacing;
    ModuleSizes z;
    z.nodes = (10 * q + 2) * std::size_t(sp.layers);
    z.adhesive_nodes = 10 * q + 2;
    z.surface_triangles = 2 * 20 * q;
    z.surface_area = 4 * pi * (sp.radius * sp.radius + inner * inner);
    z.volume = 4 * pi / 3 * sp.radius * sp.radius * sp.radius;
    return z;
  };
  info.schema.time_scaling("k", 1);
  // l_cap (and so E_cap) is the mean rest length of the springs of the built network: build
  // it (a few ms for the paper's 3 x 642 nodes), refusing networks too large to probe.
  info.properties = [](const ParamSet& p) {
    const body::ShellParams sp = body::lsm_shell_params(p);
    const std::size_t bytes = body::lsm_shell_memory_estimate(sp);
    if (bytes > (std::size_t(1) << 30))
      throw ConfigError("study", fmt::format("{} bytes", bytes), "a shell under 1 GiB", "",
                        "shell too large to derive its properties for the study controls");
    const body::LsmShell shell("probe", sp);
    return Properties{{"youngs_modulus", shell.young_modulus()},
                      {"mean_spring_length", shell.mean_spring_length()},
                      {"thickness", double(sp.layers - 1) * sp.layer_spacing},
                      {"surface_nodes", double(shell.nodes_per_layer())},
                      {"radius", sp.radius},
                      {"top", sp.center[2] + sp.radius},
                      {"bottom", sp.center[2] - sp.radius},
                      {"mass", p.real("mass")}};
  };
  info.roles = {{"youngs_modulus", "k"}};
  info.doc =
      "Layers of a subdivided icosahedron (642 nodes/layer at level 3) joined by harmonic springs "
      "F = -k (r - r_eq) r_vec / r along the triangle edges and, between adjacent layers, from "
      "each node to its counterpart and its neighbours' counterparts (paper: 14,724 springs). "
      "E_cap = 5 k/(2 l_cap). Integrator rk4 (paper) or verlet, optional sub-cycling. See "
      "docs/modules/lsm_shell.md.";
  registry.add_body(std::move(info));
}

} // namespace capsim::modules
