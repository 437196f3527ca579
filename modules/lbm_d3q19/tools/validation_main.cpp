// capsim_lbm_validation: runs the fluid validation cases over a range of resolutions and
// writes one CSV row per run (case, resolution, tau, error, seconds, steps, extra) to stdout.
//   capsim_lbm_validation [--full] > fluid_validation.csv
//   capsim_lbm_validation spinup      (the initial_flow spin-up table, docs sec. 8; not plotted)
// then:  /usr/bin/python3 modules/lbm_d3q19/tools/plot_validation.py fluid_validation.csv
//          docs/validation/fluid_error_vs_time.png
#include "lbm_cases.hpp"

#include <cstdio>
#include <cstring>
#include <initializer_list>

int main(int argc, char** argv) {
  using namespace capsim::lbm_cases;
  const bool full = argc > 1 && std::strcmp(argv[1], "--full") == 0;
  std::printf("case,resolution,tau,error,seconds,steps,extra\n");
  auto row = [](const Result& r) {
    std::printf("%s,%d,%.6g,%.6e,%.6e,%lld,%.10e\n", r.name.c_str(), r.resolution, r.tau, r.error,
                r.seconds, static_cast<long long>(r.steps), r.extra);
    std::fflush(stdout);
  };
  const std::initializer_list<int> channel = {8, 16, 32, 64};
  auto spinup = [&] {
    for (const char* kind : {"couette", "poiseuille"})
      for (double tau : {0.6, 1.0})
        for (int H : channel)
          row(spin_up(kind, H, tau));
  };
  if (argc > 1 && std::strcmp(argv[1], "spinup") == 0) {
    spinup();
    return 0;
  }
  for (double tau : {0.6, 1.0, 1.5})
    for (int H : channel)
      row(couette_steady(H, tau));
  for (double tau : {0.6, 0.8, 1.0, 1.5})
    for (int H : channel)
      row(poiseuille_steady(H, tau));
  for (double tau : {0.6, 1.0, 1.5})
    for (int L : {8, 16, 32, 64, 128})
      row(shear_wave(L, tau));
  for (int H : {8, 16, 32, 64, 128})
    row(couette_startup(H));
  if (full) {
    for (int L : {256, 512})
      row(shear_wave(L, 1.0));
    for (int H : {256})
      row(couette_startup(H));
  }
  return 0;
}
