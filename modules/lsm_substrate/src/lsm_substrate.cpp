// lsm_substrate: the structured cubic lattice-spring solid (stencil kernel, integration,
// registration).
#include <capsim/body/lsm_substrate.hpp>

#include <capsim/core/error.hpp>
#include <capsim/core/registry.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace capsim::body {

// ---------------------------------------------------------------------------------------------
// Parameters

Schema lsm_substrate_schema() {
  Schema s;
  s.integer("nx", 72, 2, 1 << 20, "nodes", "lattice nodes along x (paper 72)");
  s.integer("ny", 42, 2, 1 << 20, "nodes", "lattice nodes along y (paper 42)");
  s.integer("nz", 9, 2, 1 << 20, "nodes", "lattice nodes along z (paper 9)");
  s.real("spacing", 1.0, 0.0, 1e6, "dx", "lattice spacing a (paper: a = dx)", true);
  s.vec3("origin", {-0.5, -0.5, -0.5}, -1e9, 1e9, "dx",
         "position of node (0,0,0); the paper shifts the lattice by a/2 from the fluid nodes");
  s.real("k", 5.0e-6, 0.0, 1e6, "m*dt^-2", "spring constant k_sub (paper 2e-6 .. 5e-6)", true);
  s.choice("springs", "per_cell", {"per_cell", "paper"},
           "surface spring convention: per_cell (edges k/4 and diagonals k/2 per cube cell: "
           "isotropic up to the surface) or paper (edges k, diagonals k/2 per cell)");
  s.real("mass", 1.0, 0.0, 1e12, "m", "node mass M (paper 1)", true);
  s.choice("integrator", "rk4", {"rk4", "verlet"},
           "time integrator: rk4 (paper, 4th order) or verlet (velocity Verlet, 2nd order)");
  s.integer("substeps", 1, 1, 100000, "1", "integrator sub-steps per fluid step");
  s.real("damping", 0.0, 0.0, 1e6, "m/dt", "velocity damping gamma: force -gamma*v (0: none)");
  s.choice("adhesive", "top", {"top", "all"},
           "nodes adhesion acts on: top (the exposed layer, default) or all");
  s.boolean("fix_bottom", true, "hold the bottom (z index 0) layer in place (paper: fixed)");
  return s;
}

SubstrateParams lsm_substrate_params(const ParamSet& p, const std::string& path) {
  SubstrateParams r;
  r.nx = static_cast<int>(p.integer("nx"));
  r.ny = static_cast<int>(p.integer("ny"));
  r.nz = static_cast<int>(p.integer("nz"));
  r.spacing = p.real("spacing");
  r.origin = p.vec3("origin");
  r.k = p.real("k");
  r.springs = p.text("springs") == "paper" ? SpringCounting::Paper : SpringCounting::PerCell;
  r.integrator.mass = p.real("mass");
  r.integrator.method = solid::parse_method(p.text("integrator"));
  r.integrator.substeps = static_cast<int>(p.integer("substeps"));
  r.integrator.damping = p.real("damping");
  r.adhesive_all = p.text("adhesive") == "all";
  r.fix_bottom = p.boolean("fix_bottom");
  const double nodes = double(r.nx) * double(r.ny) * double(r.nz);
  if (nodes > 2.0e9)
    throw ConfigError(path.empty() ? "nx" : path + ".nx", fmt::format("{}", r.nx),
                      "nx*ny*nz < 2^31", "",
                      fmt::format("{} nodes do not fit 32-bit indices", nodes));
  return r;
}

std::size_t lsm_substrate_memory_estimate(const SubstrateParams& p) {
  const std::size_t n = std::size_t(p.nx) * std::size_t(p.ny) * std::size_t(p.nz);
  const std::size_t top = std::size_t(p.nx) * std::size_t(p.ny);
  const std::size_t quads = std::size_t(p.nx - 1) * std::size_t(p.ny - 1);
  return n * (9 * sizeof(double) + 1) + n * 15 * sizeof(double) +
         (p.adhesive_all ? n : top) * sizeof(std::int32_t) + quads * 4 * sizeof(std::int32_t) +
         (2 * std::size_t(p.nx) + std::size_t(p.ny) + std::size_t(p.nz)) * sizeof(double);
}

// ---------------------------------------------------------------------------------------------
// The body

