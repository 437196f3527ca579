// capsim/adhesion/bell.hpp -- stochastic Bell-model bonds plus non-specific repulsion
// between a capsule (body A) and a substrate (body B). Registered as adhesion model "bell".
//
// What it models (paper sec. 2.1, eqs. 2-6; sec. 2.3)
//   Every adhesive node i of A (the capsule's outer layer) and every adhesive node j of B
//   (the substrate nodes that B's adhesive_nodes() exposes: the substrate module's "top" or
//   "all" setting decides which) form a candidate pair when r = |x_i - x_j| < r_cut.
//   * A bond is a Hookean spring, eq. 2:           U_b(r) = kappa/2 (r - l_eq)^2.
//   * Every candidate pair feels the repulsion, eq. 3: U_s(r) = u_s exp(-r/l_s), r < r_cut,
//     energy shifted by -U_s(r_cut) (force unchanged, jumps to 0 at r_cut).
//   * Rupture rate (Bell), eq. 4:  k_r(r) = k_off exp[(r0 kappa/kT) (r - l_eq)].
//   * Formation rate from detailed balance, eq. 5, k_f/k_r = (k_on/k_off) exp(-U_b/kT):
//         k_f(r) = k_on exp[(r0 kappa/kT)(r - l_eq) - (kappa/kT)(r - l_eq)^2 / 2].
//   * Per-step probabilities, eq. 6: w = 1 - exp(-k dt), evaluated as -expm1(-exp(log k dt))
//     from log k (exact for k dt ~ 1e-300, exactly 1 for k dt > e^40, never NaN or inf).
//   BellBond (below) evaluates these equations for one pair, one function per equation.
//   Each step (bonds are reshuffled every step, as in the paper): an existing bond ruptures
//   with w_r(r); an unbonded candidate pair (r < r_cut) forms a bond with w_f(r). Rupture is
//   sampled by the integrated hazard (the same law, no draw per bond and step): a bond gets a
//   threshold E ~ Exp(1) when it forms and breaks in the first step in which the integrated
//   rate H = sum k_r(r) dt reaches E, so it survives n steps with probability
//   exp(-sum k_r dt) = prod (1 - w_r). Its state is the remaining hazard E - H. Formation
//   happens only within r_cut; an existing bond stretched beyond r_cut is NOT cut: it keeps
//   its spring force until it ruptures (k_r grows exponentially with the stretch). A bond
//   formed in a step exerts force from the next step on. Decisions are made in
//   compute_forces() and committed in apply_topology().
//   Periodic box (a scene with a fluid: Adhesion::period()): every distance is the minimum
//   image along the periodic axes, and one copy of each substrate site is adhesive
//   (pair_search.hpp, docs/modules/adhesion_bell.md "Periodic box").
//   Randomness: CounterRng(seed, streams::bond_formation) at (step, entity = capsule_node << 32
//   | substrate_node) for the formation decision; CounterRng(seed, streams::bond_rupture) at
//   (formation step, entity) for the threshold E = -log u (at step 2^64 - 1 for bonds given
//   by set_bonds()/form_all_bonds() without hazard state): pure functions of the pair and the
//   step, so the bond history is identical for any thread count and after a restart (with
//   the remaining hazards, bond_hazard_left()).
//
// Parameters (lattice units: dx = dt = node mass = 1; energy unit m dx^2/dt^2)
//   kappa             [m/dt^2]   3.0e-7   bond spring constant (paper Table 1)
//   l_eq              [dx]       2.0      bond rest length
//   r_cut_factor      [1]        2.0      r_cut = r_cut_factor * l_eq (paper: r_cut = 2 l_eq)
//   k_on              [1/dt]     1.0e-3   on-rate of an unstressed bond
//   k_off             [1/dt]     1.67e-5  off-rate of an unstressed bond (paper 3.3e-6..1.67e-5)
//   r0_kappa_over_kT  [1/dx]     0.9      r0 kappa/kT (the paper prints dx^2; it must be 1/dx)
//   kappa_over_kT     [1/dx^2]   2.1      kappa/kT; NOT in the paper, needed by eq. 5. Default:
//                                         kappa dx^2/(k_B T) with the paper's units (dx=0.8um,
//                                         water, dt=1.07e-7 s) at T = 298 K (2.09 at 300 K). See
//                                         docs/modules/adhesion_bell.md for its effect.
//   u_s_over_kappa    [dx^2]     14.4     u_s = 14.4 kappa dx^2
//   l_s               [dx]       0.75     repulsion length
//   rupture_buffer    [events]   1000000  capacity of the rupture-event buffer (oldest kept)
//   cut_at_r_cut, repel_bonded            readings of the paper (see BellParams)
//   Model options the paper leaves open (defaults: the paper as written, and the vectorised
//   step; any other value runs the scalar step of src/bell_options.cpp):
//   bond_reference    paper | tether: a tether is born unstressed, its rest length is its
//                                         length at formation r_f (per-bond state); spring,
//                                         energy and k_r use r - r_f, k_f = k_on
//   max_bonds_per_node [bonds]   0        per capsule node and per substrate node (0: none);
//                                         formations granted earliest event time first
//   neighbour_interval [steps]   1        candidate pairs searched every N steps ...
//   neighbour_skin     [dx]      0        ... within r_cut + skin, renewed early once a node
//                                         moved > skin/2 (0: frozen list in between)
//   decision_interval  [steps]   1        formation/rupture at t % N == 0, w = 1 - exp(-k N dt)
//
// Scene (YAML):
// clang-format off
// adhesion: [{model: bell, between: [capsule, substrate], kappa: 3.0e-7, k_off: 1.67e-5, k_on: 1.0e-3}]
// clang-format on
//
// References: G. I. Bell, Science 200, 618 (1978); D. A. Hammer and S. M. Apte, Biophys. J.
// 63, 35 (1992); the paper reproduced here, sec. 2.1-2.3.
#pragma once

