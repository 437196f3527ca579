// Registration of adhesion model "bell" and benchmark "adhesion".
#include <capsim/adhesion/bell.hpp>

#include <capsim/core/registry.hpp>

#include <algorithm>
#include <cstdint>
#include <memory>

namespace capsim::modules {

void register_adhesion_bell(Registry& registry) {
  using adhesion::BellAdhesion;
  using adhesion::BellParams;
  ModuleInfo<Adhesion> info;
  info.name = "bell";
  info.summary = "Stochastic Bell-model bonds (Hookean, force-dependent rupture) with "
                 "exponential repulsion";
  info.schema = BellParams::schema();
  // kappa/kT and r0 kappa/kT are ratios: kappa and kT scale together under time compression.
  info.schema.time_scaling("kappa", 1).time_scaling("k_on", 1).time_scaling("k_off", 1);
  // The two intervals are durations (paper steps): s times fewer steps, at least 1.
  info.schema.time_scaling("neighbour_interval", -1).time_scaling("decision_interval", -1);
  info.properties = [](const ParamSet& p) {
    return Properties{{"bond_stiffness", p.real("kappa")},
                      {"k_on", p.real("k_on")},
                      {"k_off", p.real("k_off")},
                      {"r_cut", p.real("r_cut_factor") * p.real("l_eq")}};
  };
  info.roles = {{"bond_stiffness", "kappa"}, {"k_on", "k_on"}, {"k_off", "k_off"}};
  info.create = [](const ParamSet& p, const BuildContext& ctx) -> std::unique_ptr<Adhesion> {
    return std::make_unique<BellAdhesion>(BellParams::from(p), ctx.seed,
                                          ctx.key_path.empty() ? "adhesion" : ctx.key_path);
  };
  // Alone (no scene): the object itself. In a scene: the arrays bind() and the step size by
  // the two bodies' node counts, and the bond and pair arrays for a full contact.
  info.memory_estimate = [](const ParamSet&) { return sizeof(BellAdhesion); };
  info.scene_memory_estimate = [](const ParamSet& p, const SceneSizes& z) {
    const BellParams bp = BellParams::from(p);
    const double a_adh = double(z.body_a.adhesive_nodes), b_adh = double(z.body_b.adhesive_nodes);
    const double threads = double(std::max(z.threads, 1));
    // node -> local maps of both bodies; per A adhesive node: ids, offsets, next counts;
    // per B adhesive node: ids, the one-thread force copy (x, y, z, 0), each thread's bond
    // slot, the cell list (cell, new cell, local, node; x, y, z; about one cell per node).
    double b = double(sizeof(BellAdhesion)) + 4.0 * double(z.body_a.nodes + z.body_b.nodes) +
               12.0 * a_adh + b_adh * (4.0 + 32.0 + 4.0 * threads + 40.0 + 8.0);
    // Pairs in range of one A node: B's adhesive nodes within r_cut of it, at most one per
    // dx^2 of a surface (node spacing >= 1 dx): pi (r_cut + 1)^2. In contact: a quarter of
    // A's adhesive nodes (a capsule flattened onto the substrate over its projected area,
    // pi R^2 of 4 pi R^2). Per bond: current and next lists (node a, b, local b: 4 bytes
    // each; hazard: 8) and a thread's next list (16); per pair: a force entry (node, x, y,
    // z: 28).
    const double rc = bp.r_cut();
    const double per_node = std::min(b_adh, 3.14159265358979323846 * (rc + 1) * (rc + 1));
    const double pairs = a_adh / 4 * per_node;
    b += pairs * (2 * (3 * 4 + 8) + 16 + 28);
    // Model options (the scalar step): per bond a rest length in the current and next lists
    // and a chunk's rest length, event time and flag (8 + 8 + 8 + 8 + 1); the candidate-pair
    // list, one B local index per pair within r_cut + skin.
    if (!bp.paper_schedule()) {
      const double reach = rc + (bp.neighbour_interval > 1 ? bp.neighbour_skin : 0.0);
      const double listed =
          a_adh / 4 * std::min(b_adh, 3.14159265358979323846 * (reach + 1) * (reach + 1));
      b += pairs * 33 + listed * 4;
    }
    return std::size_t(b);
  };
  info.doc =
      "Bonds between the adhesive nodes of body A (capsule) and body B (substrate; which of its "
      "nodes bind is set by the substrate's adhesive layer, 'top' or 'all'), paper eqs. 2-6.\n"
      "  bond:       U_b = kappa/2 (r - l_eq)^2, formed only for r < r_cut = r_cut_factor l_eq\n"
      "  repulsion:  U_s = u_s exp(-r/l_s) for every pair with r < r_cut (energy shifted to 0 "
      "at r_cut)\n"
      "  rupture:    k_r = k_off exp[r0kappa/kT (r - l_eq)]\n"
      "  formation:  k_f = k_on exp[r0kappa/kT (r - l_eq) - kappa/kT (r - l_eq)^2/2] "
      "(detailed balance)\n"
      "  per step:   w = 1 - exp(-k dt), bonds reshuffled every step; rupture sampled by the "
      "integrated hazard (threshold E ~ Exp(1) per bond, break when sum k_r dt >= E: the same "
      "law); random numbers keyed by (seed, stream, step, capsule node, substrate node)\n"
      "kappa_over_kT is not given by the paper; the default 2.1/dx^2 is kappa dx^2/(k_B 298 K) "
      "in the paper's units.\n"
      "Model options (defaults: the paper as written, the vectorised step; any other value runs "
      "a scalar step):\n"
      "  bond_reference: paper | tether (born unstressed at its formation length r_f; spring, "
      "energy and k_r use r - r_f; k_f = k_on)\n"
      "  max_bonds_per_node: bonds per capsule node and per substrate node (0: no limit; "
      "granted earliest event time first)\n"
      "  neighbour_interval, neighbour_skin: candidate pairs searched every N steps within "
      "r_cut + skin (renewed early when a node moved > skin/2; skin 0: frozen list)\n"
      "  decision_interval: formation/rupture decided every N steps, w = 1 - exp(-k N dt), "
      "rupture by the hazard integrated over the N steps\n"
      "Contact observables: contact_x/y/z (mean substrate anchor), contact_radius_rms, "
      "contact_radius_max (in-plane distances of the bonded capsule nodes from it), "
      "tension_moment_y, "
      "bonds_rear/front, mean_stretch_rear/front.\n"
      "References: Bell, Science 200, 618 (1978); Dembo et al., Proc. R. Soc. Lond. B 234, 55 "
      "(1988); Hammer & Apte, Biophys. J. 63, 35 (1992). Page: docs/modules/adhesion_bell.md";
  registry.add_adhesion(std::move(info));
  // Reference fluid: built at run time through the registry's lbm_d3q19 factory, when the
  // registry the benchmark runs from has one, so adhesion_bell does not link the fluid module.
  registry.add_benchmark(
      {"adhesion",
       "Bell adhesion step with ~15,000 bonds vs the D3Q19 70x40x46 fluid step "
       "and its in-place copy bound (--sweep: bond count vs kappa_over_kT)",
       [](const Registry& reg, const std::vector<std::string>& args, std::ostream& out) {
         adhesion::BenchFluidFactory fluid;
         if (const Registry::Entry* e = reg.find("lbm_d3q19"); e && e->kind == ModuleKind::Fluid) {
           fluid = [&reg]() {
             const ModuleInfo<Fluid>& lbm = reg.fluid("lbm_d3q19");
             BuildContext ctx;
             ctx.name = "fluid";
             ctx.key_path = "fluid";
             const ParamSet p = ParamSet::from(lbm.schema,
                                               {{"nx", std::int64_t(70)},
                                                {"ny", std::int64_t(40)},
                                                {"nz", std::int64_t(46)},
                                                {"tau", 1.0}},
                                               "fluid");
             return lbm.create(p, ctx);
           };
         }
         return adhesion::run_adhesion_benchmark(args, out, fluid);
       }});
}

} // namespace capsim::modules
