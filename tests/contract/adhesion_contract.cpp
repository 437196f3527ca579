// Contract tests over every registered adhesion model (capsim::Adhesion).
//
// The registry is contract::suite()'s (contract.hpp: the built-in models and soft_glue in the
// in-tree suite, a user's model in theirs); each check below runs for every model found, with
// its schema defaults:
//  1. schema: every key documented, with a unit for numbers; the defaults validate;
//  2. bad parameters (below a minimum, above a maximum, NaN, wrong type, unknown key, a
//     string not among the choices) are rejected with a ConfigError naming the key path;
//  3. cut-off: found numerically from a single pair (the largest r with a force); beyond it
//     force and energy are exactly 0, the energy tends to 0 from inside (continuity), the
//     force just inside equals -dU/dr, and for the built-in models the force there equals
//     the documented jump (bell: (u_s/l_s) exp(-r_cut/l_s); morse: -U'(r_cut));
//  4. force = -dU/dr by central finite differences on every node of both bodies of a small
//     contact, after a run that has formed bonds (for models with bonds);
//  5. Newton's third law: the total forces on the two bodies cancel;
//  6. 1 and 2 OpenMP threads give bit-identical forces and energies;
//  7. save_state/load_state: the restored model continues bit for bit -- forces, energy,
//     observables, the snapshot table and every drained event, with the checkpoint taken
//     between two drains (events pending).
// Tolerances are round-off / truncation bounds of the finite differences (h = 1e-5 dx gives
// relative truncation ~1e-10), set at 1e-6 of the largest force: far above the error of a
// correct model, far below any real inconsistency.
#include "point_body.hpp"
#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#if __has_include(<capsim/adhesion/bell.hpp>)
#include <capsim/adhesion/bell.hpp>
#define CAPSIM_CONTRACT_HAVE_BELL 1
#endif
#if __has_include(<capsim/adhesion/morse.hpp>)
#include <capsim/adhesion/morse.hpp>
#define CAPSIM_CONTRACT_HAVE_MORSE 1
#endif

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "contract.hpp" // the suite's registry: built-in models, soft_glue, a user's model

using namespace capsim;
using adhesion::PointBody;

