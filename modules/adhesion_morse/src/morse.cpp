// Morse adhesion: see capsim/adhesion/morse.hpp. The pair loop is the Bell model's without
// the bonds: per capsule node (fixed chunks), the cell list gives the substrate nodes within
// r_cut; forces on capsule nodes are summed per node, forces on substrate nodes recorded per
// chunk and added in chunk order, so results are bit-identical for any thread count.
#include <capsim/adhesion/morse.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <memory>

namespace capsim::adhesion {

const Schema& MorseParams::schema() {
  static const Schema s = [] {
    const double inf = std::numeric_limits<double>::infinity();
    Schema sc;
    sc.real("D", 3.75e-8, 0.0, inf, "m*dx^2/dt^2",
            "well depth (default: curvature 2D/lambda^2 = 3e-7 = the Bell kappa)");
    sc.real("r0", 2.0, 0.0, inf, "dx", "equilibrium distance", true);
    sc.real("lambda", 0.5, 0.0, inf, "dx", "range of the well", true);
    sc.real("r_cut", 4.0, 0.0, inf, "dx", "cut-off, > r0", true);
    sc.choice("cutoff", "shift_energy", {"shift_energy", "shift_force"},
              "cut-off treatment: shift_energy (U(r_cut)=0, force jumps) or shift_force (U and "
              "force continuous)");
    return sc;
  }();
  return s;
}

MorseParams MorseParams::from(const ParamSet& p) {
  MorseParams m;
  m.D = p.real("D");
  m.r0 = p.real("r0");
  m.lambda = p.real("lambda");
  m.r_cut = p.real("r_cut");
  m.shift_force = p.text("cutoff") == "shift_force";
  return m;
}

void MorseParams::validate(const std::string& key_path) const {
  const Schema& s = schema();
  ParamSet ps;
  auto put = [&](const char* key, ParamValue v) { ps.set(*s.find(key), std::move(v), key_path); };
  put("D", D);
  put("r0", r0);
  put("lambda", lambda);
  put("r_cut", r_cut);
  if (!(r_cut > r0))
    throw ConfigError(key_path + ".r_cut", fmt::format("{}", r_cut),
                      fmt::format("(r0, inf) = ({}, inf)", r0), "dx",
                      "the cut-off must lie beyond the well's minimum");
}

MorseAdhesion::MorseAdhesion(const MorseParams& params, const std::string& key_path)
    : params_((params.validate(key_path), params)), pot_(params_), key_path_(key_path) {}

void MorseAdhesion::bind(ElasticBody& a, ElasticBody& b) {
  if (&a == &b)
    throw ConfigError(key_path_ + ".between", a.name(), "two different bodies", "",
                      "an adhesion joins a capsule and a substrate");
  for (const ElasticBody* body : {&a, &b}) {
    std::vector<std::uint8_t> seen(body->nodes().size(), 0);
    for (std::int32_t i : body->adhesive_nodes()) {
      if (i < 0 || std::size_t(i) >= seen.size() || seen[std::size_t(i)]++)
        throw Error(fmt::format("adhesion 'morse': body '{}' lists adhesive node {} that is out "
                                "of range or repeated",
                                body->name(), i));
    }
  }
  a_ = &a;
  b_ = &b;
  const PeriodicBox& box = period();
  for (int d = 0; d < 3; ++d)
    if (box.periodic(d) && !(box.length[d] >= 2 * pot_.r_cut))
      throw ConfigError(key_path_ + ".r_cut", fmt::format("{}", pot_.r_cut),
                        fmt::format("<= {} (half the period)", 0.5 * box.length[d]), "dx",
                        "the periodic box is too small for a unique minimum image");
  a_ids_.assign(a.adhesive_nodes().begin(), a.adhesive_nodes().end());
  // One copy of each site of B in a periodic box; pairs in the minimum image.
  b_ids_ = one_copy_per_site(b.nodes(), b.adhesive_nodes(), box);
  cells_.set_period(box);
  chunks_.resize(chunk_count(a_ids_.size(), chunk_size));
}

void MorseAdhesion::compute_forces(const StepInfo& step) {
  CAPSIM_CHECK(a_ && b_, "adhesion 'morse': compute_forces() before bind()");
  if (const std::int64_t bad = cells_.build(b_->nodes(), b_ids_, pot_.r_cut); bad >= 0)
    throw NumericalInstability(step.step, "adhesion", "morse",
                               fmt::format("{} node {}", b_->name(), b_ids_[std::size_t(bad)]),
                               std::numeric_limits<double>::quiet_NaN(), "non-finite position");
  NodeSet& an = a_->nodes();
  const MorsePotential pot = pot_;
  for_each_chunk(a_ids_.size(), chunk_size, resolve_threads(step.threads),
                 [&](std::size_t k, std::size_t begin, std::size_t end) {
                   Chunk& c = chunks_[k];
                   c.b_force.clear();
                   c.energy = c.force = 0;
                   c.pairs = 0;
                   c.bad = -1;
                   for (std::size_t ia = begin; ia < end; ++ia) {
                     const auto i = std::size_t(a_ids_[ia]);
                     const double px = an.x[i], py = an.y[i], pz = an.z[i];
                     if (!std::isfinite(px + py + pz)) {
                       c.bad = std::int64_t(i);
                       continue;
                     }
                     double fx = 0, fy = 0, fz = 0;
                     cells_.for_each_within(
                         px, py, pz,
                         [&](std::int32_t jb, double dx, double dy, double dz, double r2) {
                           ++c.pairs;
                           const double r = std::sqrt(r2);
                           const double f = pot.force(r);
                           c.energy += pot.energy(r);
                           c.force += f;
                           if (r2 > 0) {
                             const double g = f / r;
                             fx += g * dx;
                             fy += g * dy;
                             fz += g * dz;
                             c.b_force.push(b_ids_[std::size_t(jb)], -g * dx, -g * dy, -g * dz);
                           }
                         });
                     an.fx[i] += fx;
                     an.fy[i] += fy;
                     an.fz[i] += fz;
                   }
                 });
  NodeSet& bn = b_->nodes();
  double e = 0, f = 0;
  std::int64_t pairs = 0;
  for (const Chunk& c : chunks_) {
    if (c.bad >= 0)
      throw NumericalInstability(step.step, "adhesion", "morse",
                                 fmt::format("{} node {}", a_->name(), c.bad),
                                 std::numeric_limits<double>::quiet_NaN(), "non-finite position");
    c.b_force.scatter(bn);
    e += c.energy;
    f += c.force;
    pairs += c.pairs;
  }
  energy_ = e;
  pairs_ = pairs;
  mean_force_ = pairs > 0 ? f / double(pairs) : 0.0;
}

void MorseAdhesion::report(GroupReport& report, const Units&) const {
  const double fmax = params_.D / (2 * params_.lambda);
  report.ok("morse D", params_.D, "well depth [m dx^2/dt^2]");
  report.ok("morse curvature", 2 * params_.D / (params_.lambda * params_.lambda),
            "2D/lambda^2 [m/dt^2]: the spring constant of the well (compare a Bell kappa)");
  const double jump = std::abs(pot_.force_jump()) / fmax;
  const std::string meaning = "force jump at r_cut relative to the largest attraction D/(2 lambda)";
  if (jump > 0.1)
    report.warn("morse cut-off jump", jump, meaning,
                "raise r_cut (>= r0 + 4 lambda) or use cutoff: shift_force");
  else
    report.ok("morse cut-off jump", jump, meaning);
}

void MorseAdhesion::observe(Observables& out) const {
  out.add("pairs_in_range", "1", double(pairs_));
  out.add("energy", "m*dx^2/dt^2", energy_);
  out.add("mean_pair_force", "m*dx/dt^2", mean_force_);
}

std::size_t MorseAdhesion::memory_bytes() const {
  std::size_t m = sizeof(*this) + cells_.memory_bytes() +
                  (a_ids_.capacity() + b_ids_.capacity()) * sizeof(std::int32_t);
  for (const Chunk& c : chunks_)
    m += sizeof(Chunk) + c.b_force.memory_bytes();
  return m;
}

// Morse adhesion has no topology: its state is the last step's observables only (the pair
// search is rebuilt from the positions every step).
void MorseAdhesion::save_state(StateWriter& out) const {
  out.put_value("energy", energy_);
  out.put_value("mean_force", mean_force_);
  out.put_value("pairs", pairs_);
}

void MorseAdhesion::load_state(StateReader& in) {
  energy_ = in.get_value<double>("energy");
  mean_force_ = in.get_value<double>("mean_force");
  pairs_ = in.get_value<std::int64_t>("pairs");
}

} // namespace capsim::adhesion

