// capsim_solids_accuracy: error against run time for the two solid integrators.
//   capsim_solids_accuracy [out.csv]      (default: solids_accuracy.csv)
// Cases (no fluid allocated):
//  - shell: the paper's shell geometry with k = 1e-2 (omega_max = 0.33 1/dt; time scales as
//    1/sqrt(k), so this is the paper's k = 1e-4 shell in units of 10 fluid steps), free vibration
//    from a random velocity field (all modes excited), positions at t = 200.
//  - substrate: a 24 x 16 x 9 block, bottom fixed, k = 1e-2, a constant downward load of 1e-4 on
//    the central 6 x 6 top nodes switched on at t = 0 (a step load: the dynamic response rings),
//    positions at t = 200.
// Error: max |x - x_ref| over all nodes, x_ref from RK4 with h = 1/128. Each (method, dt,
// substeps) run is repeated 3 times and the median wall time is kept.
#include <capsim/body/lsm_shell.hpp>
#include <capsim/body/lsm_substrate.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

using namespace capsim;

namespace {

constexpr double kT = 200.0;

std::unique_ptr<ElasticBody> make(const std::string& which, solid::Method m, int substeps) {
  if (which == "shell") {
    body::ShellParams p;
    p.center = {0, 0, 0};
    p.k = 1e-2;
    p.integrator.method = m;
    p.integrator.substeps = substeps;
    auto s = std::make_unique<body::LsmShell>("capsule", p);
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-1e-3, 1e-3);
    NodeSet& n = s->nodes();
    for (std::size_t i = 0; i < n.size(); ++i) {
      n.vx[i] = u(rng);
      n.vy[i] = u(rng);
      n.vz[i] = u(rng);
    }
    return s;
  }
  body::SubstrateParams p;
  p.nx = 24;
  p.ny = 16;
  p.nz = 9;
  p.k = 1e-2;
  p.origin = {0, 0, 0};
  p.integrator.method = m;
  p.integrator.substeps = substeps;
  auto s = std::make_unique<body::LsmSubstrate>("substrate", p);
  for (int j = 5; j < 11; ++j)
    for (int i = 9; i < 15; ++i)
      s->nodes().fz[s->index(i, j, p.nz - 1)] = -1e-4;
  return s;
}

struct Run {
  NodeSet state;
  double wall = 0;
  double omega_max = 0;
};

Run run(const std::string& which, solid::Method m, double dt, int substeps, int reps) {
  Run r;
  std::vector<double> walls;
  for (int rep = 0; rep < reps; ++rep) {
    auto b = make(which, m, substeps);
    const int steps = int(std::lround(kT / dt));
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s)
      b->advance(StepInfo{s, dt, 1});
    walls.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    r.state = b->nodes();
    if (auto* sh = dynamic_cast<body::LsmShell*>(b.get())) r.omega_max = sh->omega_max();
    if (auto* su = dynamic_cast<body::LsmSubstrate*>(b.get())) r.omega_max = su->omega_max();
  }
  std::sort(walls.begin(), walls.end());
  r.wall = walls[walls.size() / 2];
  return r;
}

double error(const NodeSet& a, const NodeSet& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max(
        {m, std::abs(a.x[i] - b.x[i]), std::abs(a.y[i] - b.y[i]), std::abs(a.z[i] - b.z[i])});
  return m;
}

} // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : "solids_accuracy.csv";
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    return 1;
  }
  std::fprintf(f, "case,method,dt,substeps,h,omega_h,error,wall_s\n");
  struct Cfg {
    double dt;
    int substeps;
  };
  const std::vector<Cfg> cfgs = {{4, 1}, {2, 1}, {1, 1}, {0.5, 1}, {0.25, 1},
                                 {1, 2}, {1, 4}, {2, 4}, {1, 8}};
  for (const std::string which : {"shell", "substrate"}) {
    const Run ref = run(which, solid::Method::RK4, 1.0, 128, 1);
    for (solid::Method m : {solid::Method::RK4, solid::Method::Verlet}) {
      for (const Cfg& c : cfgs) {
        const double h = c.dt / c.substeps;
        if (ref.omega_max * h > solid::stability_limit(m)) continue; // unstable: skip
        const Run r = run(which, m, c.dt, c.substeps, 3);
        const double e = error(r.state, ref.state);
        std::fprintf(f, "%s,%s,%g,%d,%g,%.4f,%.6e,%.6e\n", which.c_str(), solid::to_string(m), c.dt,
                     c.substeps, h, ref.omega_max * h, e, r.wall);
        std::printf(
            "%-9s %-6s dt=%-5g substeps=%-2d h=%-7g omega_h=%-6.3f error=%.3e wall=%.4f s\n",
            which.c_str(), solid::to_string(m), c.dt, c.substeps, h, ref.omega_max * h, e, r.wall);
      }
    }
  }
  std::fclose(f);
  return 0;
}
