// lbm_d3q19.cpp -- D3Q19 BGK fluid: construction, the two step phases, diagnostics.
//
// Memory layout. Each of the two lattices A/B is one array of 19 q-major blocks; a block holds
// one double per cell of the padded grid (nx+2)(ny+2)(nz+2) with x fastest. The ghost layer
// turns the pull (reversed-propagation) update into a uniform stencil: cell i pulls population
// q from i - off_q in the source lattice, for every interior cell, with no index wrapping or
// boundary test in the inner loop. The ghost slots that will be pulled are filled before each
// update: the periodic x images by the previous update itself (each row writes its own, while
// in cache; reinitialise keeps them), the y images (and z when there are no walls) and the
// bounced populations of the walls and of body links by apply_boundaries. A ghost (or solid) slot
// (y, qbar) is pulled by exactly one cell, y - c_qbar, so every link owns its slot: no write
// conflicts.
//
// Why A/B and not AA: the A/B swap keeps one kernel (AA needs an even and an odd kernel with
// different bounce-back bookkeeping) and lets the boundary phase write bounced values into
// ghost/solid slots of the source lattice without touching any fluid cell's state. The price
// is twice the population memory: 39 MB for the paper's 70x40x46 box, 0.67 GB at 128^3.
#include <capsim/fluid/lbm_d3q19.hpp>

#include "d3q19_kernel.hpp"
#include "initial_flow.hpp"

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

// "No loop-carried dependence" for GCC's vectoriser; clang has no such pragma (its own
// vectoriser needs no hint here).
#if defined(__GNUC__) && !defined(__clang__)
#define CAPSIM_IVDEP _Pragma("GCC ivdep")
#else
#define CAPSIM_IVDEP
#endif