#include <capsim/adhesion/pair_search.hpp>
#include <capsim/core/params.hpp>
#include <capsim/core/rng.hpp>
#include <capsim/interfaces/adhesion.hpp>
#include <capsim/interfaces/fluid.hpp>

#include <cmath>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace capsim {
class Registry;
namespace modules {
/// Registers adhesion model "bell" and benchmark "adhesion".
void register_adhesion_bell(Registry& registry);
} // namespace modules
} // namespace capsim

namespace capsim::adhesion {

namespace bell_kernels {
struct PairArrays; // the vectorised pair loop's view of its arrays (src/bell_kernels.hpp)
struct PairLaw;    // the pair loop's constants for one step (src/bell_kernels.hpp)
} // namespace bell_kernels

/// Which length a bond's spring, energy and rupture rate are measured from (`bond_reference`).
enum class BondReference {
  paper, ///< eq. 2 as written: U = kappa/2 (r - l_eq)^2 from birth, stretch r - l_eq
  tether ///< born unstressed: rest length r_formed = r at formation, stretch r - r_formed
};

/// Parameters of the Bell model (see the header comment). C++ drivers may fill this with
/// designated initialisers; BellAdhesion's constructor validates it against schema().
struct BellParams {
  double kappa = 3.0e-7;
  double l_eq = 2.0;
  double r_cut_factor = 2.0;
  double k_on = 1.0e-3;
  double k_off = 1.67e-5;
  double r0_kappa_over_kT = 0.9;
  double kappa_over_kT = 2.1;
  double u_s_over_kappa = 14.4;
  double l_s = 0.75;
  std::int64_t rupture_buffer = 1000000;
  /// true: a bond stretched to r >= r_cut breaks in that step (pair-list reading of the paper);
  /// false (default): it keeps pulling until its Bell hazard runs out.
  bool cut_at_r_cut = false;
  /// true (default): the repulsion of eq. 3 acts on every pair within r_cut, bonded or not;
  /// false: only on unbonded pairs (a bonded pair feels its spring alone).
  bool repel_bonded = true;
  /// The model choices the paper leaves open (docs/modules/adhesion_bell.md, "Model options");
  /// the defaults are the paper as written.
  BondReference bond_reference = BondReference::paper;
  /// Most bonds a capsule node or a substrate node may hold (0: no limit); formations beyond
  /// it are refused, earliest event time first.
  std::int64_t max_bonds_per_node = 0;
  /// Steps between candidate-pair searches (1: every step); the list holds the pairs within
  /// r_cut + neighbour_skin at the search and is also renewed once any adhesive node has moved
  /// more than neighbour_skin/2 since then (skin 0: the list is frozen in between).
  std::int64_t neighbour_interval = 1;
  double neighbour_skin = 0.0;
  /// Steps between formation/rupture decisions (1: every step): at steps t with
  /// t % decision_interval == 0, w_f = 1 - exp(-k_f N dt), rupture by the hazard integrated
  /// over the N steps since the previous decision.
  std::int64_t decision_interval = 1;