LsmSubstrate::LsmSubstrate(std::string name, const SubstrateParams& p, std::string key_path)
    : SpringBody(std::move(name)), p_(p), key_path_(std::move(key_path)) {
  CAPSIM_CHECK(p_.nx >= 2 && p_.ny >= 2 && p_.nz >= 2, "substrate needs at least 2 nodes per axis");
  auto counts = [](int n) {
    std::vector<double> c(static_cast<std::size_t>(n));
    for (int m = 0; m < n; ++m)
      c[std::size_t(m)] = double((m > 0) + (m < n - 1));
    return c;
  };
  cx_ = counts(p_.nx);
  cy_ = counts(p_.ny);
  cz_ = counts(p_.nz);
  ones_.assign(std::size_t(p_.nx), 1.0);
  nodes_.resize(std::size_t(p_.nx) * std::size_t(p_.ny) * std::size_t(p_.nz));
  for (int k = 0; k < p_.nz; ++k)
    for (int j = 0; j < p_.ny; ++j)
      for (int i = 0; i < p_.nx; ++i) {
        const std::size_t n = index(i, j, k);
        nodes_.x[n] = p_.origin[0] + p_.spacing * i;
        nodes_.y[n] = p_.origin[1] + p_.spacing * j;
        nodes_.z[n] = p_.origin[2] + p_.spacing * k;
        nodes_.fixed[n] = (p_.fix_bottom && k == 0) ? 1 : 0;
      }
  Surface top{"top", 4, {}};
  top.faces.reserve(std::size_t(p_.nx - 1) * std::size_t(p_.ny - 1) * 4);
  const int kt = p_.nz - 1;
  for (int j = 0; j + 1 < p_.ny; ++j)
    for (int i = 0; i + 1 < p_.nx; ++i)
      top.faces.insert(top.faces.end(),
                       {std::int32_t(index(i, j, kt)), std::int32_t(index(i + 1, j, kt)),
                        std::int32_t(index(i + 1, j + 1, kt)), std::int32_t(index(i, j + 1, kt))});
  surfaces_ = {std::move(top)};
  if (p_.adhesive_all) {
    adhesive_.resize(nodes_.size());
    for (std::size_t n = 0; n < nodes_.size(); ++n)
      adhesive_[n] = std::int32_t(n);
  } else {
    for (int j = 0; j < p_.ny; ++j)
      for (int i = 0; i < p_.nx; ++i)
        adhesive_.push_back(std::int32_t(index(i, j, kt)));
  }
  prepare_integrator(gershgorin());
}

void LsmSubstrate::set_integrator(const solid::Settings& s) {
  change_integrator(p_.integrator, s, gershgorin());
}

double LsmSubstrate::bond_stiffness(int i, int j, int k, int d) const {
  const StencilDirection& s = kStencil[std::size_t(d)];
  const int i2 = i + s.dx, j2 = j + s.dy, k2 = k + s.dz;
  if (i < 0 || j < 0 || k < 0 || i >= p_.nx || j >= p_.ny || k >= p_.nz) return 0.0;
  if (i2 < 0 || j2 < 0 || k2 < 0 || i2 >= p_.nx || j2 >= p_.ny || k2 >= p_.nz) return 0.0;
  const double cx = cx_[std::size_t(i)], cy = cy_[std::size_t(j)], cz = cz_[std::size_t(k)];
  if (s.edge) {
    if (p_.springs == SpringCounting::Paper) return p_.k;
    // Cells sharing the edge: the product of the counts along the two perpendicular axes.
    const double cells = s.dx ? cy * cz : s.dy ? cx * cz : cx * cy;
    return 0.25 * p_.k * cells;
  }
  // Face diagonal: cells sharing the face, counted along the axis normal to the face.
  const double cells = s.dz == 0 ? cz : s.dy == 0 ? cy : cx;
  return 0.5 * p_.k * cells;
}

std::size_t LsmSubstrate::bond_count() const {
  std::size_t c = 0;
  for (int k = 0; k < p_.nz; ++k)
    for (int j = 0; j < p_.ny; ++j)
      for (int i = 0; i < p_.nx; ++i)
        for (int d = 0; d < 9; ++d)
          c += bond_stiffness(i, j, k, d) > 0 ? 1 : 0;
  return c;
}

