// capsim_solids_positions: positions of the paper's substrate (72x42x9, k = 5e-6) and shell
// (3 x 642 nodes, k = 1e-4) after N solid steps under a fixed, deterministic external load,
// for comparing two builds of the solid kernels (summation order, threading).
//
//   capsim_solids_positions run OUT.bin [--steps N] [--threads T] [--method rk4|verlet]
//       writes x, y, z of every substrate node, then of every shell node (doubles)
//   capsim_solids_positions compare A.bin B.bin
//       prints the number of differing values and the largest relative change of a position
//       coordinate |a - b| / max(|a|, 1), and exits 1 if the files differ in size
#include <capsim/body/lsm_shell.hpp>
#include <capsim/body/lsm_substrate.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

using namespace capsim;

namespace {

// A smooth load that deforms both bodies: a downward push on the substrate's top centre and a
// squeeze plus shear on the shell, depending only on the node index.
void load(NodeSet& n, double amp, bool shell) {
  for (std::size_t i = 0; i < n.size(); ++i) {
    const double s = std::sin(0.37 * double(i)), c = std::cos(0.11 * double(i));
    n.fx[i] = amp * s;
    n.fy[i] = amp * c;
    n.fz[i] = shell ? -amp * s * c : -amp * (1.0 + 0.5 * s);
  }
}

int run(const char* out, int steps, int threads, solid::Method method) {
  body::SubstrateParams sp;
  sp.integrator.method = method;
  body::LsmSubstrate sub("substrate", sp);
  body::ShellParams hp;
  hp.integrator.method = method;
  body::LsmShell shell("capsule", hp);
  for (int t = 0; t < steps; ++t) {
    const StepInfo st{t, 1.0, threads};
    load(sub.nodes(), 1e-5, false);
    load(shell.nodes(), 1e-4, true);
    sub.advance(st);
    shell.advance(st);
  }
  std::FILE* f = std::fopen(out, "wb");
  if (!f) return 2;
  for (const NodeSet* n : {&sub.nodes(), &shell.nodes()})
    for (const auto* v : {&n->x, &n->y, &n->z})
      std::fwrite(v->data(), sizeof(double), v->size(), f);
  std::fclose(f);
  return 0;
}

std::vector<double> read(const char* path) {
  std::vector<double> v;
  std::FILE* f = std::fopen(path, "rb");
  if (!f) return v;
  double d;
  while (std::fread(&d, sizeof d, 1, f) == 1)
    v.push_back(d);
  std::fclose(f);
  return v;
}

} // namespace

int main(int argc, char** argv) {
  if (argc >= 4 && std::strcmp(argv[1], "compare") == 0) {
    const std::vector<double> a = read(argv[2]), b = read(argv[3]);
    if (a.size() != b.size() || a.empty()) {
      std::fprintf(stderr, "sizes differ: %zu vs %zu values\n", a.size(), b.size());
      return 1;
    }
    std::size_t differ = 0;
    double rel = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) ++differ;
      rel = std::max(rel, std::abs(a[i] - b[i]) / std::max(std::abs(a[i]), 1.0));
    }
    std::printf("%zu values, %zu differ, largest relative change %.3e\n", a.size(), differ, rel);
    return 0;
  }
  if (argc < 3 || std::strcmp(argv[1], "run") != 0) {
    std::fprintf(stderr,
                 "usage: %s run OUT.bin [--steps N] [--threads T] [--method rk4|verlet]\n"
                 "       %s compare A.bin B.bin\n",
                 argv[0], argv[0]);
    return 2;
  }
  int steps = 200, threads = 1;
  solid::Method method = solid::Method::RK4;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--steps")
      steps = std::atoi(argv[i + 1]);
    else if (k == "--threads")
      threads = std::atoi(argv[i + 1]);
    else if (k == "--method")
      method = solid::parse_method(argv[i + 1]);
  }
  return run(argv[2], steps, threads, method);
}