  double r_cut() const { return r_cut_factor * l_eq; }
  /// Every model option at the paper's value: the step runs the vectorised pair loop.
  bool paper_schedule() const {
    return bond_reference == BondReference::paper && max_bonds_per_node == 0 &&
           neighbour_interval == 1 && decision_interval == 1;
  }
  static const Schema& schema();
  /// Reads a validated ParamSet.
  static BellParams from(const ParamSet& p);
  /// Throws ConfigError (key `key_path`.<key>) for any value outside its schema range.
  void validate(const std::string& key_path = "adhesion") const;
};

/// w = 1 - exp(-exp(log_k_dt)): the per-step probability of an event of rate k, from
/// log(k dt). Accurate for tiny k dt (expm1), exactly 1 for k dt > e^40 (no exp overflow),
/// in [0, 1] for every input; NaN input gives 0.
inline double step_probability(double log_k_dt) noexcept {
  if (!(log_k_dt < 40.0)) return log_k_dt >= 40.0 ? 1.0 : 0.0;
  return -std::expm1(-std::exp(log_k_dt));
}

/// The bond physics of one capsule-substrate pair at distance r [dx], paper eqs. 2-6, one
/// function per equation: the scalar reference for the vectorised pair loop (src/bell_kernels.hpp
/// is tested against it). Rates in log space, so that no finite r overflows.
struct BellBond {
  double kappa, l_eq;         ///< eq. 2: spring constant [m/dt^2], rest length [dx]
  ExpRepulsion repulsion;     ///< eq. 3: u_s = u_s_over_kappa kappa, l_s, cut at r_cut
  double log_k_off, log_k_on; ///< eqs. 4-5: log of the rates [1/dt] (-inf for a zero rate)
  double s, q;                ///< s = r0 kappa/kT [1/dx], q = kappa/kT [1/dx^2]