namespace {

const Registry& registry() {
  return contract::suite().registry;
}

std::vector<std::string> adhesion_models() {
  return contract::modules_of(ModuleKind::Adhesion);
}

std::unique_ptr<Adhesion> make(const std::string& name, std::uint64_t seed = 1,
                               const ParamSet* params = nullptr) {
  const auto& info = registry().adhesion(name);
  const BuildContext ctx{"adhesion[0]", "adhesion[0]", nullptr, seed, 1, nullptr};
  return info.create(params ? *params : ParamSet::from(info.schema, {}, "adhesion[0]"), ctx);
}

/// One step's force evaluation (forces cleared first).
void forces(Adhesion& m, PointBody& a, PointBody& b, std::int64_t step, int threads = 1) {
  a.nodes().clear_forces();
  b.nodes().clear_forces();
  m.compute_forces(StepInfo{step, 1.0, threads});
}

struct PairProbe {
  PointBody a{"capsule"}, b{"substrate"};
  std::unique_ptr<Adhesion> m;
  explicit PairProbe(const std::string& name) : m(make(name)) {
    a.add(0.1, 0.2, 0.0);
    b.add(0.1, 0.2, 0.0);
    m->bind(a, b);
  }
  /// (energy, force on A along +z) of the single pair at distance r (no bond is ever
  /// committed: apply_topology is not called).
  std::pair<double, double> at(double r) {
    a.set_position(0, 0.1, 0.2, r);
    forces(*m, a, b, 0);
    return {m->energy(), a.nodes().fz[0]};
  }
};

double find_cutoff(PairProbe& p) {
  double last_nonzero = -1;
  for (double r = 0.05; r < 60; r += 0.01)
    if (p.at(r).second != 0.0) last_nonzero = r;
  if (last_nonzero < 0) return -1;
  double lo = last_nonzero, hi = last_nonzero + 0.01;
  for (int it = 0; it < 200 && hi - lo > 1e-13 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (p.at(mid).second != 0.0 ? lo : hi) = mid;
  }
  return hi;
}

/// The documented force just inside the cut-off for the built-in models (nullopt: unknown).
std::optional<double> documented_jump(const std::string& name, double& documented_cutoff) {
#ifdef CAPSIM_CONTRACT_HAVE_BELL
  if (name == "bell") {
    const adhesion::BellParams p{};
    documented_cutoff = p.r_cut();
    return p.u_s_over_kappa * p.kappa / p.l_s * std::exp(-p.r_cut() / p.l_s);
  }
#endif
#ifdef CAPSIM_CONTRACT_HAVE_MORSE
  if (name == "morse") {
    const adhesion::MorsePotential pot{adhesion::MorseParams{}};
    documented_cutoff = pot.r_cut;
    return pot.force_jump();
  }
#endif
  if (name == "soft_glue") { // force and energy both vanish at r_c (soft_glue.hpp)
    documented_cutoff = 2.0;
    return 0.0;
  }
  return std::nullopt;
}

/// A small contact: 6x6 substrate nodes, 9 capsule nodes at assorted heights; no pair
/// distance within 2e-3 of the cut-off (where a truncated force is not differentiable).
struct Contact {
  PointBody a{"capsule"}, b{"substrate"};
  std::unique_ptr<Adhesion> m;
  Contact(const std::string& name, double cutoff, std::uint64_t seed = 1,
          const ParamSet* params = nullptr)
      : m(make(name, seed, params)) {
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x)
        b.add(x, y, 0.0);
    const CounterRng jit(3, streams::user);
    for (std::uint64_t k = 0; k < 9; ++k)
      a.add(1.2 + 1.3 * double(k % 3) + 0.2 * jit.uniform(0, k),
            1.1 + 1.3 * double(k / 3) + 0.2 * jit.uniform(1, k), 1.3 + 2.0 * jit.uniform(2, k));
    for (std::size_t i = 0; i < a.nodes().size(); ++i)
      while (near_cutoff(i, cutoff))
        a.nodes().z[i] += 0.01;
    m->bind(a, b);
  }
  bool near_cutoff(std::size_t i, double rc) const {
    for (std::size_t j = 0; j < b.nodes().size(); ++j) {
      const double r = std::hypot(a.nodes().x[i] - b.nodes().x[j], a.nodes().y[i] - b.nodes().y[j],
                                  a.nodes().z[i] - b.nodes().z[j]);
      if (std::abs(r - rc) < 2e-3) return true;
    }
    return false;
  }
  /// One step of the model: forces, then the topology decided with them.
  void step(std::int64_t t) {
    forces(*m, a, b, t, 1);
    m->apply_topology(StepInfo{t, 1.0, 1});
  }
  /// Restores `to`'s model from this one's archive; returns the archive.
  std::string copy_state_to(Contact& to, const std::string& name) const {
    StateWriter w;
    m->save_state(w);
    StateReader r(w.bytes(), name);
    to.m->load_state(r);
    CHECK(r.at_end());
    return w.bytes();
  }
  void run(std::int64_t steps, int threads = 1) {
    for (std::int64_t t = 0; t < steps; ++t) {
      forces(*m, a, b, t, threads);
      m->apply_topology(StepInfo{t, 1.0, threads});
    }
  }
};

/// The parameter sets the force and save/load contracts run a model with: its defaults (null)
/// and, for bell, every model option on (tether rest lengths, a bond limit, a frozen
/// candidate-pair list, decisions every 4 steps: state the checkpoint must carry, energies
/// with per-bond rest lengths).
std::vector<std::optional<ParamSet>> variants(const std::string& name) {
  std::vector<std::optional<ParamSet>> v{std::nullopt};
#ifdef CAPSIM_CONTRACT_HAVE_BELL
  if (name == "bell")
    v.push_back(ParamSet::from(registry().adhesion(name).schema,
                               {{"k_on", 5.0e-2},
                                {"k_off", 1.0e-2},
                                {"bond_reference", std::string("tether")},
                                {"max_bonds_per_node", std::int64_t(3)},
                                {"neighbour_interval", std::int64_t(25)},
                                {"decision_interval", std::int64_t(4)}},
                               "adhesion[0]"));
#endif
  return v;
}

double cutoff_of(const std::string& name) {
  PairProbe p(name);
  return find_cutoff(p);
}

} // namespace

TEST_CASE("at least one adhesion model is registered") {
  CHECK_FALSE(adhesion_models().empty());
}

TEST_CASE("contract: schema documented, defaults valid, bad parameters rejected with the key") {
  for (const auto& name : adhesion_models()) {
    INFO("model " << name);
    const auto& info = registry().adhesion(name);
    CHECK_NOTHROW(ParamSet::from(info.schema, {}));
    auto m = make(name);
    REQUIRE(m);
    CHECK(m->model() == name);
    contract::check_info(info, "adhesion[0]");
    contract::check_units(info.schema);
  }
}

