// capsim_coupling_validation: prints the tables of docs/validation/coupling.md.
//   capsim_coupling_validation drag|couette|shear|all
// Each row: the setup in lattice units, the error measure and the wall time (1 thread).
#include "coupling_cases.hpp"

#include <iostream>
#include <string>

using namespace capsim::cbtest;

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "drag" || what == "all") {
    std::cout << "# drag, simple cubic array, tau = 1, fully periodic, body force 1e-6\n";
    std::cout << "| a | L | c | K | K_SA(c) | a_h (from c=0.004) | error with a_h | steps | s |\n";
    std::cout << "|---|---|---|---|---|---|---|---|---|\n";
    for (double a : {2.5, 3.5, 4.5}) {
      const int Ld = int(std::lround(a * std::cbrt(4.0 * std::numbers::pi / (3.0 * 0.004))));
      const auto d = run_drag(Ld, a);
      const double ah = fit_radius(d);
      std::cout << fmt::format(
          "| {} | {} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | (fit) | {} | {:.1f} |\n", a, Ld, d.c,
          d.K, d.K_theory, ah, d.steps, d.seconds);
      for (double c : {0.02, 0.08, 0.2}) {
        const int L = int(std::lround(a * std::cbrt(4.0 * std::numbers::pi / (3.0 * c))));
        const auto r = run_drag(L, a);
        std::cout << fmt::format(
            "| {} | {} | {:.4f} | {:.4f} | {:.4f} | {:.4f} | {:+.4f} | {} | {:.1f} |\n", a, L, r.c,
            r.K, r.K_theory, ah, drag_error_with(r, ah), r.steps, r.seconds);
      }
    }
  }
  if (what == "couette" || what == "all") {
    std::cout << "\n# Couette over a plate, nz = 20, V = 0.01, tau = 1\n";
    std::cout << "| plate height h | fitted wall | expected (ceil(h) - 1/2) | h - wall | max |u - "
                 "linear|/V | s |\n";
    std::cout << "|---|---|---|---|---|---|\n";
    for (double h : {2.5, 2.75, 3.0, 3.25}) {
      const auto r = run_couette(h);
      std::cout << fmt::format("| {} | {:.6f} | {:.2f} | {:+.3f} | {:.1e} | {:.2f} |\n", h,
                               r.wall_fit, r.wall_expected, h - r.wall_fit, r.max_dev, r.seconds);
    }
  }
  if (what == "shear" || what == "all") {
    std::cout << "\n# free rigid sphere in simple shear, V = 0.02, mean over the 2nd half\n";
    std::cout << "| n | a | average_two_steps | Omega/(gamma/2) | slip | steps | s |\n";
    std::cout << "|---|---|---|---|---|---|---|\n";
    for (auto [n, a] : {std::pair{24, 3.0}, std::pair{32, 4.0}})
      for (bool avg : {false, true}) {
        const auto r = run_shear(n, a, 0.02, 4000, avg);
        std::cout << fmt::format("| {} | {} | {} | {:.4f} | {:+.2e} | {} | {:.1f} |\n", n, a, avg,
                                 r.omega_ratio, r.slip, r.steps, r.seconds);
      }
  }
  return 0;
}