  explicit BellBond(const BellParams& p)
      : kappa(p.kappa), l_eq(p.l_eq), repulsion{p.u_s_over_kappa * p.kappa, p.l_s, p.r_cut()},
        log_k_off(std::log(p.k_off)), log_k_on(std::log(p.k_on)), s(p.r0_kappa_over_kT),
        q(p.kappa_over_kT) {
    repulsion.prepare();
  }
  /// Eq. 2: U_b(r) = kappa/2 (r - l_eq)^2.
  double energy(double r) const { return 0.5 * kappa * (r - l_eq) * (r - l_eq); }
  /// -dU_b/dr = -kappa (r - l_eq): the spring force along r (positive pushes the nodes apart).
  double force(double r) const { return -kappa * (r - l_eq); }
  /// Eq. 4: k_r(r) = k_off exp[(r0 kappa/kT)(r - l_eq)], as log k_r.
  double log_rupture(double r) const { return log_k_off + s * (r - l_eq); }
  /// Eq. 5 solved for k_f: k_f = k_r (k_on/k_off) exp(-U_b/kT)
  ///   = k_on exp[(r0 kappa/kT) d - (kappa/kT) d^2/2], d = r - l_eq, written d (s - q d/2) so
  /// that no inf - inf occurs; as log k_f.
  double log_formation(double r) const {
    const double d = r - l_eq;
    return log_k_on + d * (s - 0.5 * q * d);
  }
  double k_r(double r) const { return std::exp(log_rupture(r)); }
  double k_f(double r) const { return std::exp(log_formation(r)); }
  /// Eq. 6: w_r = 1 - exp(-k_r dt), the probability that a bond breaks in a step of dt.
  double w_rupture(double r, double dt) const {
    return step_probability(log_rupture(r) + std::log(dt));
  }
  /// Eq. 6: w_f = 1 - exp(-k_f dt), the probability that a free pair bonds in a step of dt.
  double w_formation(double r, double dt) const {
    return step_probability(log_formation(r) + std::log(dt));
  }
};

/// One bond rupture, as seen from the capsule's contact centre (the centroid of the bond
/// midpoints of all bonds that existed in that step).
struct RuptureEvent {
  std::int64_t step;           ///< step in which the bond broke
  double dx, dy;               ///< bond midpoint minus contact centre, in x and y [dx]
  double r;                    ///< sqrt(dx^2 + dy^2): distance from the contact centre [dx]
  double length;               ///< bond length when it broke [dx]
  std::int32_t a_node, b_node; ///< capsule and substrate node indices
};

/// The contact seen through the bond population (observables of `bell`, docs/modules/
/// adhesion_bell.md "Contact observables"). Flow along +x, substrate normal +z: the
/// flow-shear plane is x-z and moments are about +y.
struct BellContact {
  std::int64_t bonds = 0;        ///< bonds counted
  std::int64_t bonded_nodes = 0; ///< distinct capsule nodes with at least one bond
  double cx = 0, cy = 0, cz = 0; ///< contact centre: mean substrate anchor of the bonds [dx]
  /// RMS and largest in-plane distance of the bonded capsule nodes from the centre [dx].
  double radius_rms = 0, radius_max = 0;
  /// Sum over bonds of ((x_i - c) x T)_y: T the spring force of the bond on capsule node i,
  /// lever arm from the contact centre to x_i [m dx^2/dt^2]; > 0 turns +z into +x (the sense
  /// in which a shear flow along +x over the substrate rolls the capsule).
  double tension_moment = 0;
  std::int64_t rear = 0, front = 0;           ///< bonds with x_i < cx, x_i > cx
  double stretch_rear = 0, stretch_front = 0; ///< their mean stretch r - rest length [dx]
};

class BellAdhesion final : public Adhesion {
public:
  /// Validates `params` (ConfigError names `key_path`.<key>).
  BellAdhesion(const BellParams& params, std::uint64_t seed,
               const std::string& key_path = "adhesion");

  std::string_view model() const override { return "bell"; }
  void bind(ElasticBody& a, ElasticBody& b) override;
  void compute_forces(const StepInfo& step) override;
  void apply_topology(const StepInfo& step) override;
  /// Bond + repulsion energy of the configuration seen by the last compute_forces() (or by
  /// form_all_bonds()/set_bonds(), which evaluate it without forces).
  double energy() const override { return energy_; }
  void report(GroupReport& report, const Units& units) const override;
  /// bonds, bonds_formed / bonds_broken (since the previous observe() call), their running
  /// totals, pairs_in_range, mean_bond_tension (kappa (r - l_eq), positive when stretched),
  /// mean_bond_length, energy, ruptures_dropped, and the contact observables of contact()
  /// (contact_x/y/z, contact_radius_rms, contact_radius_max, bonded_capsule_nodes,
  /// tension_moment_y, bonds_rear, bonds_front, mean_stretch_rear, mean_stretch_front).
  void observe(Observables& out) const override;
  /// The contact measures of the bonds present now, at the nodes' present positions.
  BellContact contact() const;
  std::size_t memory_bytes() const override;
  /// Checkpoint: the bonds with their remaining hazards, rupture events not yet drained, the
  /// counters and the last step's observables (docs/checkpoint.md).
  void save_state(StateWriter& out) const override;
  void load_state(StateReader& in) override;

  const BellParams& params() const { return params_; }
  /// The bond physics of eqs. 2-6 with these parameters.
  const BellBond& physics() const { return physics_; }

