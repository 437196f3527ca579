// examples/pull_off/ramp_pull.hpp -- a load, written as a user-defined Adhesion model.
//
// What it models: an external load on body A (the capsule) that first presses it onto body B
// (the substrate) and then pulls it off with a force that grows linearly in time, like the
// cantilever of an AFM pull-off experiment:
//     F(t) = -press_force                                   for t <  press_steps
//     F(t) = ramp_rate * (t - press_steps)                  for t >= press_steps
// along +z, shared equally by all nodes of A. The reaction acts on B's fixed nodes (the lab
// frame holding the substrate), so it changes nothing in B's dynamics.
// It is an Adhesion because that interface is "forces between two bodies, once per step"; it
// registers from this example's own source with one call (register_ramp_pull).
//
// YAML:  adhesion: [{model: ramp_pull, between: [capsule, substrate], press_force: 2e-3,
//                    press_steps: 3000, ramp_rate: 2e-7}]
#pragma once

#include <capsim/capsim.hpp>

#include <memory>

namespace example {

class RampPull final : public capsim::Adhesion {
public:
  RampPull(double press_force, std::int64_t press_steps, double ramp_rate)
      : press_(press_force), press_steps_(press_steps), rate_(ramp_rate) {}

  std::string_view model() const override { return "ramp_pull"; }
  void bind(capsim::ElasticBody& a, capsim::ElasticBody& b) override {
    a_ = &a;
    b_ = &b;
    fixed_b_ = 0;
    for (auto f : b.nodes().fixed)
      fixed_b_ += f;
  }
  double load(std::int64_t step) const {
    return step < press_steps_ ? -press_ : rate_ * double(step - press_steps_);
  }
  void compute_forces(const capsim::StepInfo& s) override {
    last_ = load(s.step);
    auto& na = a_->nodes();
    const double per_node = last_ / double(na.size());
    for (std::size_t i = 0; i < na.size(); ++i)
      na.fz[i] += per_node;
    auto& nb = b_->nodes();
    if (fixed_b_ > 0) {
      const double reaction = -last_ / double(fixed_b_);
      for (std::size_t i = 0; i < nb.size(); ++i)
        if (nb.fixed[i]) nb.fz[i] += reaction;
    }
  }
  void apply_topology(const capsim::StepInfo&) override {}
  double energy() const override { return 0; } // an external load: no potential energy
  void report(capsim::GroupReport&, const capsim::Units&) const override {}
  void observe(capsim::Observables& out) const override { out.add("load", "m*dx/dt^2", last_); }
  std::size_t memory_bytes() const override { return 0; }
  // The load is a function of the step; only the last value (an observable) is state.
  void save_state(capsim::StateWriter& out) const override { out.put_value("load", last_); }
  void load_state(capsim::StateReader& in) override { last_ = in.get_value<double>("load"); }

private:
  double press_;
  std::int64_t press_steps_;
  double rate_;
  double last_ = 0;
  capsim::ElasticBody *a_ = nullptr, *b_ = nullptr;
  std::size_t fixed_b_ = 0;
};

/// The one call that makes `ramp_pull` available to scenes.
inline void register_ramp_pull(capsim::Registry& registry) {
  capsim::ModuleInfo<capsim::Adhesion> info;
  info.name = "ramp_pull";
  info.summary = "example load: press body A onto body B, then pull it off with a linear ramp";
  info.schema.real("press_force", 1e-3, 0, 1, "m*dx/dt^2", "total pressing force before the ramp")
      .integer("press_steps", 2000, 0, 1'000'000'000, "dt", "steps of pressing before the ramp")
      .real("ramp_rate", 1e-7, 0, 1, "m*dx/dt^3", "growth of the total pulling force per step");
  info.create = [](const capsim::ParamSet& p, const capsim::BuildContext&) {
    return std::make_unique<RampPull>(p.real("press_force"), p.integer("press_steps"),
                                      p.real("ramp_rate"));
  };
  info.memory_estimate = [](const capsim::ParamSet&) { return std::size_t(0); };
  info.doc =
      "A user-defined model shipped with examples/pull_off as a template for third-party models.";
  registry.add_adhesion(std::move(info));
}

} // namespace example