TEST_CASE("contract: behaviour at the cut-off") {
  for (const auto& name : adhesion_models()) {
    INFO("model " << name);
    PairProbe p(name);
    const double rc = find_cutoff(p);
    REQUIRE(rc > 0);
    INFO("cut-off found at r = " << rc);
    double umax = 0, fmax = 0;
    for (double r = 0.3; r < rc; r += 0.01) {
      const auto [u, f] = p.at(r);
      umax = std::max(umax, std::abs(u));
      fmax = std::max(fmax, std::abs(f));
    }
    for (double r = rc * (1 + 1e-12); r < 3 * rc; r += 0.0137) {
      const auto [u, f] = p.at(r);
      CHECK(u == 0.0);
      CHECK(f == 0.0);
    }
    // Energy continuous at the cut-off.
    CHECK(std::abs(p.at(rc * (1 - 1e-10)).first) <= 1e-6 * umax);
    // Force just inside = -dU/dr there.
    const double r1 = rc - 1e-3, h = 1e-6;
    const double fd = -(p.at(r1 + h).first - p.at(r1 - h).first) / (2 * h);
    CHECK(p.at(r1).second == Approx(fd).margin(1e-6 * fmax));
    double documented_rc = 0;
    if (const auto jump = documented_jump(name, documented_rc)) {
      CHECK(rc == Approx(documented_rc).epsilon(1e-9));
      // A documented jump of 0 means a continuous force: 1e-12 rc inside the cut-off it is of
      // order 1e-12 rc |f'|, so allow 1e-9 fmax there; a real jump must match to 1e-12 fmax.
      const double margin = (*jump == 0.0 ? 1e-9 : 1e-12) * fmax;
      CHECK(p.at(rc * (1 - 1e-12)).second == Approx(*jump).epsilon(1e-6).margin(margin));
    } else {
      WARN("no documented cut-off treatment known to the contract test for " << name);
    }
  }
}

TEST_CASE("contract: force = -dU/dr (finite differences) and Newton's third law") {
  for (const auto& name : adhesion_models())
    for (const auto& params : variants(name)) {
      INFO("model " << name << (params ? " with model options" : ""));
      const double rc = cutoff_of(name);
      Contact c(name, rc, 1, params ? &*params : nullptr);
      c.run(2000); // models with bonds form some (bell defaults: ~80% of the pairs)
      const std::int64_t step = 2000;
      forces(*c.m, c.a, c.b, step);
      const NodeSet fa = c.a.nodes(), fb = c.b.nodes();
      // Newton's third law.
      const auto ta = c.a.total_force(), tb = c.b.total_force();
      double scale = 0;
      for (const NodeSet* n : {&fa, &fb})
        for (std::size_t i = 0; i < n->size(); ++i)
          scale = std::max({scale, std::abs(n->fx[i]), std::abs(n->fy[i]), std::abs(n->fz[i])});
      REQUIRE(scale > 0);
      for (int d = 0; d < 3; ++d)
        CHECK(std::abs(ta[std::size_t(d)] + tb[std::size_t(d)]) <= 1e-12 * scale);
      // Finite differences on every coordinate of every node.
      const double h = 1e-5;
      for (PointBody* body : {&c.a, &c.b}) {
        const NodeSet& f = body == &c.a ? fa : fb;
        for (std::size_t i = 0; i < body->nodes().size(); ++i)
          for (int d = 0; d < 3; ++d) {
            std::vector<double>& x = d == 0   ? body->nodes().x
                                     : d == 1 ? body->nodes().y
                                              : body->nodes().z;
            const double x0 = x[i];
            x[i] = x0 + h;
            forces(*c.m, c.a, c.b, step);
            const double ep = c.m->energy();
            x[i] = x0 - h;
            forces(*c.m, c.a, c.b, step);
            const double em = c.m->energy();
            x[i] = x0;
            const double fd = -(ep - em) / (2 * h);
            const double an = d == 0 ? f.fx[i] : d == 1 ? f.fy[i] : f.fz[i];
            INFO(body->name() << " node " << i << " axis " << d);
            CHECK(an == Approx(fd).margin(1e-6 * scale));
          }
      }
      CHECK(std::isfinite(c.m->energy()));
    }
}

