// examples/user_adhesion/soft_glue.hpp -- a third-party adhesion model, as a template to copy.
//
// What it models: a smooth, short-range, energy-conserving attraction between the adhesive
// nodes of body A (the capsule) and of body B (the substrate), w = r_c - r_m:
//     U(r) = -eps/2 [1 + cos(pi (r - r_m)/w)]       r_m <= r < r_c   (well, U(r_c) = 0)
//     U(r) = -eps + eps ((r_m - r)/w)^2              r < r_m          (soft core)
//     U(r) = 0                                       r >= r_c
// U and the force -dU/dr are continuous everywhere, and both vanish at the cut-off r_c.
// Parameters: eps [m dx^2/dt^2] well depth, r_m [dx] position of the minimum, r_c [dx] cut-off.
//
// YAML:  adhesion: [{model: soft_glue, between: [capsule, substrate], eps: 1e-6, r_m: 1.0,
// r_c: 2.0}]
//
// How it is built (what to copy):
//  - the pair loop uses capsim's cell list (capsim/adhesion/pair_search.hpp), never all pairs;
//  - forces go into both bodies' external-force accumulators, equal and opposite;
//  - no allocation per step after the first (the cell list reuses its buffers);
//  - bad parameters throw ConfigError with the key path the registry hands in;
//  - register_soft_glue(registry) is the one call that makes the model available to scenes.
#pragma once

#include <capsim/adhesion/pair_search.hpp>
#include <capsim/capsim.hpp>

#include <cmath>
#include <fmt/format.h>
#include <memory>
#include <numbers>
#include <vector>

namespace example {

struct SoftGluePotential {
  double eps, r_m, r_c;
  /// Energy and the magnitude of -dU/dr (positive = repulsive) at distance r < r_c.
  void eval(double r, double& u, double& f) const {
    const double w = r_c - r_m;
    if (r >= r_m) {
      const double a = std::numbers::pi * (r - r_m) / w;
      u = -0.5 * eps * (1.0 + std::cos(a));
      f = -0.5 * eps * std::numbers::pi / w * std::sin(a);
    } else {
      const double s = (r_m - r) / w;
      u = -eps + eps * s * s;
      f = 2.0 * eps * s / w;
    }
  }
};

class SoftGlue final : public capsim::Adhesion {
public:
  explicit SoftGlue(SoftGluePotential p) : pot_(p) {}
  std::string_view model() const override { return "soft_glue"; }
  void bind(capsim::ElasticBody& a, capsim::ElasticBody& b) override {
    a_ = &a;
    b_ = &b;
    // In the fluid's periodic box: one copy of each site of B, minimum-image pairs.
    ids_b_ = capsim::adhesion::one_copy_per_site(b.nodes(), b.adhesive_nodes(), period());
    cells_.set_period(period());
  }
  void compute_forces(const capsim::StepInfo& step) override {
    capsim::NodeSet& na = a_->nodes();
    capsim::NodeSet& nb = b_->nodes();
    const auto ids_a = a_->adhesive_nodes();
    const std::vector<std::int32_t>& ids_b = ids_b_;
    if (cells_.build(nb, ids_b, pot_.r_c) >= 0)
      throw capsim::NumericalInstability(step.step, "adhesion_forces", "soft_glue",
                                         "body " + b_->name(), NAN, "non-finite node position");
    energy_ = 0;
    pairs_ = 0;
    for (const std::int32_t i : ids_a) {
      const auto ia = std::size_t(i);
      cells_.for_each_within(na.x[ia], na.y[ia], na.z[ia],
                             [&](std::int32_t j, double dx, double dy, double dz, double r2) {
                               const double r = std::sqrt(r2);
                               if (r <= 0) return;
                               double u, f;
                               pot_.eval(r, u, f);
                               const double s = f / r; // force on A along (x_a - x_b)
                               const auto ib = std::size_t(ids_b[std::size_t(j)]);
                               na.fx[ia] += s * dx, na.fy[ia] += s * dy, na.fz[ia] += s * dz;
                               nb.fx[ib] -= s * dx, nb.fy[ib] -= s * dy, nb.fz[ib] -= s * dz;
                               energy_ += u;
                               ++pairs_;
                             });
    }
  }
  void apply_topology(const capsim::StepInfo&) override {} // no bonds: nothing to commit
  double energy() const override { return energy_; }
  void report(capsim::GroupReport& r, const capsim::Units&) const override {
    r.ok("soft_glue.eps", pot_.eps, "well depth of the user glue [m dx^2/dt^2]");
  }
  void observe(capsim::Observables& out) const override {
    out.add("pairs", "1", double(pairs_));
    out.add("energy", "m*dx^2/dt^2", energy_);
  }
  std::size_t memory_bytes() const override { return cells_.memory_bytes(); }
  // Checkpoints: save everything a later step or output reads. The glue has no topology, so
  // that is the last step's observables (the cell list is rebuilt every step).
  void save_state(capsim::StateWriter& out) const override {
    out.put_value("energy", energy_);
    out.put_value<std::uint64_t>("pairs", pairs_);
  }
  void load_state(capsim::StateReader& in) override {
    energy_ = in.get_value<double>("energy");
    pairs_ = std::size_t(in.get_value<std::uint64_t>("pairs"));
  }

private:
  SoftGluePotential pot_;
  capsim::ElasticBody *a_ = nullptr, *b_ = nullptr;
  std::vector<std::int32_t> ids_b_; // B's adhesive nodes, one copy of each site
  capsim::adhesion::CellList cells_;
  double energy_ = 0;
  std::size_t pairs_ = 0;
};

/// The one call that makes `soft_glue` available to scenes (and to `capsim modules`-style
/// listings of this registry).
inline void register_soft_glue(capsim::Registry& registry) {
  capsim::ModuleInfo<capsim::Adhesion> info;
  info.name = "soft_glue";
  info.summary = "user example: smooth cosine-well attraction with a soft core";
  info.schema.real("eps", 1e-6, 0, 1, "m*dx^2/dt^2", "well depth", true)
      .real("r_m", 1.0, 0, 100, "dx", "position of the minimum", true)
      .real("r_c", 2.0, 0, 100, "dx", "cut-off (U and force vanish there)", true);
  info.create = [](const capsim::ParamSet& p, const capsim::BuildContext& ctx) {
    const SoftGluePotential pot{p.real("eps"), p.real("r_m"), p.real("r_c")};
    if (!(pot.r_c > pot.r_m))
      throw capsim::ConfigError(ctx.key_path + ".r_c", fmt::format("{}", pot.r_c),
                                fmt::format("> r_m = {}", pot.r_m), "dx",
                                "cut-off inside the well");
    return std::make_unique<SoftGlue>(pot);
  };
  info.memory_estimate = [](const capsim::ParamSet&) { return std::size_t(1) << 16; };
  info.doc = "Template for third-party models: examples/user_adhesion/soft_glue.hpp.";
  registry.add_adhesion(std::move(info));
}

} // namespace example