double LsmSubstrate::gershgorin() const {
  std::vector<double> s(nodes_.size(), 0.0);
  for (int k = 0; k < p_.nz; ++k)
    for (int j = 0; j < p_.ny; ++j)
      for (int i = 0; i < p_.nx; ++i)
        for (int d = 0; d < 9; ++d) {
          const double kb = bond_stiffness(i, j, k, d);
          if (kb == 0) continue;
          const auto& st = kStencil[std::size_t(d)];
          s[index(i, j, k)] += 2 * kb;
          s[index(i + st.dx, j + st.dy, k + st.dz)] += 2 * kb;
        }
  return *std::max_element(s.begin(), s.end());
}

// All bonds that start in plane k (they end in plane k or k + 1). Each (row, direction) pair is
// one contiguous run along x with one rest length, one row stiffness and a per-node multiplier
// (the x cell count, for bonds that do not extend along x); bond forces go to a small stack
// buffer first so that the +/- scatter of the (1,0,0) direction, whose ends overlap, stays a
// pair of dependence-free, vectorisable loops.
void LsmSubstrate::forces_plane(int k, const double* x, const double* y, const double* z,
                                double* fx, double* fy, double* fz) const {
  const int nx = p_.nx, ny = p_.ny, nz = p_.nz;
  const double a = p_.spacing, diag = std::sqrt(2.0) * a;
  const bool paper = p_.springs == SpringCounting::Paper;
  constexpr int kChunk = 256;
  double bx[kChunk], by[kChunk], bz[kChunk];
  for (int j = 0; j < ny; ++j) {
    const double cy = cy_[std::size_t(j)], cz = cz_[std::size_t(k)];
    for (int d = 0; d < 9; ++d) {
      const StencilDirection& s = kStencil[std::size_t(d)];
      const int j2 = j + s.dy, k2 = k + s.dz;
      if (j2 < 0 || j2 >= ny || k2 >= nz) continue;
      double coef;
      const double* mult = ones_.data();
      if (s.edge) {
        if (paper)
          coef = p_.k;
        else if (s.dx)
          coef = 0.25 * p_.k * cy * cz;
        else {
          coef = 0.25 * p_.k * (s.dy ? cz : cy);
          mult = cx_.data();
        }
      } else if (s.dz == 0)
        coef = 0.5 * p_.k * cz;
      else if (s.dy == 0)
        coef = 0.5 * p_.k * cy;
      else {
        coef = 0.5 * p_.k;
        mult = cx_.data();
      }
      const double l0 = s.edge ? a : diag;
      const int i0 = std::max(0, -s.dx), i1 = nx - std::max(0, s.dx);
      const std::ptrdiff_t row = std::ptrdiff_t(index(0, j, k));
      const std::ptrdiff_t off =
          std::ptrdiff_t(s.dx) + std::ptrdiff_t(nx) * (s.dy + std::ptrdiff_t(ny) * s.dz);
      const std::ptrdiff_t run = i1 - i0;
      if (off >= run || -off >= run) {
        // The a-run and the b-run are disjoint (every direction but (1,0,0)): one pass computes
        // each spring and scatters it to both ends, no buffer, no dependence between lanes.
        const std::ptrdiff_t a0 = row + i0;
        const double* __restrict xa = x + a0;
        const double* __restrict ya = y + a0;
        const double* __restrict za = z + a0;
        const double* __restrict xb = xa + off;
        const double* __restrict yb = ya + off;
        const double* __restrict zb = za + off;
        const double* __restrict m = mult + i0;
        double* __restrict fxa = fx + a0;
        double* __restrict fya = fy + a0;
        double* __restrict fza = fz + a0;
        double* __restrict fxb = fx + a0 + off;
        double* __restrict fyb = fy + a0 + off;
        double* __restrict fzb = fz + a0 + off;
#pragma omp simd
        for (std::ptrdiff_t q = 0; q < run; ++q) {
          const double dx = xb[q] - xa[q], dy = yb[q] - ya[q], dz = zb[q] - za[q];
          const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
          const double f = coef * m[q] * (r - l0) / r; // tension pulls a towards b
          const double gx = f * dx, gy = f * dy, gz = f * dz;
          fxa[q] += gx;
          fya[q] += gy;
          fza[q] += gz;
          fxb[q] -= gx;
          fyb[q] -= gy;
          fzb[q] -= gz;
        }
        continue;
      }
      for (int c0 = i0; c0 < i1; c0 += kChunk) {
        const int len = std::min(kChunk, i1 - c0);
        const double* xa = x + row + c0;
        const double* ya = y + row + c0;
        const double* za = z + row + c0;
        const double* xb = xa + off;
        const double* yb = ya + off;
        const double* zb = za + off;
        const double* m = mult + c0;
#pragma omp simd
        for (int q = 0; q < len; ++q) {
          const double dx = xb[q] - xa[q], dy = yb[q] - ya[q], dz = zb[q] - za[q];
          const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
          const double f = coef * m[q] * (r - l0) / r; // tension pulls a towards b
          bx[q] = f * dx;
          by[q] = f * dy;
          bz[q] = f * dz;
        }
        double* fxa = fx + row + c0;
        double* fya = fy + row + c0;
        double* fza = fz + row + c0;
#pragma omp simd
        for (int q = 0; q < len; ++q) {
          fxa[q] += bx[q];
          fya[q] += by[q];
          fza[q] += bz[q];
        }
        double* fxb = fxa + off;
        double* fyb = fya + off;
        double* fzb = fza + off;
#pragma omp simd
        for (int q = 0; q < len; ++q) {
          fxb[q] -= bx[q];
          fyb[q] -= by[q];
          fzb[q] -= bz[q];
        }
      }
    }
  }
}