  // --- bond list (SoA, grouped by capsule node in adhesive-list order) -------------------
  std::size_t bond_count() const { return bond_a_.size(); }
  std::span<const std::int32_t> bond_nodes_a() const { return bond_a_; } ///< capsule node ids
  std::span<const std::int32_t> bond_nodes_b() const { return bond_b_; } ///< substrate ids
  /// Remaining integrated hazard E - H (> 0) of each bond, same order as bond_nodes_a/b(): the
  /// bond breaks in the first step whose k_r(r) dt uses it up.
  std::span<const double> bond_hazard_left() const { return bond_h_; }
  /// Rest length of each bond (bond_reference tether: its length at formation), same order;
  /// empty with bond_reference paper (every bond rests at l_eq).
  std::span<const double> bond_rest_length() const { return bond_l0_; }
  /// Rest length of bond k (l_eq, or its length at formation for a tether).
  double rest_length(std::size_t k) const { return bond_l0_.empty() ? params_.l_eq : bond_l0_[k]; }
  /// Replaces the bond list (order within one capsule node is kept). With `hazard_left` (one
  /// value per bond, from bond_hazard_left()) it is a checkpoint restart: lists saved from
  /// bond_nodes_a/b() and bond_hazard_left() (and, for tethers, bond_rest_length()) restore
  /// the run bit for bit. Without it, it is an initial condition: every bond gets a fresh
  /// threshold (memoryless: the same law). `rest_length` (tether only; one value per bond)
  /// gives the rest lengths; without it a tether rests at its present length (born now).
  /// Throws Error for a pair that is not (adhesive node of A, adhesive node of B) or appears
  /// twice, for a hazard that is not finite or (decision_interval 1) not positive, or for a
  /// rest length that is not finite and >= 0.
  void set_bonds(std::span<const std::int32_t> a_nodes, std::span<const std::int32_t> b_nodes,
                 std::span<const double> hazard_left = {},
                 std::span<const double> rest_length = {});
  /// Bonds every candidate pair within r_cut now (an initial condition: e.g. the benchmark,
  /// or starting a contact from the fully bound state). Applied immediately.
  void form_all_bonds();

  // --- rupture events --------------------------------------------------------------------
  /// Moves the buffered rupture events (oldest first) to the end of `out`; the buffer keeps
  /// its capacity. When more than rupture_buffer events pile up undrained, the newest are
  /// dropped and counted (ruptures_dropped).
  void drain_ruptures(std::vector<RuptureEvent>& out);
  /// The Adhesion event interface: the same events as a table, stream "ruptures" (the output
  /// layer writes them to <instance>.ruptures.csv: the data of the paper's Fig. 8).
  void drain_events(EventTable& out) override;
  /// The bonds present now, stream "bond_state": midpoint relative to the contact centre (the
  /// centroid of all bond midpoints), length, tension, k_r dt and w_r = 1 - exp(-k_r dt) (eqs.
  /// 4 and 6) at the present length, and the two nodes. The rates are those of the step just
  /// done (the time step is the one compute_forces last used).
  void snapshot(EventTable& out) const override;
  std::size_t buffered_ruptures() const { return events_.size(); }

  // --- counters --------------------------------------------------------------------------
  std::int64_t formed_last_step() const { return formed_step_; }
  std::int64_t broken_last_step() const { return broken_step_; }
  std::int64_t formed_total() const { return formed_total_; }
  std::int64_t broken_total() const { return broken_total_; }
  std::int64_t pairs_in_range() const { return pairs_in_range_; }