TEST_CASE("contract: 1 and 2 threads give identical forces and energies") {
  for (const auto& name : adhesion_models()) {
    INFO("model " << name);
    const double rc = cutoff_of(name);
    Contact c1(name, rc, 5), c2(name, rc, 5);
    for (std::int64_t t = 0; t < 300; ++t) {
      forces(*c1.m, c1.a, c1.b, t, 1);
      forces(*c2.m, c2.a, c2.b, t, 2);
      c1.m->apply_topology(StepInfo{t, 1.0, 1});
      c2.m->apply_topology(StepInfo{t, 1.0, 2});
      using Field = std::vector<double> NodeSet::*;
      for (Field v : {&NodeSet::fx, &NodeSet::fy, &NodeSet::fz}) {
        REQUIRE(std::memcmp((c1.a.nodes().*v).data(), (c2.a.nodes().*v).data(),
                            c1.a.nodes().size() * sizeof(double)) == 0);
        REQUIRE(std::memcmp((c1.b.nodes().*v).data(), (c2.b.nodes().*v).data(),
                            c1.b.nodes().size() * sizeof(double)) == 0);
      }
      const double e1 = c1.m->energy(), e2 = c2.m->energy();
      REQUIRE(std::memcmp(&e1, &e2, sizeof(double)) == 0);
    }
  }
}

TEST_CASE("contract: in a periodic box the pairs are minimum images, each site once") {
  // A substrate one node wider than the period (a repeated row along x and y) and a cloud on
  // the corner of the seams: the same forces and energy as the cloud moved by whole lattice
  // steps into the interior (first step: no bonds yet, other substrate nodes draw other
  // numbers later), and over 3 steps as the cloud one period away (x + L, y - L).
  for (const auto& name : adhesion_models()) {
    INFO("model " << name);
    const double rc = cutoff_of(name);
    const int L = std::max(9, int(std::ceil(2 * rc)) + 1);
    PeriodicBox box;
    box.length[0] = box.length[1] = L;
    const auto run = [&](double sx, double sy, std::int64_t steps) {
      PointBody a("capsule"), b("substrate");
      for (int y = 0; y <= L; ++y)
        for (int x = 0; x <= L; ++x)
          b.add(x, y, 0.0);
      const CounterRng jit(3, streams::user);
      for (std::uint64_t k = 0; k < 9; ++k)
        a.add(L - 1.2 + 1.1 * double(k % 3) + 0.2 * jit.uniform(0, k) + sx,
              L - 1.3 + 1.1 * double(k / 3) + 0.2 * jit.uniform(1, k) + sy,
              0.9 + 0.4 * rc * jit.uniform(2, k));
      auto m = make(name, 5);
      m->set_period(box);
      m->bind(a, b);
      std::vector<double> out;
      for (std::int64_t t = 0; t < steps; ++t) {
        forces(*m, a, b, t);
        m->apply_topology(StepInfo{t, 1.0, 1});
      }
      for (std::size_t i = 0; i < a.nodes().size(); ++i)
        out.insert(out.end(), {a.nodes().fx[i], a.nodes().fy[i], a.nodes().fz[i]});
      out.push_back(m->energy());
      return out;
    };
    for (const auto& [sx, sy, steps] :
         {std::tuple{-double(L / 2), -double(L / 2), 1}, std::tuple{double(L), -double(L), 3}}) {
      INFO("moved by " << sx << ", " << sy);
      const std::vector<double> seam = run(0, 0, steps);
      double scale = 0;
      for (double v : seam)
        scale = std::max(scale, std::abs(v));
      REQUIRE(scale > 0);
      const std::vector<double> moved = run(sx, sy, steps);
      REQUIRE(moved.size() == seam.size());
      for (std::size_t k = 0; k < seam.size(); ++k)
        CHECK(moved[k] == Approx(seam[k]).margin(1e-9 * scale));
    }
  }
}

TEST_CASE("contract: save_state/load_state continue the model bit for bit") {
  for (const auto& name : adhesion_models())
    for (const auto& params : variants(name)) {
      INFO("model " << name << (params ? " with model options" : ""));
      const double rc = cutoff_of(name);
      const ParamSet* p = params ? &*params : nullptr;
      Contact ref(name, rc, 5, p), first(name, rc, 5, p), second(name, rc, 5, p);
      for (std::int64_t t = 0; t < 150; ++t) {
        ref.step(t);
        first.step(t);
      }
      const std::string archive = first.copy_state_to(second, name);
      for (std::int64_t t = 150; t < 300; ++t) {
        ref.step(t);
        second.step(t);
        using Field = std::vector<double> NodeSet::*;
        for (Field v : {&NodeSet::fx, &NodeSet::fy, &NodeSet::fz}) {
          REQUIRE(std::memcmp((ref.a.nodes().*v).data(), (second.a.nodes().*v).data(),
                              ref.a.nodes().size() * sizeof(double)) == 0);
          REQUIRE(std::memcmp((ref.b.nodes().*v).data(), (second.b.nodes().*v).data(),
                              ref.b.nodes().size() * sizeof(double)) == 0);
        }
      }
      Observables o1, o2;
      ref.m->observe(o1);
      second.m->observe(o2);
      CHECK(o1.values() == o2.values());
      // A truncated archive is refused with CheckpointError, never misread.
      if (archive.size() > 4) {
        Contact third(name, rc, 5, p);
        StateReader bad(std::string_view(archive).substr(0, archive.size() - 3), name);
        CHECK_THROWS_AS(third.m->load_state(bad), CheckpointError);
      }
    }
}