void LsmSubstrate::internal_forces(const double* x, const double* y, const double* z, double* fx,
                                   double* fy, double* fz, int threads) const {
  const std::ptrdiff_t n = std::ptrdiff_t(nodes_.size());
  auto none = [](std::ptrdiff_t, std::ptrdiff_t) {};
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
#pragma omp for simd schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i)
      fx[i] = fy[i] = fz[i] = 0.0;
    internal_forces_team(x, y, z, fx, fy, fz, solid::detail::range_done(none));
  }
}

// Two colours of planes: bonds from plane k write planes k and k+1, so all even planes can run
// concurrently, then all odd planes; every node gets its contributions in the same order
// (colour, then the plane's rows and directions) whatever the team. Once odd plane k is done,
// planes k and k + 1 have their final force and no remaining bond reads their positions (only
// bonds of planes k - 1, k and k + 1 do), so they go to the stage update at once; plane 0
// (its only bonds are its own, colour 0) goes with plane 1. Round-robin plane assignment
// balances the lighter top plane (in-plane bonds only).
void LsmSubstrate::internal_forces_team(const double* x, const double* y, const double* z,
                                        double* fx, double* fy, double* fz,
                                        solid::RangeDone done) const {
  const int nz = p_.nz;
  const std::ptrdiff_t plane = std::ptrdiff_t(p_.nx) * std::ptrdiff_t(p_.ny);
#pragma omp for schedule(static, 1)
  for (int k = 0; k < nz; k += 2)
    forces_plane(k, x, y, z, fx, fy, fz);
#pragma omp for schedule(static, 1) nowait
  for (int k = 1; k < nz; k += 2) {
    forces_plane(k, x, y, z, fx, fy, fz);
    done((k == 1 ? 0 : k) * plane, std::min(k + 2, nz) * plane);
  }
}

double LsmSubstrate::elastic_energy() const {
  const NodeSet& s = nodes_;
  double e = 0;
  for (int k = 0; k < p_.nz; ++k)
    for (int j = 0; j < p_.ny; ++j)
      for (int i = 0; i < p_.nx; ++i)
        for (int d = 0; d < 9; ++d) {
          const double kb = bond_stiffness(i, j, k, d);
          if (kb == 0) continue;
          const auto& st = kStencil[std::size_t(d)];
          const std::size_t a = index(i, j, k), b = index(i + st.dx, j + st.dy, k + st.dz);
          const double dx = s.x[b] - s.x[a], dy = s.y[b] - s.y[a], dz = s.z[b] - s.z[a];
          const double l0 = st.edge ? p_.spacing : std::sqrt(2.0) * p_.spacing;
          const double dl = std::sqrt(dx * dx + dy * dy + dz * dz) - l0;
          e += 0.5 * kb * dl * dl;
        }
  return e;
}