namespace capsim {

namespace {
namespace k = lbm::d3q19;

constexpr double cs2 = 1.0 / 3.0;

std::string key(const LbmD3Q19Params& p, const char* name) {
  return p.key_path.empty() ? std::string(name) : p.key_path + "." + name;
}

using k::padded_block;

// The value of `key` in a parameter struct (the schema's keys, in any order).
ParamValue value_of(const LbmD3Q19Params& p, const std::string& name) {
  if (name == "nx") return std::int64_t{p.nx};
  if (name == "ny") return std::int64_t{p.ny};
  if (name == "nz") return std::int64_t{p.nz};
  if (name == "tau") return p.tau;
  if (name == "rho0") return p.rho0;
  if (name == "top_wall_velocity") return p.top_wall_velocity;
  if (name == "top_wall_start_step") return p.top_wall_start_step;
  if (name == "bottom_wall") return p.bottom_wall;
  if (name == "top_wall") return p.top_wall;
  if (name == "body_force") return p.body_force;
  if (name == "mach_warning") return p.mach_warning;
  if (name == "velocity_limit") return p.velocity_limit;
  if (name == "initial_flow") return p.initial_flow;
  if (name == "initial_velocity") return p.initial_velocity;
  CAPSIM_CHECK(false, "lbm_d3q19: schema key without a parameter: " + name);
  return 0.0;
}

} // namespace

Schema LbmD3Q19::schema() {
  const double inf = std::numeric_limits<double>::infinity();
  Schema s;
  s.integer("nx", 70, 1, 100000, "cells", "lattice nodes along x (periodic; paper 70)");
  s.integer("ny", 40, 1, 100000, "cells", "lattice nodes along y (periodic; paper 40)");
  s.integer("nz", 46, 1, 100000, "cells",
            "lattice nodes along z, between the walls at z = -1/2 and nz - 1/2 (paper 46)");
  s.real("tau", 1.0, 0.5, inf, "dt",
         "BGK relaxation time; viscosity nu = (tau - 1/2)/3 dx^2/dt (paper 1)", true, false);
  s.real("rho0", 1.0, 0.0, inf, "m/dx^3", "reference density: initial state and moving-wall term",
         true, false);
  s.real("top_wall_velocity", 0.0, -inf, inf, "dx/dt",
         "x-velocity of the top wall once it moves (paper 1e-4)", false, false);
  s.integer("top_wall_start_step", 0, 0, std::numeric_limits<std::int64_t>::max(), "steps",
            "first step at which the top wall moves; at rest before (paper 150000)");
  s.boolean("bottom_wall", true, "flat no-slip wall at z = -1/2 (off with top_wall: z periodic)");
  s.boolean("top_wall", true, "flat wall at z = nz - 1/2 (off with bottom_wall: z periodic)");
  s.vec3("body_force", {0.0, 0.0, 0.0}, -inf, inf, "m*dx/dt^2",
         "uniform body-force density on every fluid cell (Guo forcing)");
  s.real("mach_warning", 0.1, 0.0, inf, "1",
         "report() warns when the estimated Mach number exceeds this", true, false);
  s.real("velocity_limit", 1.0 / std::sqrt(3.0), 0.0, inf, "dx/dt",
         "the run stops (NumericalInstability) when a cell's |u| exceeds this: the lattice "
         "cannot represent it (default c_s, Ma = 1)",
         true, false);
  s.choice("initial_flow", "rest", {"rest", "uniform", "couette", "poiseuille"},
           "initial state: rest; uniform (initial_velocity everywhere); couette (the linear "
           "profile of the moving top wall); poiseuille (the steady profile of body_force and "
           "the walls); couette/poiseuille start from the lattice's steady populations");
  s.vec3("initial_velocity", {0.0, 0.0, 0.0}, -inf, inf, "dx/dt",
         "velocity everywhere at step 0 with initial_flow: uniform");
  return s;
}

namespace {

// Built when the library loads, so that constructing a fluid allocates only its arrays.
const Schema kSchema = LbmD3Q19::schema();

void validate(const LbmD3Q19Params& p) {
  // Ranges and types: the schema's, also for parameters a C++ driver fills in directly.
  for (const ParamSpec& spec : kSchema.specs())
    (void)validate_value(spec, value_of(p, spec.key), p.key_path);
  // What a range cannot say: the two wall flags and the wall velocity depend on each other.
  if (p.bottom_wall != p.top_wall)
    throw ConfigError(key(p, p.bottom_wall ? "top_wall" : "bottom_wall"), "false",
                      "equal to the other wall flag", "",
                      "a single flat wall is not supported: use both walls (channel) or none "
                      "(z periodic); model a substrate with solid cells and BoundaryLinks");
  if (p.top_wall_velocity != 0.0 && !p.top_wall)
    throw ConfigError(key(p, "top_wall_velocity"), fmt::format("{}", p.top_wall_velocity), "0",
                      "dx/dt", "the top wall is off");
  lbm::validate_initial_flow(p);
}

// Signed offset of the neighbour in direction q in the padded grid.
std::ptrdiff_t offset(int q, int px, int py) {
  return k::C[q][0] + std::ptrdiff_t(px) * (k::C[q][1] + std::ptrdiff_t(py) * k::C[q][2]);
}

// Directions that point into +z (pulled from the z = -1 ghost layer by cells at z = 0) etc.
constexpr int kPlusX[5] = {1, 4, 5, 6, 7};
constexpr int kMinusX[5] = {10, 13, 14, 15, 16};
constexpr int kPlusY[5] = {2, 4, 8, 9, 14};
constexpr int kMinusY[5] = {11, 13, 5, 17, 18};
constexpr int kPlusZ[5] = {3, 6, 8, 16, 18};
constexpr int kMinusZ[5] = {12, 7, 9, 15, 17};

struct RowArgs {
  const double* src;
  double* dst;
  double* rho;
  double* ux;
  double* uy;
  double* uz;
  const std::uint8_t* flags;
  const std::uint16_t* regions; // region label per cell (kAdd)
  const double* add;            // density added at rest per region (kAdd)
  std::size_t block;
  std::ptrdiff_t off[k::Q];
  int nx, ny, px, py;
  double rho0;
  k::Relax relax;
};

// 19 named source/destination stream pointers, generated by an X-macro (straight-line code with
// compile-time stream numbers; no pointer array for the vectoriser to see through).
#define CAPSIM_LBM_ALL_Q(X)                                                                        \
  X(0)                                                                                             \
  X(1) X(2) X(3) X(4) X(5) X(6) X(7) X(8) X(9) X(10) X(11) X(12) X(13) X(14) X(15) X(16) X(17) X(18)
#define CAPSIM_LBM_SRC(q) const double* const s##q = a.src + q * a.block + i0 - a.off[q];
#define CAPSIM_LBM_DST(q) double* const d##q = a.dst + q * a.block + i0;
#define CAPSIM_LBM_LOAD(q) f[q] = s##q[x];
#define CAPSIM_LBM_ADD(q) f[q] += k::W[q] * dr;
#define CAPSIM_LBM_STORE(q) d##q[x] = o[q];
#define CAPSIM_LBM_PREFETCH_SRC(q) k::prefetch_ahead<false>(s##q + x0, k::kPrefetchRead);
#define CAPSIM_LBM_PREFETCH_DST(q) k::prefetch_ahead<true>(d##q + x0, k::kPrefetchWrite);

// One row (fixed y, z) of the pull update. The fast path (no solid cell in the row) is a
// uniform stencil: 19 unit-stride loads from shifted source streams, one collision, 19
// unit-stride stores (and, with kFields, 4 field stores). The row is walked in chunks of 8
// cells (one cache line per stream); each chunk first prefetches the source lines 4 chunks
// ahead and the destination lines 2 chunks ahead (for ownership), which is what lets one core
// keep the 38 streams in flight: the hardware prefetchers alone gave about half the copy rate.
// The chunk loop has a constant trip count of 8 and is one AVX-512 iteration; the last chunk
// of a row overlaps the one before it when 8 does not divide nx.
// `GCC ivdep` tells the vectoriser that the streams do not alias (they are disjoint blocks).
// Not `omp simd`: it privatises the per-cell arrays f[], o[] into "simd arrays" that GCC 12
// then refuses to vectorise ("not suitable for scatter store"), whereas the plain
// auto-vectoriser scalarises them after inlining. Checked with -fopt-info-vec.
//
// kFields: also write rho, u of every cell (the fields cache). Without it the fields are left
// stale and refresh_fields() recomputes them on demand from the same source lattice.
//
// kAdd: the pending add_density increments, a.add[a.regions[cell]] at rest (w_q d added to each
// pulled population before the collision: mass + d, momentum unchanged).
template <bool kForce, bool kFields, bool kAdd>
void update_row(const RowArgs& a, int y, int z) {
  const std::size_t i0 =
      std::size_t(1) + std::size_t(a.px) * (std::size_t(y + 1) + std::size_t(a.py) * (z + 1));
  const std::size_t l0 = std::size_t(a.nx) * (std::size_t(y) + std::size_t(a.ny) * z);
  CAPSIM_LBM_ALL_Q(CAPSIM_LBM_SRC)
  CAPSIM_LBM_ALL_Q(CAPSIM_LBM_DST)
  double* const rho = a.rho + l0;
  double* const ux = a.ux + l0;
  double* const uy = a.uy + l0;
  double* const uz = a.uz + l0;
  const std::uint8_t* fl = a.flags + l0;
  const std::uint16_t* rg = kAdd ? a.regions + l0 : nullptr;
  const int n = a.nx;
  bool any_solid = false;
  for (int x = 0; x < n; ++x)
    any_solid |= fl[x] != cell_fluid;

  if (!any_solid) {
    // Chunks start at 0, 8, 16, ... and the last one at n - 8, overlapping the one before when
    // 8 does not divide n: its cells are computed twice from the same source, with the same
    // result, which is cheaper than a scalar or masked remainder (70 = 8 x 8 + 6 cells).
    const int last = n - 8;
    for (int x0 = 0; x0 <= last; x0 = x0 == last ? n : std::min(x0 + 8, last)) {
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_PREFETCH_SRC)
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_PREFETCH_DST)
      if constexpr (kFields) {
        k::prefetch_ahead<true>(rho + x0, k::kPrefetchWrite);
        k::prefetch_ahead<true>(ux + x0, k::kPrefetchWrite);
        k::prefetch_ahead<true>(uy + x0, k::kPrefetchWrite);
        k::prefetch_ahead<true>(uz + x0, k::kPrefetchWrite);
      }
      CAPSIM_IVDEP
      for (int x = x0; x < x0 + 8; ++x) {
        double f[k::Q], o[k::Q], r, u, v, w;
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_LOAD)
        if constexpr (kAdd) {
          const double dr = a.add[rg[x]];
          CAPSIM_LBM_ALL_Q(CAPSIM_LBM_ADD)
        }
        k::collide<kForce>(f, o, a.relax, r, u, v, w);
        if constexpr (kFields) {
          rho[x] = r;
          ux[x] = u;
          uy[x] = v;
          uz[x] = w;
        }
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_STORE)
      }
    }
    CAPSIM_IVDEP
    for (int x = last < 0 ? 0 : n; x < n; ++x) { // rows of fewer than 8 cells
      double f[k::Q], o[k::Q], r, u, v, w;
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_LOAD)
      if constexpr (kAdd) {
        const double dr = a.add[rg[x]];
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_ADD)
      }
      k::collide<kForce>(f, o, a.relax, r, u, v, w);
      if constexpr (kFields) {
        rho[x] = r;
        ux[x] = u;
        uy[x] = v;
        uz[x] = w;
      }
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_STORE)
    }
  } else {
    // Rows cut by a body: solid cells carry no fluid. They keep the rest equilibrium at rho0
    // (finite, harmless if pulled by mistake) and report rho0 and zero velocity.
    double rest[k::Q];
    k::equilibrium(a.rho0, 0.0, 0.0, 0.0, rest);
    for (int x = 0; x < n; ++x) {
      double f[k::Q], o[k::Q];
      if (fl[x] != cell_fluid) {
        for (int q = 0; q < k::Q; ++q)
          o[q] = rest[q];
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_STORE)
        if constexpr (kFields) {
          rho[x] = a.rho0;
          ux[x] = uy[x] = uz[x] = 0.0;
        }
        continue;
      }
      double r, u, v, w;
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_LOAD)
      if constexpr (kAdd) {
        const double dr = a.add[rg[x]];
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_ADD)
      }
      k::collide<kForce>(f, o, a.relax, r, u, v, w);
      if constexpr (kFields) {
        rho[x] = r;
        ux[x] = u;
        uy[x] = v;
        uz[x] = w;
      }
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_STORE)
    }
  }
  // Periodic x images of this row for the next step's pull, written while the row's first and
  // last lines are still in cache (a separate pass in the boundary phase touched two
  // otherwise cold lines per direction and row: about 4% of a 128^3 step). Only the 5
  // populations each ghost column gives away: +x directions to x = -1, -x directions to x = nx.
  d1[-1] = d1[n - 1];
  d4[-1] = d4[n - 1];
  d5[-1] = d5[n - 1];
  d6[-1] = d6[n - 1];
  d7[-1] = d7[n - 1];
  d10[n] = d10[0];
  d13[n] = d13[0];
  d14[n] = d14[0];
  d15[n] = d15[0];
  d16[n] = d16[0];
}