  /// Capsule nodes per parallel chunk (fixed: results do not depend on the thread count).
  static constexpr std::size_t chunk_size = 16;

private:
  struct Chunk {
    // Forces on B's nodes, [0, nf): added in chunk order (arrays only grow).
    std::vector<std::int32_t> f_node;
    std::vector<double> f_x, f_y, f_z;
    std::size_t nf = 0;
    // Surviving + new bonds, grouped by A local index, [0, nb).
    std::vector<std::int32_t> next_b_local, next_b;
    std::vector<double> next_h;
    std::size_t nb = 0;
    // Model options only (src/bell_options.cpp): rest lengths of the next bonds, whether an
    // entry is a formation (1; 2: refused by max_bonds_per_node) and its event time, and the
    // candidate-pair list of the chunk's capsule nodes (offsets per node, B local indices).
    std::vector<double> next_l0, next_tau;
    std::vector<std::uint8_t> next_fresh;
    std::vector<std::int32_t> nl_off, nl_jb;
    std::vector<RuptureEvent> events; // absolute midpoints (x, y) in dx, dy
    double energy = 0, tension = 0, length = 0, mid_x = 0, mid_y = 0;
    std::int64_t bonds = 0, formed = 0, broken = 0, pairs = 0;
    std::int64_t bad_a = -1, bad_b = -1;
    double bad_value = 0;
    void reset();
    void reserve_forces(std::size_t n);
    void reserve_bonds(std::size_t n);
    std::size_t memory_bytes() const;
  };
  struct Scratch {
    std::vector<std::int32_t> slot; // per B local index: bond of the current A node, or -1
    // Candidate pairs of the current A node, in visit order (see bell.cpp): B local index,
    // B node, bond index within the A node (-1: none), distance vector, r^2, the bond's
    // remaining hazard after this step; cell_slot and row_r2 for the portable scan.
    std::vector<std::int32_t> jb, j, bond, cell_slot;
    std::vector<double> dx, dy, dz, r2, h, row_r2;
    // Unbonded pairs of the current A node (formation draws).
    std::vector<std::int32_t> free_q, free_j;
    std::vector<double> free_u;
    std::size_t capacity = 0; // of the per-pair arrays
    void reserve_pairs(std::size_t n);
    std::size_t memory_bytes() const;
    bell_kernels::PairArrays pairs(); // views of the per-pair arrays (until reserve_pairs)
  };
  struct ChunkSums; // (src/bell.cpp)
  struct NodeStep;  // one capsule node's share of a step (src/bell.cpp)

  // The step, per chunk of capsule nodes and per capsule node (src/bell.cpp).
  void process_chunk(Chunk& c, std::size_t begin, std::size_t end, const StepInfo& step,
                     Scratch& scratch);
  void process_node(Chunk& c, Scratch& scratch, const bell_kernels::PairLaw& law, ChunkSums& sums,
                    std::int64_t step, std::size_t ia);
  void find_candidates(NodeStep& ns);
  void pair_forces(NodeStep& ns);
  void next_bonds(NodeStep& ns);
  void stretched_bonds(NodeStep& ns);
  void form_bonds(NodeStep& ns);
  void rebuild_offsets();
  void evaluate_energy_only();
  struct StepTotals {
    std::int64_t formed, broken;
    std::size_t next_total; // entries of the chunks' next bond lists
    double cx, cy;          // centroid of the midpoints of the step's bonds
  };
  StepTotals reduce_chunks();
  void build_cells(std::int64_t step, double cutoff);      // NumericalInstability for a bad node
  void throw_if_bad(std::int64_t step) const;              // a chunk met a non-finite value
  void queue_events(const Chunk& c, double cx, double cy); // relative to the contact centre
  // The step with model options (src/bell_options.cpp): scalar, per chunk of capsule nodes.
  void compute_forces_options(const StepInfo& step, int threads);
  void process_chunk_options(Chunk& c, std::size_t begin, std::size_t end, std::int64_t step,
                             Scratch& scratch);
  void build_neighbours(Chunk& c, std::size_t begin, std::size_t end);
  bool neighbours_stale(std::int64_t step) const;
  void refuse_over_limit();
  void save_options_state(StateWriter& out) const;
  void load_options_state(StateReader& in);

  BellParams params_;
  BellBond physics_;
  CounterRng rng_rupture_, rng_formation_;
  std::string key_path_;

  ElasticBody* a_ = nullptr;
  ElasticBody* b_ = nullptr;
  std::vector<std::int32_t> a_ids_, b_ids_;           // adhesive node lists (local -> node)
  std::vector<std::int32_t> a_local_of_, b_local_of_; // node -> local (-1: not adhesive)
  bool b_contiguous_ = false;                         // b_ids_ is one range of node ids

