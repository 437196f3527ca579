#include <capsim/core/error.hpp>
#include <capsim/io/files.hpp>
#include <capsim/io/output.hpp>

#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace capsim::io {

namespace {
double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
} // namespace

OutputWriter::OutputWriter(const Scene& scene, std::string dir)
    : scene_(scene), dir_(std::move(dir)) {}

void OutputWriter::observe_all(const System& sys, std::int64_t step, Observables& out) {
  out.clear();
  out.set_prefix("");
  out.add("step", "dt", double(step));
  out.add("time", "s", sys.units.time_s(double(step)));
  if (sys.fluid) {
    out.set_prefix("fluid.");
    sys.fluid->observe(out);
  }
  for (const auto& b : sys.bodies) {
    out.set_prefix(b->name() + ".");
    b->observe(out);
  }
  if (sys.coupling) {
    out.set_prefix("coupling.");
    sys.coupling->observe(out);
  }
  for (std::size_t i = 0; i < sys.adhesion.size(); ++i) {
    out.set_prefix(sys.adhesion_names[i] + ".");
    sys.adhesion[i]->observe(out);
  }
  out.set_prefix("");
}

void OutputWriter::on_start(const Scheduler& s) {
  wall_start_ = now_s();
  first_step_ = s.completed_steps();
  make_directories(dir_);
  write_file_atomic(dir_ + "/scene.yaml", to_yaml(scene_));
  if (scene_.output.snapshot_interval > 0) make_directories(dir_ + "/snapshots");
  if (scene_.output.timeseries_interval > 0) {
    const bool append = s.completed_steps() > 0;
    csv_.open(dir_ + "/timeseries.csv", append ? std::ios::app : std::ios::trunc);
    if (!csv_) throw IoError("cannot write '" + dir_ + "/timeseries.csv'");
    if (!append) write_row(s);
  }
  if (scene_.output.snapshot_interval > 0 && s.completed_steps() == 0) write_snapshot(s);
}

void OutputWriter::on_step(const Scheduler& s) {
  const std::int64_t n = s.completed_steps();
  if (scene_.output.timeseries_interval > 0 && n % scene_.output.timeseries_interval == 0) {
    write_row(s);
    write_events(s);
  }
  if (scene_.output.snapshot_interval > 0 && n % scene_.output.snapshot_interval == 0)
    write_snapshot(s);
}

void OutputWriter::on_finish(const Scheduler& s) {
  csv_.flush();
  write_events(s);
  write_summary(s, "completed");
}

void OutputWriter::write_row(const Scheduler& s) {
  observe_all(s.system(), s.completed_steps(), obs_);
  if (columns_.empty()) {
    columns_ = obs_.names();
    std::string header;
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      header += (i ? "," : "") + columns_[i];
      if (!obs_.units()[i].empty()) header += " [" + obs_.units()[i] + "]";
    }
    csv_ << header << '\n';
  }
  CAPSIM_CHECK(obs_.names().size() == columns_.size(), "observable columns changed during a run");
  std::string row;
  for (std::size_t i = 0; i < obs_.values().size(); ++i)
    row += fmt::format("{}{:.10g}", i ? "," : "", obs_.values()[i]);
  csv_ << row << '\n';
  csv_.flush();
}

void OutputWriter::write_events(const Scheduler& s) {
  const auto& sys = s.system();
  if (events_.size() != sys.adhesion.size()) {
    events_.resize(sys.adhesion.size());
    event_files_.resize(sys.adhesion.size());
  }
  for (std::size_t i = 0; i < sys.adhesion.size(); ++i) {
    EventTable& t = events_[i];
    sys.adhesion[i]->drain_events(t);
    if (t.rows.empty() || t.columns.empty()) continue;
    std::ofstream& f = event_files_[i];
    if (!f.is_open()) {
      const std::string path = dir_ + "/" + sys.adhesion_names[i] + "." + t.stream + ".csv";
      f.open(path, first_step_ > 0 ? std::ios::app : std::ios::trunc); // append on a continued run
      if (!f) throw IoError("cannot write '" + path + "'");
      std::string header;
      for (std::size_t c = 0; c < t.columns.size(); ++c)
        header += (c ? "," : "") + t.columns[c];
      f << header << '\n';
    }
    const std::size_t nc = t.columns.size();
    std::string block;
    for (std::size_t r = 0; r + nc <= t.rows.size(); r += nc) {
      for (std::size_t c = 0; c < nc; ++c)
        block += fmt::format("{}{:.10g}", c ? "," : "", t.rows[r + c]);
      block += '\n';
    }
    f << block;
    f.flush();
  }
}

void OutputWriter::write_snapshot(const Scheduler& s) {
  const auto& sys = s.system();
  const std::int64_t n = s.completed_steps();
  if (sys.fluid) {
    const std::string f = fmt::format("snapshots/fluid_{:010d}.vti", n);
    write_file_atomic(dir_ + "/" + f, vti_fluid(*sys.fluid));
    pvd_.add(double(n), "fluid", f);
  }
  for (const auto& b : sys.bodies) {
    const std::string f = fmt::format("snapshots/{}_{:010d}.vtp", b->name(), n);
    write_file_atomic(dir_ + "/" + f, vtp_body(*b));
    pvd_.add(double(n), b->name(), f);
  }
  write_file_atomic(dir_ + "/snapshots.pvd", pvd_.str());
}

void OutputWriter::write_summary(const Scheduler& s, const std::string& status) const {
  using nlohmann::json;
  const auto& sys = s.system();
  json j;
  j["status"] = status;
  j["source"] = scene_.source;
  j["steps"] = s.completed_steps();
  j["wall_time_s"] = now_s() - wall_start_;
  j["step_time_s"] = s.total_seconds();
  json phases = json::object();
  for (int p = 0; p < phase_count; ++p)
    phases[to_string(Phase(p))] = s.phase_seconds()[std::size_t(p)];
  j["phase_seconds"] = phases;
  j["mlups"] = s.lattice_updates_per_second() * 1e-6;
  j["memory_bytes"] = sys.memory_bytes();
  j["units"] = {{"dx_m", sys.units.dx()},
                {"dt_s", sys.units.dt()},
                {"density_kg_m3", sys.units.rho()},
                {"viscosity_m2_s", sys.units.nu()}};
  json groups = json::object();
  const GroupReport report = collect_groups(sys);
  for (const auto& g : report.groups()) {
    groups[g.name] = {{"value", std::isfinite(g.value) ? json(g.value) : json(nullptr)},
                      {"meaning", g.meaning},
                      {"warning", g.level == Group::Level::Warning}};
  }
  j["groups"] = groups;
  Observables obs;
  observe_all(sys, s.completed_steps(), obs);
  json fin = json::object();
  for (std::size_t i = 0; i < obs.names().size(); ++i) {
    const double v = obs.values()[i];
    fin[obs.names()[i]] = std::isfinite(v) ? json(v) : json(nullptr);
  }
  j["final"] = fin;
  write_file_atomic(dir_ + "/summary.json", j.dump(2) + "\n");
}

} // namespace capsim::io