// One row of the deferred field refresh: the moments of the populations that update_row
// pulled, from the same source lattice (a.src), with the same arithmetic (k::moments), so the
// fields equal what update_row<kForce, true> would have written. Solid cells: rho0, zero u.
template <bool kForce>
void fields_row(const RowArgs& a, int y, int z) {
  const std::size_t i0 =
      std::size_t(1) + std::size_t(a.px) * (std::size_t(y + 1) + std::size_t(a.py) * (z + 1));
  const std::size_t l0 = std::size_t(a.nx) * (std::size_t(y) + std::size_t(a.ny) * z);
  CAPSIM_LBM_ALL_Q(CAPSIM_LBM_SRC)
  double* const rho = a.rho + l0;
  double* const ux = a.ux + l0;
  double* const uy = a.uy + l0;
  double* const uz = a.uz + l0;
  const std::uint8_t* fl = a.flags + l0;
  const int n = a.nx;
  bool any_solid = false;
  for (int x = 0; x < n; ++x)
    any_solid |= fl[x] != cell_fluid;
  if (!any_solid) {
    const int last = n - 8; // chunks as in update_row, the last one overlapping
    for (int x0 = 0; x0 <= last; x0 = x0 == last ? n : std::min(x0 + 8, last)) {
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_PREFETCH_SRC)
      CAPSIM_IVDEP
      for (int x = x0; x < x0 + 8; ++x) {
        double f[k::Q];
        CAPSIM_LBM_ALL_Q(CAPSIM_LBM_LOAD)
        k::moments<kForce>(f, a.relax, rho[x], ux[x], uy[x], uz[x]);
      }
    }
    CAPSIM_IVDEP
    for (int x = last < 0 ? 0 : n; x < n; ++x) { // rows of fewer than 8 cells
      double f[k::Q];
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_LOAD)
      k::moments<kForce>(f, a.relax, rho[x], ux[x], uy[x], uz[x]);
    }
  } else {
    for (int x = 0; x < n; ++x) {
      if (fl[x] != cell_fluid) {
        rho[x] = a.rho0;
        ux[x] = uy[x] = uz[x] = 0.0;
        continue;
      }
      double f[k::Q];
      CAPSIM_LBM_ALL_Q(CAPSIM_LBM_LOAD)
      k::moments<kForce>(f, a.relax, rho[x], ux[x], uy[x], uz[x]);
    }
  }
}
#undef CAPSIM_LBM_PREFETCH_DST
#undef CAPSIM_LBM_PREFETCH_SRC
#undef CAPSIM_LBM_STORE
#undef CAPSIM_LBM_ADD
#undef CAPSIM_LBM_LOAD
#undef CAPSIM_LBM_DST
#undef CAPSIM_LBM_SRC
#undef CAPSIM_LBM_ALL_Q

template <bool kForce, bool kFields, bool kAdd>
void update_all(const RowArgs& a, int nz, int threads) {
  const int ny = a.ny;
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads) if (threads > 1)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      update_row<kForce, kFields, kAdd>(a, y, z);
}

