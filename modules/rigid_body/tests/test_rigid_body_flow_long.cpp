// rigid_body in a fluid, resolution series (label long): the three cases of
// test_rigid_body_flow.cpp at a = 3, 4, 6 (L = 4a, c = 0.0654), and the free sphere in a channel's
// Couette flow (L = 8a), one thread. Prints the tables of
// docs/validation/rigid_body.md (error against wall time) and checks that the error falls with
// resolution or stays within 2 %.
#include "rigid_flow_cases.hpp"

#include <catch2/catch.hpp>

#include <iostream>

using namespace capsim;
using namespace capsim::rbtest;

namespace {
template <class Run>
void series(const char* what, Run run) {
  std::cout << "| " << what << " | a | L | measured | theory | error | steps | wall [s] |\n"
            << "|---|---|---|---|---|---|---|---|\n";
  std::vector<double> errors;
  for (double a : {3.0, 4.0, 6.0}) {
    const FlowResult r = run(int(4 * a), a);
    std::cout << fmt::format("| | {} | {} | {:.6g} | {:.6g} | {:+.4f} | {} | {:.1f} |\n", r.a, r.L,
                             r.measured, r.theory, r.error, r.steps, r.seconds);
    errors.push_back(std::abs(r.error));
  }
  CHECK((errors[2] < errors[0] || errors[2] < 0.02));
}
} // namespace

TEST_CASE("rigid_body long: prescribed drag, resolution series") {
  series("drag K", [](int L, double a) { return run_prescribed_drag(L, a); });
}
TEST_CASE("rigid_body long: prescribed rotation, resolution series") {
  series("torque", [](int L, double a) { return run_prescribed_rotation(L, a); });
}
TEST_CASE("rigid_body long: terminal velocity, resolution series") {
  series("terminal U", [](int L, double a) { return run_terminal_velocity(L, a); });
}

TEST_CASE("rigid_body long: free sphere in Couette flow, resolution series") {
  std::cout
      << "| free sphere in Couette flow | a | L | U / (V/2) - 1 | omega_y / (gamma_dot/2) - 1 "
         "| steps | wall [s] |\n|---|---|---|---|---|---|---|\n";
  std::vector<double> errors;
  for (double a : {3.0, 4.0, 6.0}) {
    const auto [u, w] = run_couette_free(int(8 * a), a);
    std::cout << fmt::format("| | {} | {} | {:+.2e} | {:+.4f} | {} | {:.1f} |\n", u.a, u.L, u.error,
                             w.error, u.steps, u.seconds);
    errors.push_back(std::abs(w.error));
  }
  CHECK((errors[2] < errors[0] || errors[2] < 0.02));
}