namespace capsim::modules {

void register_adhesion_morse(Registry& registry) {
  using adhesion::MorseAdhesion;
  using adhesion::MorseParams;
  ModuleInfo<Adhesion> info;
  info.name = "morse";
  info.summary = "Energy-conserving Morse-potential adhesion (no bonds, no randomness)";
  info.schema = MorseParams::schema();
  info.schema.time_scaling("D", 1);
  // Bond stiffness of the well: U''(r0) = 2 D / lambda^2 (proportional to D). No rates.
  info.properties = [](const ParamSet& p) {
    const double l = p.real("lambda");
    return Properties{{"bond_stiffness", 2.0 * p.real("D") / (l * l)}, {"r_cut", p.real("r_cut")}};
  };
  info.roles = {{"bond_stiffness", "D"}};
  info.create = [](const ParamSet& p, const BuildContext& ctx) -> std::unique_ptr<Adhesion> {
    return std::make_unique<MorseAdhesion>(MorseParams::from(p),
                                           ctx.key_path.empty() ? "adhesion" : ctx.key_path);
  };
  info.memory_estimate = [](const ParamSet&) { return sizeof(MorseAdhesion); };
  // In a scene: the adhesive-node lists, the cell list over B's adhesive nodes (cell, new
  // cell, local, node; x, y, z; about one cell per node) and the force buffers (node, x, y,
  // z: 28 bytes per pair in range; at most pi (r_cut + 1)^2 B nodes per A node, one per dx^2
  // of a surface, for a quarter of A's nodes: a capsule flattened onto the substrate over its
  // projected area).
  info.scene_memory_estimate = [](const ParamSet& p, const SceneSizes& z) {
    const double rc = p.real("r_cut");
    const double a_adh = double(z.body_a.adhesive_nodes), b_adh = double(z.body_b.adhesive_nodes);
    const double per_node = std::min(b_adh, 3.14159265358979323846 * (rc + 1) * (rc + 1));
    return std::size_t(double(sizeof(MorseAdhesion)) + 4.0 * (a_adh + b_adh) + 48.0 * b_adh +
                       28.0 * a_adh / 4 * per_node);
  };
  info.doc = "U(r) = D[(1 - exp(-(r - r0)/lambda))^2 - 1] between the adhesive nodes of body A "
             "and body B closer than r_cut; cutoff: shift_energy (U(r_cut) = 0, force jumps by "
             "-U'(r_cut)) or shift_force (U and force continuous). Stateless: the same seed "
             "and streams as bell are irrelevant here, so a scene can swap the two models by "
             "name for a comparison. References: Morse, Phys. Rev. 34, 57 (1929); Alexeev, "
             "Verberg & Balazs, PRL 96, 148103 (2006). Page: docs/modules/adhesion_morse.md";
  registry.add_adhesion(std::move(info));
}

} // namespace capsim::modules