RowArgs make_row_args(const LbmD3Q19Params& p, int px, int py, std::size_t block, double* rho,
                      double* ux, double* uy, double* uz, const std::uint8_t* flags,
                      const double* src, double* dst) {
  RowArgs a{};
  a.src = src;
  a.dst = dst;
  a.rho = rho;
  a.ux = ux;
  a.uy = uy;
  a.uz = uz;
  a.flags = flags;
  a.block = block;
  for (int q = 0; q < k::Q; ++q)
    a.off[q] = offset(q, px, py);
  a.nx = p.nx;
  a.ny = p.ny;
  a.px = px;
  a.py = py;
  a.rho0 = p.rho0;
  const double omega = 1.0 / p.tau;
  const auto& F = p.body_force;
  a.relax = {omega, F[0], F[1], F[2], 1.0 - 0.5 * omega};
  return a;
}

bool forced(const LbmD3Q19Params& p) {
  const auto& F = p.body_force;
  return F[0] != 0.0 || F[1] != 0.0 || F[2] != 0.0;
}

template <bool kForce>
void fields_all(const RowArgs& a, int nz, int threads) {
  const int ny = a.ny;
#pragma omp parallel for collapse(2) schedule(static) num_threads(threads) if (threads > 1)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      fields_row<kForce>(a, y, z);
}

} // namespace

// ------------------------------------------------------------------------------------------
LbmD3Q19Params LbmD3Q19Params::from(const ParamSet& p, const std::string& key_path) {
  LbmD3Q19Params r;
  r.nx = static_cast<int>(p.integer("nx"));
  r.ny = static_cast<int>(p.integer("ny"));
  r.nz = static_cast<int>(p.integer("nz"));
  r.tau = p.real("tau");
  r.rho0 = p.real("rho0");
  r.top_wall_velocity = p.real("top_wall_velocity");
  r.top_wall_start_step = p.integer("top_wall_start_step");
  r.bottom_wall = p.boolean("bottom_wall");
  r.top_wall = p.boolean("top_wall");
  r.body_force = p.vec3("body_force");
  r.mach_warning = p.real("mach_warning");
  r.velocity_limit = p.real("velocity_limit");
  r.initial_flow = p.text("initial_flow");
  r.initial_velocity = p.vec3("initial_velocity");
  r.key_path = key_path;
  return r;
}

std::size_t LbmD3Q19::memory_estimate(const LbmD3Q19Params& p) {
  const std::size_t cells = std::size_t(p.nx) * std::size_t(p.ny) * std::size_t(p.nz);
  return 2 * std::size_t(Q) * padded_block(p.nx, p.ny, p.nz) * sizeof(double) // populations
         + 4 * cells * sizeof(double)                                         // rho, u
         + cells * sizeof(std::uint8_t)                                       // flags
         + cells * sizeof(std::uint16_t)                                      // regions
         + sizeof(double); // add_density increments (one region)
}

LbmD3Q19::LbmD3Q19(const LbmD3Q19Params& params)
    : params_((validate(params), params)), nx_(params.nx), ny_(params.ny), nz_(params.nz),
      px_(params.nx + 2), py_(params.ny + 2), block_(padded_block(params.nx, params.ny, params.nz)),
      z_periodic_(!params.bottom_wall && !params.top_wall) {
  const std::size_t cells = std::size_t(nx_) * std::size_t(ny_) * std::size_t(nz_);
  double rest[Q];
  k::equilibrium(params_.rho0, 0.0, 0.0, 0.0, rest);
  for (auto& f : f_) {
    f.resize(std::size_t(Q) * block_);
    for (int q = 0; q < Q; ++q)
      std::fill(f.begin() + std::ptrdiff_t(q * block_),
                f.begin() + std::ptrdiff_t((q + 1) * block_), rest[q]);
  }
  rho_.assign(cells, params_.rho0);
  ux_.assign(cells, 0.0);
  uy_.assign(cells, 0.0);
  uz_.assign(cells, 0.0);
  flags_.assign(cells, cell_fluid);
  regions_.assign(cells, 0);
  add_.assign(1, 0.0);
  if (params_.initial_flow != "rest") set_initial_flow();
}

std::span<const int> LbmD3Q19::direction(int q) const {
  CAPSIM_CHECK(q >= 0 && q < Q, fmt::format("direction index {} out of [0, 19)", q));
  return {k::C[q], 3};
}
double LbmD3Q19::weight(int q) const {
  CAPSIM_CHECK(q >= 0 && q < Q, fmt::format("direction index {} out of [0, 19)", q));
  return k::W[q];
}

double LbmD3Q19::top_wall_velocity(std::int64_t step) const {
  return (params_.top_wall && step >= params_.top_wall_start_step) ? params_.top_wall_velocity
                                                                   : 0.0;
}

// ------------------------------------------------------------------------------------------
// Boundary phase.
void LbmD3Q19::fill_periodic_halo(double* f, int threads) const {
  const std::size_t B = block_;
  const int nx = nx_, ny = ny_, nz = nz_;
  // The x images of the interior rows are already there: collide_stream writes them with each
  // row (update_row), and reinitialise() keeps them. Here: y images of whole padded rows (so
  // the x-ghost corners come along), then z images of whole padded planes when z is periodic.
#pragma omp parallel for schedule(static)                                                          \
    num_threads(threads) if (threads > 1 && nx * ny * nz > 32768)
  for (int z = 0; z < nz; ++z) {
    const std::size_t row = std::size_t(px_);
    for (int q : kPlusY)
      std::memcpy(f + q * B + pad_index(-1, -1, z), f + q * B + pad_index(-1, ny - 1, z),
                  row * sizeof(double));
    for (int q : kMinusY)
      std::memcpy(f + q * B + pad_index(-1, ny, z), f + q * B + pad_index(-1, 0, z),
                  row * sizeof(double));
  }
  if (z_periodic_) {
    const std::size_t plane = std::size_t(px_) * std::size_t(py_);
    for (int q : kPlusZ)
      std::memcpy(f + q * B + pad_index(-1, -1, -1), f + q * B + pad_index(-1, -1, nz - 1),
                  plane * sizeof(double));
    for (int q : kMinusZ)
      std::memcpy(f + q * B + pad_index(-1, -1, nz), f + q * B + pad_index(-1, -1, 0),
                  plane * sizeof(double));
  }
}

