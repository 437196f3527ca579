// Tests of the deferred macroscopic fields: collide_stream writes rho, u only when the fields
// were read since the previous update; otherwise fields() (and observe(), find_non_finite(),
// reinitialise(), cell_flags()) recompute them from the last update's source lattice. Every
// test compares a fluid read after every step (fields written by the update) with one read
// rarely (fields recomputed on demand): the two must agree bit for bit. The last test checks
// the periodic x images that collide_stream writes with each row (and reinitialise keeps).
#include <capsim/fluid/lbm_d3q19.hpp>

#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

using namespace capsim;

namespace {

// A z-periodic box with a solid slab and links on both of its faces (moving top face), a body
// force, and nx = 13 (one 8-cell chunk plus a 5-cell tail per row).
struct Case {
  LbmD3Q19 f;
  BoundaryLinks links;
  explicit Case(const LbmD3Q19Params& p) : f(p) {
    const GridExtent e = f.extent();
    auto flags = f.cell_flags();
    for (int y = 1; y < e.ny - 1; ++y)
      for (int x = 2; x < 9; ++x)
        flags[std::size_t(e.index(x, y, 4))] = cell_solid;
    for (int y = 1; y < e.ny - 1; ++y)
      for (int x = 2; x < 9; ++x)
        for (int q = 1; q < f.directions(); ++q) {
          const auto c = f.direction(q);
          if (c[2] == 0) continue;
          const int z = c[2] > 0 ? 3 : 5;
          const int xs = x - c[0], ys = y - c[1];
          if (xs < 2 || xs >= 9 || ys < 1 || ys >= e.ny - 1) continue;
          links.cell.push_back(e.index(xs, ys, z));
          links.q.push_back(std::int8_t(q));
          links.ux.push_back(c[2] > 0 ? 2e-3 : 0.0);
          links.uy.push_back(c[2] > 0 ? -1e-3 : 0.0);
          links.uz.push_back(0.0);
        }
    links.px.assign(links.size(), 0.0);
    links.py.assign(links.size(), 0.0);
    links.pz.assign(links.size(), 0.0);
  }
  void step(std::int64_t n, int threads) {
    StepInfo s;
    s.step = n;
    s.threads = threads;
    f.apply_boundaries(s, &links);
    f.collide_stream(s);
  }
};

LbmD3Q19Params forced_box() {
  return LbmD3Q19Params{.nx = 13,
                        .ny = 6,
                        .nz = 9,
                        .tau = 0.7,
                        .bottom_wall = false,
                        .top_wall = false,
                        .body_force = {2e-5, -1e-5, 5e-6}};
}

// Bitwise comparison of the fields and of every population (ghost layer included).
void require_same(const LbmD3Q19& a, const LbmD3Q19& b) {
  const FluidFields fa = a.fields(), fb = b.fields();
  REQUIRE(fa.rho.size() == fb.rho.size());
  std::size_t diff = 0;
  for (std::size_t i = 0; i < fa.rho.size(); ++i)
    diff += (fa.rho[i] != fb.rho[i]) + (fa.ux[i] != fb.ux[i]) + (fa.uy[i] != fb.uy[i]) +
            (fa.uz[i] != fb.uz[i]) + (fa.flags[i] != fb.flags[i]);
  const GridExtent e = a.extent();
  for (int z = -1; z <= e.nz; ++z)
    for (int y = -1; y <= e.ny; ++y)
      for (int x = -1; x <= e.nx; ++x)
        for (int q = 0; q < LbmD3Q19::Q; ++q)
          diff += a.population(q, x, y, z) != b.population(q, x, y, z);
  CHECK(diff == 0);
}

} // namespace