  // Current bonds, grouped by A local index: [off_[ia], off_[ia+1]); bond_h_: remaining
  // integrated hazard E - H of each bond (persistent state, with bond_a_ and bond_b_).
  std::vector<std::int32_t> bond_a_, bond_b_, bond_b_local_, off_;
  std::vector<double> bond_h_;
  std::vector<double> bond_l0_, next_l0_; // tether: rest length per bond (empty: paper)
  // Decided in compute_forces, committed by apply_topology.
  std::vector<std::int32_t> next_a_, next_b_, next_b_local_, next_count_;
  std::vector<double> next_h_;
  std::vector<RuptureEvent> pending_events_;
  bool pending_ = false;
  std::int64_t pending_formed_ = 0, pending_broken_ = 0;

  CellList cells_;
  double log_dt_ = 0, w_f_bound_ = 1; // per-step constants (compute_forces)
  // This step runs on one thread (compute_forces): chunks add the substrate forces and write
  // the next bond list (from direct_pos_ on) themselves.
  bool direct_ = false;
  std::size_t direct_pos_ = 0;
  std::vector<double> b_force_; // direct: B's force accumulators, (x, y, z, 0) per B local index
  std::vector<Chunk> chunks_;
  std::vector<Scratch> scratch_;

  // Model options: the step decides (t % decision_interval == 0), the candidate-pair list is
  // renewed this step; the list's build step (-1: none) and, with a skin, the adhesive nodes'
  // positions at the build (A's then B's, x y z); the per-node bond counts of the limit.
  bool decide_ = true, renew_ = true;
  double log_decision_dt_ = 0;
  std::int64_t nl_step_ = -1;
  std::vector<double> nl_ref_;
  std::vector<std::int32_t> count_a_, count_b_;
  struct Formation {
    double tau;
    std::int32_t a, b;
    std::uint32_t chunk, index;
  };
  std::vector<Formation> formations_;

  std::vector<RuptureEvent> events_;
  std::int64_t dropped_ = 0;
  double energy_ = 0, mean_tension_ = 0, mean_length_ = 0;
  std::int64_t pairs_in_range_ = 0, bonds_seen_ = 0;
  std::int64_t formed_step_ = 0, broken_step_ = 0, formed_total_ = 0, broken_total_ = 0;
  mutable std::int64_t formed_observed_ = 0, broken_observed_ = 0;
};

// --- benchmark -----------------------------------------------------------------------------
/// `capsim bench adhesion` and the executable capsim_bench_adhesion. Arguments:
///   --steps N (1000 timed steps in all)  --reps N (5 repetitions of N/reps steps)
///   --threads T (OMP_NUM_THREADS when set, else OpenMP's default)  --patch N (20: N x N nodes)
///   --set KEY=VALUE   a bell parameter (repeatable; e.g. --set decision_interval=10)
///   --json            one JSON object instead of the table (capsim/core/bench_report.hpp)
///   --sweep           table of equilibrium bond count vs kappa_over_kT instead of timing
///   --sweep-steps N (6000)  --help
/// Each repetition's adhesion steps are followed by as many steps of the reference fluid and
/// sweeps of the in-place copy bound of its lattice (capsim/core/bandwidth.hpp), same threads.
/// Writes a report to `out`; returns 0, or 2 for bad arguments.
int run_adhesion_benchmark(const std::vector<std::string>& args, std::ostream& out);
/// Builds the fluid whose full step (apply_boundaries + collide_stream) is the benchmark's
/// reference: the paper's 70 x 40 x 46 box at tau = 1. Empty: only the copy bound is timed.
using BenchFluidFactory = std::function<std::unique_ptr<Fluid>()>;
/// As above, also timing `fluid()`'s step in the same process (registration passes the
/// "lbm_d3q19" factory when that module is registered before this one, as in the builtin list).
int run_adhesion_benchmark(const std::vector<std::string>& args, std::ostream& out,
                           const BenchFluidFactory& fluid);

} // namespace capsim::adhesion