void LbmD3Q19::apply_flat_wall(double* f, bool top, double uwx) {
  const std::size_t B = block_;
  const int z = top ? nz_ - 1 : 0;
  const int* dirs = top ? kPlusZ : kMinusZ;
  const double rho0 = params_.rho0;
  double off[5], bounce[5];
  std::ptrdiff_t shift[5];
  int opp[5];
  for (int j = 0; j < 5; ++j) {
    const int q = dirs[j];
    opp[j] = k::opposite(q);
    shift[j] = offset(q, px_, py_);
    off[j] = 2.0 * k::W[q] * rho0 * (k::C[q][0] * uwx) / cs2;
    bounce[j] = 0.0;
  }
  Vec3 p{0.0, 0.0, 0.0};
  for (int y = 0; y < ny_; ++y) {
    const std::uint8_t* fl = flags_.data() + std::size_t(nx_) * (y + std::size_t(ny_) * z);
    const std::size_t i0 = pad_index(0, y, z);
    for (int x = 0; x < nx_; ++x) {
      if (fl[x] != cell_fluid) continue;
      const std::size_t i = i0 + std::size_t(x);
      for (int j = 0; j < 5; ++j) {
        const int q = dirs[j];
        const double fq = f[q * B + i];
        const double fb = fq - off[j];
        f[opp[j] * B + std::size_t(std::ptrdiff_t(i) + shift[j])] = fb;
        bounce[j] += fq + fb;
      }
    }
  }
  for (int j = 0; j < 5; ++j)
    for (int c = 0; c < 3; ++c)
      p[std::size_t(c)] += bounce[j] * k::C[dirs[j]][c];
  wall_p_[top ? 1 : 0] = p;
}

void LbmD3Q19::apply_boundaries(const StepInfo& step, BoundaryLinks* links) {
  const int threads = std::max(1, step.threads);
  double* f = f_[cur_].data();
  fill_periodic_halo(f, threads);
  wall_p_ = {};
  if (params_.bottom_wall) apply_flat_wall(f, false, 0.0);
  if (params_.top_wall) apply_flat_wall(f, true, top_wall_velocity(step.step));
  if (!links || links->size() == 0) return;

  BoundaryLinks& L = *links;
  const std::size_t n = L.size();
  CAPSIM_CHECK(L.q.size() == n && L.ux.size() == n && L.uy.size() == n && L.uz.size() == n &&
                   L.px.size() == n && L.py.size() == n && L.pz.size() == n,
               "BoundaryLinks arrays differ in length (use BoundaryLinks::resize)");
  const std::int64_t ncell = std::int64_t(nx_) * ny_ * nz_;
  const std::size_t B = block_;
  const double rho0 = params_.rho0;
  const std::int64_t nxy = std::int64_t(nx_) * ny_;
  std::int64_t bad = -1;
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1 && n > 4096)        \
    reduction(max                                                                                  \
              : bad)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t c = L.cell[i];
    const int q = L.q[i];
    if (c < 0 || c >= ncell || q < 1 || q >= Q) {
      bad = std::max(bad, std::int64_t(i));
      continue;
    }
    const int z = int(c / nxy), y = int((c % nxy) / nx_), x = int(c % nx_);
    const std::size_t pi = pad_index(x, y, z);
    const double cu = k::C[q][0] * L.ux[i] + k::C[q][1] * L.uy[i] + k::C[q][2] * L.uz[i];
    const double fq = f[q * B + pi];
    const double fb = fq - 2.0 * k::W[q] * rho0 * cu / cs2;
    f[k::opposite(q) * B + std::size_t(std::ptrdiff_t(pi) + offset(q, px_, py_))] = fb;
    const double m = fq + fb;
    L.px[i] = m * k::C[q][0];
    L.py[i] = m * k::C[q][1];
    L.pz[i] = m * k::C[q][2];
  }
  if (bad >= 0)
    throw Error(fmt::format("lbm_d3q19: boundary link {} has cell {} / direction {} outside the "
                            "grid ({} cells) or the directions 1..18",
                            bad, L.cell[std::size_t(bad)], int(L.q[std::size_t(bad)]), ncell));
}

// ------------------------------------------------------------------------------------------
// Update phase.
void LbmD3Q19::collide_stream(const StepInfo& step) {
  const int threads = std::max(1, step.threads);
  RowArgs a = make_row_args(params_, px_, py_, block_, rho_.data(), ux_.data(), uy_.data(),
                            uz_.data(), flags_.data(), f_[cur_].data(), f_[1 - cur_].data());
  // Pending add_density increments are applied in this update (no pass of their own); the
  // update then also writes the fields (the deferred refresh knows nothing of the increments).
  const bool add = add_pending_;
  a.regions = regions_.data();
  a.add = add_.data();
  // Fields read since the last update (a consumer that reads every step, e.g. the coupling):
  // write them in the update, which costs 4 stores per cell instead of a 19-load pass later.
  // Otherwise leave them stale; refresh_fields() recomputes them when someone asks.
  const bool write_fields = fields_wanted_ || add;
  const bool force = forced(params_);
  if (add) {
    if (force)
      update_all<true, true, true>(a, nz_, threads);
    else
      update_all<false, true, true>(a, nz_, threads);
    std::fill(add_.begin(), add_.end(), 0.0);
    add_pending_ = false;
  } else if (write_fields) {
    if (force)
      update_all<true, true, false>(a, nz_, threads);
    else
      update_all<false, true, false>(a, nz_, threads);
  } else {
    if (force)
      update_all<true, false, false>(a, nz_, threads);
    else
      update_all<false, false, false>(a, nz_, threads);
  }
  fields_wanted_ = false;
  fields_stale_ = !write_fields;
  refresh_threads_ = threads;
  cur_ = 1 - cur_;
}

void LbmD3Q19::refresh_fields() const {
  fields_wanted_ = true;
  if (!fields_stale_) return;
  // f_[1 - cur_] is the source lattice of the last update: nothing writes it until the next
  // collide_stream (the boundary phase and reinitialise write f_[cur_]).
  const RowArgs a = make_row_args(params_, px_, py_, block_, rho_.data(), ux_.data(), uy_.data(),
                                  uz_.data(), flags_.data(), f_[1 - cur_].data(), nullptr);
  if (forced(params_))
    fields_all<true>(a, nz_, refresh_threads_);
  else
    fields_all<false>(a, nz_, refresh_threads_);
  fields_stale_ = false;
}