TEST_CASE("Fields computed on demand equal the fields written by the update",
          "[lbm][unit][fields]") {
  for (int threads : {1, 2}) {
    for (bool force : {true, false}) {
      INFO("threads " << threads << " force " << force);
      LbmD3Q19Params p = forced_box();
      if (!force) p.body_force = {0.0, 0.0, 0.0};
      Case every(p), rarely(p);
      for (std::int64_t n = 0; n < 40; ++n) {
        every.step(n, threads);
        (void)every.f.fields(); // read after every step: the next update writes the fields
        rarely.step(n, threads);
        if (n % 7 == 3) require_same(every.f, rarely.f);
      }
      require_same(every.f, rarely.f);
      for (std::size_t i = 0; i < every.links.size(); ++i) {
        CHECK(every.links.px[i] == rarely.links.px[i]);
        CHECK(every.links.pz[i] == rarely.links.pz[i]);
      }
    }
  }
  // The paper's shear cell (flat walls, moving top wall), nx = 70 = 8 chunks + 6.
  LbmD3Q19Params p{.nx = 70, .ny = 4, .nz = 10, .tau = 0.9, .top_wall_velocity = 1e-2};
  LbmD3Q19 every(p), rarely(p);
  StepInfo s;
  for (std::int64_t n = 0; n < 25; ++n) {
    s.step = n;
    every.apply_boundaries(s, nullptr);
    every.collide_stream(s);
    (void)every.fields();
    rarely.apply_boundaries(s, nullptr);
    rarely.collide_stream(s);
  }
  require_same(every, rarely);
}

TEST_CASE("Stale fields: observe, find_non_finite, reinitialise and cell_flags see the last "
          "update",
          "[lbm][unit][fields]") {
  const LbmD3Q19Params p = forced_box();
  Case every(p), rarely(p);
  for (std::int64_t n = 0; n < 12; ++n) {
    every.step(n, 1);
    (void)every.f.fields();
    rarely.step(n, 1);
  }
  // observe() on a stale cache.
  Observables oa, ob;
  every.f.observe(oa);
  rarely.f.observe(ob);
  REQUIRE(oa.values().size() == ob.values().size());
  for (std::size_t i = 0; i < oa.values().size(); ++i)
    CHECK(oa.values()[i] == ob.values()[i]);

  // find_non_finite() on a stale cache.
  for (std::int64_t n = 12; n < 15; ++n) {
    every.step(n, 1);
    (void)every.f.fields();
    rarely.step(n, 1);
  }
  CHECK(rarely.f.find_non_finite() == -1);
  require_same(every.f, rarely.f);

  // reinitialise() on a stale cache: the given cells take the given values exactly, the
  // others keep the fields of the last update.
  const GridExtent e = every.f.extent();
  const std::int64_t cells[] = {e.index(0, 0, 0), e.index(11, 4, 7)};
  const double rho[] = {1.01, 0.98}, ux[] = {1e-3, -2e-3}, uy[] = {0.0, 3e-4}, uz[] = {-5e-4, 0.0};
  for (std::int64_t n = 15; n < 18; ++n) {
    every.step(n, 1);
    (void)every.f.fields();
    rarely.step(n, 1);
  }
  every.f.reinitialise(cells, rho, ux, uy, uz);
  rarely.f.reinitialise(cells, rho, ux, uy, uz);
  CHECK(rarely.f.fields().rho[std::size_t(cells[1])] == rho[1]);
  CHECK(rarely.f.fields().ux[std::size_t(cells[1])] == ux[1]);
  require_same(every.f, rarely.f);

  // cell_flags() on a stale cache, then a cell turned solid: until the next update the fields
  // still show that cell's fluid state of the last update, as the eagerly written fields do.
  for (std::int64_t n = 18; n < 21; ++n) {
    every.step(n, 1);
    (void)every.f.fields();
    rarely.step(n, 1);
  }
  const std::size_t c = std::size_t(e.index(6, 2, 1));
  every.f.cell_flags()[c] = cell_solid;
  rarely.f.cell_flags()[c] = cell_solid;
  require_same(every.f, rarely.f);
  CHECK(rarely.f.fields().ux[c] != 0.0); // fluid at the last update, driven by the force
  for (std::int64_t n = 21; n < 30; ++n) {
    every.step(n, 2);
    (void)every.f.fields();
    rarely.step(n, 2);
  }
  require_same(every.f, rarely.f);
  CHECK(rarely.f.fields().rho[c] == p.rho0); // solid now: rho0, zero velocity
  CHECK(rarely.f.fields().ux[c] == 0.0);
}