void LsmSubstrate::report(GroupReport& r, const Units& units) const {
  const std::string n = name() + ".";
  const double E = young_modulus();
  r.ok(n + "E_sub", E,
       fmt::format("substrate Young's modulus 5 k/(2 a) [m/(dx dt^2)] = {:.4g} Pa ({} springs; "
                   "nu = 1/4)",
                   units.pressure_Pa(E),
                   p_.springs == SpringCounting::PerCell ? "per_cell" : "paper"));
  r.ok(n + "nodes", double(nodes_.size()),
       fmt::format("{} x {} x {} lattice, spacing {} dx", p_.nx, p_.ny, p_.nz, p_.spacing));
  report_stability(r);
}

void LsmSubstrate::observe(Observables& out) const {
  const int kt = p_.nz - 1;
  double uz = 0, uzmin = 0, ux = 0;
  for (int j = 0; j < p_.ny; ++j)
    for (int i = 0; i < p_.nx; ++i) {
      const std::size_t n = index(i, j, kt);
      const double dz = nodes_.z[n] - (p_.origin[2] + p_.spacing * kt);
      uz += dz;
      uzmin = std::min(uzmin, dz);
      ux += nodes_.x[n] - (p_.origin[0] + p_.spacing * i);
    }
  const double top = double(p_.nx) * double(p_.ny);
  out.add("uz_mean", "dx", uz / top);
  out.add("uz_min", "dx", uzmin);
  out.add("ux_mean", "dx", ux / top);
  out.add("e_elastic", "m*dx^2/dt^2", elastic_energy());
  out.add("e_kinetic", "m*dx^2/dt^2", kinetic_energy());
}

std::size_t LsmSubstrate::memory_bytes() const {
  std::size_t b = nodes_.memory_bytes() + integrator_memory_bytes() +
                  adhesive_.size() * sizeof(std::int32_t) +
                  (cx_.size() + cy_.size() + cz_.size() + ones_.size()) * sizeof(double);
  for (const Surface& s : surfaces_)
    b += s.faces.size() * sizeof(std::int32_t);
  return b;
}

} // namespace capsim::body

namespace capsim::modules {

void register_lsm_substrate(Registry& registry) {
  ModuleInfo<ElasticBody> info;
  info.name = "lsm_substrate";
  info.summary = "Compliant substrate: simple cubic lattice-spring solid, bottom fixed";
  info.schema = body::lsm_substrate_schema();
  info.schema.time_scaling("k", 1);
  info.properties = [](const ParamSet& p) {
    const double a = p.real("spacing");
    return Properties{{"youngs_modulus", 2.5 * p.real("k") / a}, // E = 5k/(2a), both conventions
                      {"top", p.vec3("origin")[2] + double(p.integer("nz") - 1) * a},
                      {"thickness", double(p.integer("nz") - 1) * a},
                      {"mass", p.real("mass")}};
  };
  info.roles = {{"youngs_modulus", "k"}};
  info.create = [](const ParamSet& p, const BuildContext& ctx) -> std::unique_ptr<ElasticBody> {
    return std::make_unique<body::LsmSubstrate>(
        ctx.name, body::lsm_substrate_params(p, ctx.key_path), ctx.key_path);
  };
  info.memory_estimate = [](const ParamSet& p) {
    return body::lsm_substrate_memory_estimate(body::lsm_substrate_params(p));
  };
  // Its surface is the top face (quads, two triangles each); the block bounds the solid cells.
  info.sizes = [](const ParamSet& p) {
    const body::SubstrateParams sp = body::lsm_substrate_params(p);
    const auto nx = std::size_t(sp.nx), ny = std::size_t(sp.ny), nz = std::size_t(sp.nz);
    ModuleSizes z;
    z.nodes = nx * ny * nz;
    z.adhesive_nodes = sp.adhesive_all ? z.nodes : nx * ny;
    z.surface_triangles = 2 * (nx - 1) * (ny - 1);
    z.surface_area = double(nx - 1) * double(ny - 1) * sp.spacing * sp.spacing;
    z.volume = double(nx) * double(ny) * double(nz) * sp.spacing * sp.spacing * sp.spacing;
    return z;
  };
  info.doc =
      "Simple cubic lattice nx*ny*nz, spacing a, nearest and face-diagonal harmonic springs; "
      "per-cube-cell counting (k/4 per cell edge, k/2 per cell face diagonal) gives interior "
      "springs k and k, E = 5k/(2a), nu = 1/4, isotropic up to the free surface. Bottom layer "
      "fixed, top quads exposed. See docs/modules/lsm_substrate.md.";
  registry.add_body(std::move(info));
}

} // namespace capsim::modules