std::span<std::uint8_t> LbmD3Q19::cell_flags() {
  // The refresh needs the flags of the last update: bring the fields up to date before the
  // caller changes any.
  refresh_fields();
  return flags_;
}

// ------------------------------------------------------------------------------------------
// Checkpoint. Both lattices are saved whole (ghost layer included): f_[cur_] is the next
// update's source, f_[1 - cur_] the source of the last one, from which stale fields are
// recomputed. Fields that are up to date are saved as they are, because reinitialise() sets
// the fields of re-initialised cells directly (they are then not a function of f_ alone).
void LbmD3Q19::save_state(StateWriter& out) const {
  out.put_value<std::int32_t>("extent", nx_);
  out.put_value<std::int32_t>("extent_y", ny_);
  out.put_value<std::int32_t>("extent_z", nz_);
  out.put_value<std::int32_t>("current", cur_);
  out.put("f0", f_[0]);
  out.put("f1", f_[1]);
  out.put("flags", flags_);
  const double wp[6] = {wall_p_[0][0], wall_p_[0][1], wall_p_[0][2],
                        wall_p_[1][0], wall_p_[1][1], wall_p_[1][2]};
  out.put("wall_momentum", std::span<const double>(wp));
  out.put("regions", std::vector<std::uint32_t>(regions_.begin(), regions_.end()));
  out.put("density_pending", add_);
  out.put_bool("fields_stale", fields_stale_);
  out.put_bool("fields_wanted", fields_wanted_);
  if (!fields_stale_) {
    out.put("rho", rho_);
    out.put("ux", ux_);
    out.put("uy", uy_);
    out.put("uz", uz_);
  }
}

void LbmD3Q19::load_state(StateReader& in) {
  const int x = in.get_value<std::int32_t>("extent");
  const int y = in.get_value<std::int32_t>("extent_y");
  const int z = in.get_value<std::int32_t>("extent_z");
  if (x != nx_ || y != ny_ || z != nz_)
    in.fail(fmt::format("lbm_d3q19 grid {}x{}x{} in the checkpoint, {}x{}x{} in the scene", x, y, z,
                        nx_, ny_, nz_));
  const int cur = in.get_value<std::int32_t>("current");
  if (cur != 0 && cur != 1) in.fail(fmt::format("lbm_d3q19 lattice index {} (0 or 1)", cur));
  in.get("f0", f_[0]);
  in.get("f1", f_[1]);
  in.get("flags", flags_);
  for (std::size_t i = 0; i < flags_.size(); ++i)
    if (flags_[i] > cell_solid)
      in.fail(fmt::format("lbm_d3q19 cell flag {} at cell {}", flags_[i], i));
  double wp[6];
  in.get("wall_momentum", std::span<double>(wp));
  wall_p_[0] = {wp[0], wp[1], wp[2]};
  wall_p_[1] = {wp[3], wp[4], wp[5]};
  {
    std::vector<std::uint32_t> r(regions_.size());
    in.get("regions", r);
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (r[i] > 65535) in.fail(fmt::format("lbm_d3q19 region label {} at cell {}", r[i], i));
      regions_[i] = std::uint16_t(r[i]);
    }
  }
  in.get_resize("density_pending", add_, std::size_t(65536));
  add_pending_ = std::any_of(add_.begin(), add_.end(), [](double d) { return d != 0.0; });
  for (const std::uint16_t r : regions_)
    if (add_pending_ && r >= add_.size())
      in.fail(fmt::format("lbm_d3q19 region label {} without a pending density entry", r));
  const bool stale = in.get_bool("fields_stale");
  fields_wanted_ = in.get_bool("fields_wanted");
  if (!stale) {
    in.get("rho", rho_);
    in.get("ux", ux_);
    in.get("uy", uy_);
    in.get("uz", uz_);
  }
  cur_ = cur;
  fields_stale_ = stale;
}

// ------------------------------------------------------------------------------------------
FluidFields LbmD3Q19::fields() const {
  refresh_fields();
  return {rho_, ux_, uy_, uz_, flags_};
}

void LbmD3Q19::reinitialise(std::span<const std::int64_t> cells, std::span<const double> rho,
                            std::span<const double> ux, std::span<const double> uy,
                            std::span<const double> uz) {
  const std::size_t n = cells.size();
  if (rho.size() != n || ux.size() != n || uy.size() != n || uz.size() != n)
    throw Error(fmt::format("lbm_d3q19::reinitialise: {} cells but {} rho, {}/{}/{} velocity "
                            "values",
                            n, rho.size(), ux.size(), uy.size(), uz.size()));
  const std::int64_t ncell = std::int64_t(nx_) * ny_ * nz_;
  const std::int64_t nxy = std::int64_t(nx_) * ny_;
  refresh_fields(); // the other cells keep the fields of the last update
  double* f = f_[cur_].data();
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t c = cells[i];
    if (c < 0 || c >= ncell)
      throw Error(fmt::format("lbm_d3q19::reinitialise: cell {} outside [0, {})", c, ncell));
    const int z = int(c / nxy), y = int((c % nxy) / nx_), x = int(c % nx_);
    double e[Q];
    k::equilibrium(rho[i], ux[i], uy[i], uz[i], e);
    const std::size_t pi = pad_index(x, y, z);
    for (int q = 0; q < Q; ++q)
      f[q * block_ + pi] = e[q];
    // Keep the periodic x images that collide_stream wrote for this row.
    if (x == nx_ - 1)
      for (int q : kPlusX)
        f[q * block_ + pad_index(-1, y, z)] = e[q];
    if (x == 0)
      for (int q : kMinusX)
        f[q * block_ + pad_index(nx_, y, z)] = e[q];
    rho_[std::size_t(c)] = rho[i];
    ux_[std::size_t(c)] = ux[i];
    uy_[std::size_t(c)] = uy[i];
    uz_[std::size_t(c)] = uz[i];
  }
}

std::span<std::uint16_t> LbmD3Q19::cell_regions() {
  if (add_pending_)
    throw Error("lbm_d3q19: cell_regions() changed while add_density increments are pending "
                "(they are applied by the next collide_stream, per region label)");
  return regions_;
}

