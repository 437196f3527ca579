#include "scene_report.hpp"

#include <capsim/capsim.hpp>

#include <fmt/format.h>

#include <utility>

namespace {

double compression(const capsim::Scene& scene) {
  return scene.study ? scene.study->params.real("compression_applied") : 1.0;
}

std::vector<std::pair<std::string, long long>> intervals(const capsim::Scene& scene) {
  std::vector<std::pair<std::string, long long>> v = {
      {"run.check_interval", scene.run.check_interval},
      {"output.timeseries_interval", scene.output.timeseries_interval},
      {"output.snapshot_interval", scene.output.snapshot_interval},
      {"output.checkpoint_interval", scene.output.checkpoint_interval}};
  if (scene.study) {
    v.emplace_back("study.regime_window", scene.study->params.integer("regime_window"));
    v.emplace_back("study.profile_step", scene.study->params.integer("profile_step"));
    if (scene.study->params.boolean("prepare"))
      v.emplace_back("study.prepare_window", scene.study->params.integer("prepare_window"));
  }
  return v;
}

/// The names a run of `scene` reports in summary.json "final", from a system built (not run).
std::vector<std::string> observable_names(const capsim::Registry& reg, const capsim::Scene& scene) {
  const auto sys = capsim::build_system(scene, reg, capsim::Log{});
  capsim::Observables obs;
  capsim::io::OutputWriter::observe_all(*sys, 0, obs);
  std::vector<std::string> names = obs.names();
  if (scene.study) // summary.json "study" values the sweep tables read (capsim/io/sweep.hpp)
    for (const char* k :
         {"study.mean_velocity", "study.mean_velocity_gamma0_R", "study.slip_ratio"})
      names.emplace_back(k);
  return names;
}

} // namespace

std::string step_line(const capsim::Scene& scene) {
  const double s = compression(scene);
  std::string line =
      s != 1.0 ? fmt::format("steps after time compression s = {}: ", s) : std::string("steps: ");
  line += fmt::format("run.steps {}", scene.run.steps);
  for (const auto& [key, n] : intervals(scene))
    line += fmt::format(", {} {}", key, n == 0 ? std::string("0 (off)") : std::to_string(n));
  return line;
}

std::vector<std::string> scene_warnings(const capsim::Scene& scene) {
  std::vector<std::string> w;
  if (scene.fluid && !scene.bodies.empty() && !scene.coupling)
    w.push_back(fmt::format("the scene has a fluid and {} bodies but no coupling section: the "
                            "flow does not move the bodies and they do not disturb it (add "
                            "`coupling: {{model: bounce_back}}`)",
                            scene.bodies.size()));
  for (const auto& line : scene.make_units().implausible())
    w.push_back(line + "; every physical figure of this scene follows from it");
  const double s = compression(scene);
  if (s != 1.0)
    for (const auto& [key, n] : intervals(scene))
      if (n > 0 && n < 10 && key != "study.profile_step")
        w.push_back(fmt::format("{} is {} steps after time compression s = {} (the file's value / "
                                "s): below 10 steps; give a larger value or less compression",
                                key, n, s));
  return w;
}

void check_sweep_points(const capsim::Registry& reg, const capsim::io::Sweep& sw,
                        std::ostream* out) {
  for (std::size_t p = 0; p < sw.points.size(); ++p) {
    const capsim::io::SweepRun* first = nullptr;
    for (const auto& r : sw.runs)
      if (r.point == p && !first) first = &r;
    if (!first) continue;
    std::string values;
    for (std::size_t k = 0; k < sw.keys.size(); ++k)
      values += (values.empty() ? "" : ", ") + sw.keys[k] + "=" + sw.points[p][k];
    const capsim::Scene scene = capsim::load_scene_file(sw.scene, reg, first->overrides);
    if (!sw.observables.empty()) {
      try {
        capsim::io::check_observables(sw, observable_names(reg, scene));
      } catch (const capsim::ConfigError& e) {
        throw capsim::ConfigError(fmt::format("sweep point {} ({})", p, values), "",
                                  "observables every point reports", "", e.what());
      }
    }
    if (out) {
      *out << fmt::format("point {} ({}): valid\n  {}\n", p, values, step_line(scene));
      for (const auto& w : scene_warnings(scene))
        *out << "  warning: " << w << "\n";
    }
  }
}