TEST_CASE("contract: drained events and the snapshot continue exactly across a checkpoint") {
  // Events are drained every 20 steps (an output interval); the checkpoint is taken at step
  // 153, between two drains, so events recorded before it are still pending in the model.
  // The models run with their small instance (contract::suite(): bell with rates that give
  // many ruptures in 300 steps).
  constexpr std::int64_t interval = 20, checkpoint = 153, end = 300;
  for (const auto& name : adhesion_models()) {
    INFO("model " << name);
    const double rc = cutoff_of(name);
    const ParamSet p = contract::adhesion_params(name);
    Contact ref(name, rc, 7, &p), first(name, rc, 7, &p), second(name, rc, 7, &p);
    EventTable table;
    std::string stream;
    std::vector<std::string> columns;
    auto drain = [&](Contact& c, std::vector<double>& all) {
      c.m->drain_events(table);
      all.insert(all.end(), table.rows.begin(), table.rows.end());
      if (!table.rows.empty()) {
        CHECK(table.rows.size() % table.columns.size() == 0);
        if (stream.empty()) stream = table.stream, columns = table.columns;
        CHECK(table.stream == stream);
        CHECK(table.columns == columns);
      }
      return table.rows.size();
    };
    std::vector<double> ref_rows, split_rows;
    for (std::int64_t t = 0; t < checkpoint; ++t) {
      ref.step(t);
      first.step(t);
      if ((t + 1) % interval == 0) {
        drain(ref, ref_rows);
        drain(first, split_rows);
      }
    }
    first.copy_state_to(second, name);
    std::size_t after_restore = 0; // rows drained at the first drain after the checkpoint
    for (std::int64_t t = checkpoint; t < end; ++t) {
      ref.step(t);
      second.step(t);
      if ((t + 1) % interval == 0) {
        drain(ref, ref_rows);
        const std::size_t n = drain(second, split_rows);
        if (t + 1 - interval < checkpoint) after_restore = n;
      }
    }
    drain(ref, ref_rows); // what is left at the end of a run (on_finish drains too)
    drain(second, split_rows);
    CHECK(contract::same_bits(ref_rows, split_rows, "event rows"));
    if (!ref_rows.empty())
      CHECK(after_restore > 0);
    else if (!table.columns.empty()) // the model has an event table, but it stayed empty
      WARN(name << " recorded no events: the event part of the checkpoint is not exercised");
    EventTable s1, s2;
    ref.m->snapshot(s1);
    second.m->snapshot(s2);
    CHECK(s1.stream == s2.stream);
    CHECK(s1.columns == s2.columns);
    CHECK(contract::same_bits(s1.rows, s2.rows, "snapshot rows"));
    Observables o1, o2;
    ref.m->observe(o1);
    second.m->observe(o2);
    CHECK(o1.names() == o2.names());
    CHECK(contract::same_bits(o1.values(), o2.values(), "observables"));
    const double e1 = ref.m->energy(), e2 = second.m->energy();
    CHECK(std::memcmp(&e1, &e2, sizeof e1) == 0);
  }
}

TEST_CASE("contract: observables, report, memory") {
  for (const auto& name : adhesion_models()) {
    INFO("model " << name);
    Contact c(name, cutoff_of(name));
    c.m->apply_topology(StepInfo{}); // before any compute_forces: a no-op
    c.run(10);
    Observables obs;
    c.m->observe(obs);
    CHECK_FALSE(obs.names().empty());
    CHECK(obs.names().size() == obs.units().size());
    for (double v : obs.values())
      CHECK(std::isfinite(v));
    GroupReport rep;
    CHECK_NOTHROW(c.m->report(rep, Units::paper()));
    CHECK(c.m->memory_bytes() > 0);
    CHECK(registry().adhesion(name).memory_estimate(
              ParamSet::from(registry().adhesion(name).schema, {})) > 0);
  }
}