void LbmD3Q19::add_density(std::span<const double> drho) {
  if (drho.size() > add_.size()) add_.resize(drho.size(), 0.0);
  for (std::size_t r = 0; r < drho.size(); ++r) {
    add_[r] += drho[r];
    add_pending_ |= drho[r] != 0.0;
  }
  if (add_pending_)
    for (const std::uint16_t r : regions_)
      CAPSIM_CHECK(r < add_.size(), fmt::format("lbm_d3q19: region label {} has no add_density "
                                                "entry ({} given)",
                                                r, drho.size()));
}

std::int64_t LbmD3Q19::find_non_finite() const {
  refresh_fields();
  const double* f = f_[cur_].data();
  const std::int64_t none = std::numeric_limits<std::int64_t>::max();
  std::int64_t first = none;
  const int nz = nz_;
  const double vmax2 = params_.velocity_limit * params_.velocity_limit;
#pragma omp parallel for schedule(static)                                                          \
    reduction(min                                                                                  \
              : first) if (std::int64_t(nx_) * ny_ * nz_ > 65536)
  for (int z = 0; z < nz; ++z) {
    bool found = false;
    for (int y = 0; y < ny_ && !found; ++y) {
      const std::size_t l0 = std::size_t(nx_) * (y + std::size_t(ny_) * z);
      const std::size_t i0 = pad_index(0, y, z);
      for (int x = 0; x < nx_ && !found; ++x) {
        if (flags_[l0 + x] != cell_fluid) continue;
        const double u2 =
            ux_[l0 + x] * ux_[l0 + x] + uy_[l0 + x] * uy_[l0 + x] + uz_[l0 + x] * uz_[l0 + x];
        // Non-finite, non-positive density, or a velocity the lattice cannot carry: the state
        // is garbage even where every number is still finite (e.g. a runaway uniform flow).
        bool ok =
            std::isfinite(rho_[l0 + x]) && rho_[l0 + x] > 0 && std::isfinite(u2) && u2 <= vmax2;
        for (int q = 0; q < Q; ++q)
          ok = ok && std::isfinite(f[q * block_ + i0 + x]);
        if (!ok) {
          first = std::min(first, std::int64_t(l0 + x));
          found = true;
        }
      }
    }
  }
  return first == none ? -1 : first;
}

void LbmD3Q19::check_finite(std::int64_t step) const {
  const std::int64_t c = find_non_finite();
  if (c < 0) return;
  const std::int64_t nxy = std::int64_t(nx_) * ny_;
  const int z = int(c / nxy), y = int((c % nxy) / nx_), x = int(c % nx_);
  double value = rho_[std::size_t(c)];
  for (int q = 0; q < Q && std::isfinite(value); ++q)
    value = population(q, x, y, z);
  throw NumericalInstability(
      step, "check", "lbm_d3q19", fmt::format("cell ({}, {}, {})", x, y, z), value,
      "non-finite population, density <= 0, or |u| above fluid.velocity_limit; "
      "lower the forcing or the wall velocity (Ma), or raise tau");
}

double LbmD3Q19::population(int q, int x, int y, int z) const {
  CAPSIM_CHECK(q >= 0 && q < Q && x >= -1 && x <= nx_ && y >= -1 && y <= ny_ && z >= -1 && z <= nz_,
               "population index out of range");
  return f_[cur_][q * block_ + pad_index(x, y, z)];
}

void LbmD3Q19::totals(double& mass, double& px, double& py, double& pz) const {
  const double* f = f_[cur_].data();
  double m = 0, jx = 0, jy = 0, jz = 0;
  for (int z = 0; z < nz_; ++z)
    for (int y = 0; y < ny_; ++y) {
      const std::size_t l0 = std::size_t(nx_) * (y + std::size_t(ny_) * z);
      const std::size_t i0 = pad_index(0, y, z);
      for (int x = 0; x < nx_; ++x) {
        if (flags_[l0 + x] != cell_fluid) continue;
        const double dr = add_pending_ ? add_[regions_[l0 + x]] : 0.0;
        for (int q = 0; q < Q; ++q) {
          const double v = f[q * block_ + i0 + x] + k::W[q] * dr;
          m += v;
          jx += k::C[q][0] * v;
          jy += k::C[q][1] * v;
          jz += k::C[q][2] * v;
        }
      }
    }
  mass = m;
  px = jx;
  py = jy;
  pz = jz;
}

void LbmD3Q19::observe(Observables& out) const {
  refresh_fields();
  double sum_ux = 0, umax = 0, mass = 0;
  std::size_t nfluid = 0;
  for (std::size_t l = 0; l < flags_.size(); ++l) {
    if (flags_[l] != cell_fluid) continue;
    ++nfluid;
    sum_ux += ux_[l];
    mass += rho_[l];
    umax = std::max(umax, std::sqrt(ux_[l] * ux_[l] + uy_[l] * uy_[l] + uz_[l] * uz_[l]));
  }
  out.add("ux_mean", "dx/dt", nfluid ? sum_ux / double(nfluid) : 0.0);
  out.add("u_max", "dx/dt", umax);
  out.add("mass", "m", mass);
  out.add("fluid_cells", "1", double(nfluid));
  out.add("top_wall_fx", "m*dx/dt^2", params_.top_wall ? -wall_p_[1][0] : 0.0);
  out.add("bottom_wall_fx", "m*dx/dt^2", params_.bottom_wall ? -wall_p_[0][0] : 0.0);
}

void LbmD3Q19::report(GroupReport& g, const Units& units) const {
  groups(params_, g, units);
}