TEST_CASE("fields() keeps its storage, and a stale cache is refreshed in place",
          "[lbm][unit][fields]") {
  LbmD3Q19 f(LbmD3Q19Params{.nx = 9, .ny = 3, .nz = 6, .top_wall_velocity = 1e-2});
  const FluidFields before = f.fields();
  StepInfo s;
  for (std::int64_t n = 0; n < 5; ++n) {
    s.step = n;
    f.apply_boundaries(s, nullptr);
    f.collide_stream(s);
  }
  const FluidFields after = f.fields();
  CHECK(after.ux.data() == before.ux.data());
  CHECK(after.rho.data() == before.rho.data());
  // The top layer moves with the wall after 5 steps.
  CHECK(before.ux[std::size_t(f.extent().index(0, 0, 5))] > 0.0);
}

TEST_CASE("Periodic x images: a disturbance at the box edge equals the shifted one inside",
          "[lbm][unit][fields]") {
  // x is periodic and the box is uniform in x, so disturbing cell (x0, y, z) and cell
  // (x0 + 1, y, z) must give states that are shifted copies of each other, bit for bit:
  // x0 = nx - 1 puts the disturbance (and its images) at the edge, with the rows written by
  // collide_stream and the cells written by reinitialise.
  const int nx = 11;
  const LbmD3Q19Params p{.nx = nx,
                         .ny = 3,
                         .nz = 6,
                         .tau = 0.75,
                         .top_wall_velocity = 2e-3,
                         .body_force = {1e-5, 0.0, 0.0}};
  for (int x0 : {nx - 1, 0, 4}) {
    INFO("x0 " << x0);
    LbmD3Q19 a(p), b(p);
    const GridExtent e = a.extent();
    const double rho[] = {1.02}, ux[] = {3e-3}, uy[] = {-1e-3}, uz[] = {2e-3};
    StepInfo s;
    for (std::int64_t n = 0; n < 30; ++n) {
      if (n == 0 || n == 13) {
        const std::int64_t ca[] = {e.index(x0, 1, 2)}, cb[] = {e.index((x0 + 1) % nx, 1, 2)};
        a.reinitialise(ca, rho, ux, uy, uz);
        b.reinitialise(cb, rho, ux, uy, uz);
      }
      s.step = n;
      s.threads = 1 + int(n % 2);
      a.apply_boundaries(s, nullptr);
      a.collide_stream(s);
      b.apply_boundaries(s, nullptr);
      b.collide_stream(s);
    }
    const FluidFields fa = a.fields(), fb = b.fields();
    std::size_t diff = 0;
    for (int z = 0; z < e.nz; ++z)
      for (int y = 0; y < e.ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const auto ia = std::size_t(e.index(x, y, z)),
                     ib = std::size_t(e.index((x + 1) % nx, y, z));
          diff += (fa.rho[ia] != fb.rho[ib]) + (fa.ux[ia] != fb.ux[ib]) + (fa.uy[ia] != fb.uy[ib]) +
                  (fa.uz[ia] != fb.uz[ib]);
          for (int q = 0; q < LbmD3Q19::Q; ++q)
            diff += a.population(q, x, y, z) != b.population(q, (x + 1) % nx, y, z);
        }
    CHECK(diff == 0);
    CHECK(fa.ux[std::size_t(e.index(x0, 1, 2))] !=
          fa.ux[std::size_t(e.index((x0 + 5) % nx, 1, 2))]);
  }
}