void LbmD3Q19::groups(const LbmD3Q19Params& p, GroupReport& g, const Units& units) {
  const double tau = p.tau, nu = (p.tau - 0.5) / 3.0;
  const int nz = p.nz;
  const double cs = std::sqrt(cs2);
  if (tau < 0.51)
    g.warn("tau", tau, "BGK relaxation time",
           "tau < 0.51: viscosity nearly zero, BGK is close to its stability limit and the "
           "halfway-wall slip grows; raise tau or refine the grid");
  else
    g.ok("tau", tau, "BGK relaxation time");
  g.ok("nu", nu,
       fmt::format("lattice kinematic viscosity (tau - 1/2)/3 [dx^2/dt] = {:.4g} m^2/s",
                   nu * units.dx() * units.dx() / units.dt()));
  if (std::abs(units.tau() - tau) > 1e-12)
    g.warn("tau(units)", units.tau(), "tau the unit system derives dt from",
           fmt::format("units use tau = {} but the fluid runs tau = {}: physical times and "
                       "velocities would be wrong",
                       units.tau(), tau));
  // Velocity scale: the moving wall, or a plane Poiseuille estimate g H^2/(8 nu) for the
  // body force (an upper bound for a channel; for a z-periodic box only bodies limit it).
  const double H = double(nz);
  const auto& F = p.body_force;
  const double fmag = std::sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
  const double u_force = fmag / p.rho0 * H * H / (8.0 * nu);
  const auto& u0 = p.initial_velocity;
  const double u_init = std::sqrt(u0[0] * u0[0] + u0[1] * u0[1] + u0[2] * u0[2]);
  const double U = std::max({std::abs(p.top_wall_velocity), u_force, u_init});
  const double ma = U / cs;
  const std::string how = fmt::format(
      "max(|V_w| = {:.3g}, |F|/rho0 H^2/(8 nu) = {:.3g}, |initial_velocity| = {:.3g}) / c_s, "
      "H = nz = {}",
      std::abs(p.top_wall_velocity), u_force, u_init, nz);
  if (ma > p.mach_warning)
    g.warn("Ma", ma, "Mach number " + how,
           fmt::format("Ma > {}: compressibility errors grow as Ma^2 and BGK may go unstable; "
                       "lower the velocity (raise tau and rescale time instead)",
                       p.mach_warning));
  else
    g.ok("Ma", ma, "Mach number " + how);
  g.ok("Re", U * H / nu, "channel Reynolds number U H / nu with H = nz (walls at -1/2, nz-1/2)");
}

std::size_t LbmD3Q19::memory_bytes() const {
  std::size_t b = 0;
  for (const auto& f : f_)
    b += f.capacity() * sizeof(double);
  b += (rho_.capacity() + ux_.capacity() + uy_.capacity() + uz_.capacity()) * sizeof(double);
  b += flags_.capacity() * sizeof(std::uint8_t);
  b += regions_.capacity() * sizeof(std::uint16_t) + add_.capacity() * sizeof(double);
  return b;
}

// ------------------------------------------------------------------------------------------
namespace modules {
void register_lbm_d3q19(Registry& registry) {
  ModuleInfo<Fluid> info;
  info.name = "lbm_d3q19";
  info.summary = "D3Q19 BGK lattice-Boltzmann fluid, halfway bounce-back walls, Guo forcing";
  info.schema = LbmD3Q19::schema();
  info.schema.time_scaling("top_wall_velocity", 1)
      .time_scaling("top_wall_start_step", -1)
      .time_scaling("body_force", 1)
      .time_scaling("initial_velocity", 1);
  info.properties = [](const ParamSet& p) {
    return Properties{{"wall_bottom_z", -0.5},
                      {"wall_top_z", double(p.integer("nz")) - 0.5},
                      {"wall_velocity", p.real("top_wall_velocity")},
                      {"wall_start_step", double(p.integer("top_wall_start_step"))},
                      {"viscosity", (p.real("tau") - 0.5) / 3.0},
                      {"density", p.real("rho0")}};
  };
  info.roles = {{"wall_velocity", "top_wall_velocity"}};
  info.create = [](const ParamSet& p, const BuildContext& ctx) -> std::unique_ptr<Fluid> {
    return std::make_unique<LbmD3Q19>(
        LbmD3Q19Params::from(p, ctx.key_path.empty() ? std::string("fluid") : ctx.key_path));
  };
  info.memory_estimate = [](const ParamSet& p) {
    return LbmD3Q19::memory_estimate(LbmD3Q19Params::from(p));
  };
  info.sizes = [](const ParamSet& p) {
    const LbmD3Q19Params q = LbmD3Q19Params::from(p);
    ModuleSizes z;
    z.lattice = {std::size_t(q.nx), std::size_t(q.ny), std::size_t(q.nz)};
    return z;
  };
  info.groups = [](const ParamSet& p, const Units& units, GroupReport& g) {
    // `capsim check` builds no fluid: the cross-checks of the constructor run here too.
    const LbmD3Q19Params params =
        LbmD3Q19Params::from(p, p.path().empty() ? std::string("fluid") : p.path());
    validate(params);
    LbmD3Q19::groups(params, g, units);
  };
  info.doc =
      "D3Q19 lattice-Boltzmann BGK fluid (Qian et al. 1992), lattice units dx = dt = 1.\n"
      "  f_q(x + c_q, t + 1) = f_q + (feq_q - f_q)/tau + S_q,  nu = (tau - 1/2)/3\n"
      "  feq_q = w_q rho [1 + 3 c.u + 9/2 (c.u)^2 - 3/2 u^2],  rho u = sum c f + F/2\n"
      "  S_q = (1 - 1/(2 tau)) w_q [3 (c - u) + 9 (c.u) c] . F   (Guo et al., PRE 65, 046308)\n"
      "Periodic in x, y; halfway bounce-back walls at z = -1/2 (rest) and z = nz - 1/2 "
      "(x-velocity top_wall_velocity from step top_wall_start_step); both walls off: z "
      "periodic. Bodies: moving bounce-back on BoundaryLinks, f_qbar = f*_q - 6 w_q rho0 c_q.u_w "
      "(Ladd, JFM 271, 285, 1994). Pull scheme, two lattices, SoA, OpenMP over rows.\n"
      "Paper (sec. 2.3): nx 70, ny 40, nz 46, tau 1, V_w 1e-4 from step 150000.";
  registry.add_fluid(std::move(info));
  registry.add_benchmark({"lbm",
                          "D3Q19 update rate (MLUPS) vs. a copy kernel of the same data volume",
                          [](const Registry&, const std::vector<std::string>& args,
                             std::ostream& out) { return lbm::run_benchmark(args, out); }});
}
} // namespace modules

} // namespace capsim
