#include <capsim/core/error.hpp>
#include <capsim/io/checkpoint.hpp>
#include <capsim/io/files.hpp>
#include <capsim/io/output.hpp>
#include <capsim/io/signals.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/stat.h>

namespace capsim::io {

namespace {
// An EventTable as CSV: the header line ("name [unit]" columns) and the rows, 10 digits.
std::string csv_header(const EventTable& t) {
  std::string h;
  for (std::size_t c = 0; c < t.columns.size(); ++c)
    h += (c ? "," : "") + t.columns[c];
  return h + '\n';
}
std::string csv_rows(const EventTable& t) {
  const std::size_t nc = t.columns.size();
  std::string block;
  for (std::size_t r = 0; r + nc <= t.rows.size(); r += nc) {
    for (std::size_t c = 0; c < nc; ++c)
      block += fmt::format("{}{:.10g}", c ? "," : "", t.rows[r + c]);
    block += '\n';
  }
  return block;
}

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

void OutputWriter::lock_folder() {
  if (!lock_) lock_ = std::make_unique<DirectoryLock>(dir_); // creates the folder
}

void OutputWriter::on_start(const Scheduler& s) {
  wall_start_ = now_s();
  first_step_ = s.completed_steps();
  lock_folder();
  {
    struct stat st {};
    if (::stat(dir_.c_str(), &st) != 0)
      throw IoError(fmt::format("cannot stat '{}': {}", dir_, std::strerror(errno)));
    dir_id_ = {std::uint64_t(st.st_dev), std::uint64_t(st.st_ino)};
  }
  remove_stale_temporaries(dir_); // of killed runs; never of a live process
  write_file_atomic(dir_ + "/scene.yaml", to_yaml(scene_));
  if (scene_.output.snapshot_interval > 0) make_directories(dir_ + "/snapshots");
  // A continued run appends to the files restore() cut back; a new one (also one started
  // from another run's checkpoint) starts them.
  const bool append = s.completed_steps() > 0 && !fresh_;
  if (prepare_) start_contact(s, append);
  if (scene_.output.timeseries_interval > 0) {
    csv_.open(dir_ + "/timeseries.csv", append);
    if (!append) write_row(s);
  }
  if (scene_.output.snapshot_interval > 0 && !append) write_snapshot(s);
}

void OutputWriter::start_contact(const Scheduler& s, bool continued) {
  if (scene_.output.timeseries_interval <= 0)
    throw ConfigError("output.timeseries_interval", "0", "> 0", "dt",
                      "study.prepare watches the contact at the timeseries rows");
  Observables obs;
  observe_all(s.system(), s.completed_steps(), obs);
  criteria_ = contact_criteria(scene_, *registry_, obs.names());
  criteria_column_.clear();
  for (const auto& c : criteria_)
    criteria_column_.push_back(std::size_t(
        std::find(obs.names().begin(), obs.names().end(), c.name) - obs.names().begin()));
  prepare_series_.assign(criteria_.size(), {});
  prepare_steps_.clear();
  // One row per interval: no allocation at the rows of the run.
  const auto rows = std::size_t(scene_.run.steps / scene_.output.timeseries_interval + 2);
  prepare_steps_.reserve(rows);
  for (auto& v : prepare_series_)
    v.reserve(rows);
  if (continued) { // the rows before the restart, from the file restore() cut back
    std::vector<std::string> names = {"step"};
    for (const auto& c : criteria_)
      names.push_back(c.name);
    const auto cols = read_csv_columns(dir_ + "/timeseries.csv", names);
    prepare_steps_ = cols[0];
    for (std::size_t i = 0; i < criteria_.size(); ++i)
      prepare_series_[i] = cols[i + 1];
  }
}

void OutputWriter::record_contact() {
  prepare_steps_.push_back(obs_.values()[0]); // "step"
  for (std::size_t i = 0; i < criteria_.size(); ++i)
    prepare_series_[i].push_back(obs_.values()[criteria_column_[i]]);
  contact_ = check_contact(prepare_steps_, prepare_series_, criteria_, prepare_window_,
                           prepare_tolerance_, steps_per_1e5_);
}

void OutputWriter::start_from(Scheduler& s, const std::string& path, const Registry& registry) {
  lock_folder();
  const std::string bytes = read_file(path);
  const CheckpointFile file = decode_checkpoint(bytes, path);
  require_compatible_scene(file, scene_, registry, path);
  if (scene_.run.steps <= file.step)
    throw ConfigError("run.steps", std::to_string(scene_.run.steps),
                      fmt::format("> {} (the step of the checkpoint '{}')", file.step, path), "dt",
                      "a run started from a checkpoint goes on from its step and ends at "
                      "run.steps; nothing would be left to run (--steps counts from step 0)");
  StateReader r(file.payload, path);
  s.start_from_state(r);
  if (s.completed_steps() != file.step)
    r.fail(fmt::format("header step {} but scheduler step {}", file.step, s.completed_steps()));
  r.section("outputs"); // the other run's files: not this run's business
  fresh_ = true;
  from_path_ = path;
  from_step_ = file.step;
}

void OutputWriter::enable_study(const Registry& registry) {
  if (!scene_.study) return;
  const ParamSet& st = scene_.study->params;
  const StudyGeometry g = study_geometry(scene_, registry);
  study_.on = true;
  study_.capsule = st.text("capsule");
  study_.substrate = st.text("substrate");
  study_.profile_step = st.integer("profile_step");
  study_.profile_x = st.real("profile_x");
  study_.floor_z = g.floor;
  study_.gamma_R = g.shear_rate * g.radius;
  study_.gamma0_R = st.real("gamma_dot_0") * g.radius * g.compression;
  study_.compression = g.compression;
  study_.rule.start_step = g.wall_start_step;
  study_.rule.window = st.integer("regime_window");
  study_.rule.moving_velocity = st.real("regime_velocity") * study_.gamma_R;
  study_.rule.min_displacement = st.real("regime_displacement");
  study_.rule.noise_factor = st.real("regime_noise");
  study_.quantities = study_report(scene_, registry);
  prepare_ = st.boolean("prepare");
  registry_ = &registry;
  prepare_window_ = double(st.integer("prepare_window"));
  prepare_tolerance_ = st.real("prepare_tolerance");
  steps_per_1e5_ = 1e5 / g.compression;
}

// v_fluid(z): mean x-velocity over y of the fluid column at x = profile_x (fluid cells only);
// v_caps(z): mean x-velocity of the capsule's nodes with z in [k - 1/2, k + 1/2) (paper Fig. 4).
void OutputWriter::write_profiles(const Scheduler& s) const {
  const System& sys = s.system();
  if (!sys.fluid) return;
  const GridExtent e = sys.fluid->extent();
  const FluidFields f = sys.fluid->fields();
  int ix = int(std::lround(study_.profile_x)) % e.nx;
  if (ix < 0) ix += e.nx;
  std::vector<double> vf(std::size_t(e.nz), 0.0), vc(std::size_t(e.nz), 0.0);
  std::vector<int> nf(std::size_t(e.nz), 0), nc(std::size_t(e.nz), 0);
  for (int z = 0; z < e.nz; ++z)
    for (int y = 0; y < e.ny; ++y) {
      const auto c = std::size_t(e.index(ix, y, z));
      if (f.flags[c] != cell_fluid) continue;
      vf[std::size_t(z)] += f.ux[c];
      ++nf[std::size_t(z)];
    }
  if (const ElasticBody* cap = sys.body(study_.capsule)) {
    const NodeSet& n = cap->nodes();
    for (std::size_t i = 0; i < n.size(); ++i) {
      const long k = std::lround(std::floor(n.z[i] + 0.5));
      if (k < 0 || k >= e.nz) continue;
      vc[std::size_t(k)] += n.vx[i];
      ++nc[std::size_t(k)];
    }
  }
  std::string t = "z [dx],height [dx],v_fluid [dx/dt],fluid_cells [1],v_caps [dx/dt],"
                  "capsule_nodes [1]\n";
  for (int z = 0; z < e.nz; ++z) {
    const auto k = std::size_t(z);
    t += fmt::format("{},{:.10g},{},{},{},{}\n", z, double(z) - study_.floor_z,
                     nf[k] ? fmt::format("{:.10g}", vf[k] / nf[k]) : std::string("nan"), nf[k],
                     nc[k] ? fmt::format("{:.10g}", vc[k] / nc[k]) : std::string("nan"), nc[k]);
  }
  write_file_atomic(dir_ + "/profiles.csv", t);
}

// The adhesion models' state (Bell: each bond's position and w_r, paper Fig. 8) as
// <instance>.<stream>.csv, written whole (one time: study.profile_step).
void OutputWriter::write_adhesion_state(const Scheduler& s) const {
  const System& sys = s.system();
  EventTable table;
  for (std::size_t i = 0; i < sys.adhesion.size(); ++i) {
    sys.adhesion[i]->snapshot(table);
    if (table.columns.empty()) continue;
    write_file_atomic(event_path(s, i, table.stream), csv_header(table) + csv_rows(table));
  }
}

void OutputWriter::on_step(const Scheduler& s) {
  const std::int64_t n = s.completed_steps();
  if (study_.on && study_.profile_step > 0 && n == study_.profile_step) {
    write_profiles(s);
    write_adhesion_state(s);
  }
  if (scene_.output.timeseries_interval > 0 && n % scene_.output.timeseries_interval == 0) {
    write_row(s);
    write_events(s);
  }
  if (scene_.output.snapshot_interval > 0 && n % scene_.output.snapshot_interval == 0)
    write_snapshot(s);
  // Last, so that the checkpoint records the files with this step's rows in them.
  if (scene_.output.checkpoint_interval > 0 && n % scene_.output.checkpoint_interval == 0)
    write_checkpoint(s);
}

void OutputWriter::on_finish(const Scheduler& s) {
  write_events(s);
  verify_files();
  // A preparation that converged stopped early by design: it is complete.
  const bool interrupted = s.stopped_early() && !contact_.converged;
  if (interrupted || scene_.output.checkpoint_final || prepare_) write_checkpoint(s);
  write_summary(s, interrupted
                       ? fmt::format("interrupted (signal {}) at step {}; checkpoint written",
                                     stop_signal(), s.completed_steps())
                       : "completed");
}

bool OutputWriter::stop_requested() const {
  return stop_signal() != 0 || contact_.converged;
}

std::string OutputWriter::event_path(const Scheduler& s, std::size_t i,
                                     const std::string& stream) const {
  return dir_ + "/" + s.system().adhesion_names[i] + "." + stream + ".csv";
}

namespace {
std::uint64_t size_of(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : std::uint64_t(n);
}
std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}
std::string from_bytes(const std::vector<std::uint8_t>& b) {
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}
} // namespace

std::vector<std::vector<double>> read_csv_columns(const std::string& path,
                                                  const std::vector<std::string>& names) {
  std::vector<std::vector<double>> out(names.size());
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return out;
  std::vector<int> index(names.size(), -1);
  {
    std::stringstream ss(line);
    std::string cell;
    for (int c = 0; std::getline(ss, cell, ','); ++c) {
      const std::string name = cell.substr(0, cell.find(" ["));
      for (std::size_t i = 0; i < names.size(); ++i)
        if (name == names[i]) index[i] = c;
    }
  }
  for (int i : index)
    if (i < 0) return std::vector<std::vector<double>>(names.size());
  std::vector<double> row;
  while (std::getline(in, line)) {
    row.clear();
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ','))
      row.push_back(std::strtod(cell.c_str(), nullptr));
    for (std::size_t i = 0; i < names.size(); ++i)
      out[i].push_back(std::size_t(index[i]) < row.size() ? row[std::size_t(index[i])] : NAN);
  }
  return out;
}

namespace {
// `step`, `com_x`: the capsule's centre at the end of the run (the last timeseries row is
// earlier when the interval does not divide the run: it is appended to the rows then).
nlohmann::json study_summary(const StudyOutputs& st, const std::string& dir, bool completed,
                             double step, double com_x) {
  using nlohmann::json;
  json j = json::object();
  json q = json::object();
  for (const auto& x : st.quantities)
    q[x.name] = {{"value", std::isfinite(x.value) ? json(x.value) : json(nullptr)},
                 {"unit", x.unit},
                 {"meaning", x.meaning}};
  j["quantities"] = q;
  j["capsule"] = st.capsule;
  j["floor_z"] = st.floor_z;
  auto cols = read_csv_columns(dir + "/timeseries.csv", {"step", st.capsule + ".com_x"});
  if (!cols[0].empty() && cols[0].back() < step && std::isfinite(com_x)) {
    cols[0].push_back(step);
    cols[1].push_back(com_x);
  }
  if (cols[0].empty()) {
    j["regime"] = "undetermined";
    j["regime_reason"] = "timeseries.csv has no rows with " + st.capsule + ".com_x";
    return j;
  }
  const RegimeResult r = classify_regime(cols[0], cols[1], st.rule);
  j["regime"] = completed ? r.regime : "undetermined";
  j["regime_reason"] = completed ? r.reason : "the run did not complete: " + r.reason;
  j["mean_velocity"] = r.mean_velocity;
  j["mean_velocity_unit"] = "dx/dt, over the last three quarters of the run";
  j["mean_velocity_gamma0_R"] = st.gamma0_R > 0 ? json(r.mean_velocity / st.gamma0_R) : json();
  j["mean_velocity_gamma_R"] = st.gamma_R > 0 ? json(r.mean_velocity / st.gamma_R) : json();
  // What the label rests on: the fitted velocity over the stretch it is about, its standard
  // error and the run's resolution (docs/study.md, "Creep and resolution").
  const CreepEstimate c = estimate_creep(cols[0], cols[1], st.rule, r, st.gamma_R, st.compression);
  const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  const auto in_gR = [&](double v) { return st.gamma_R > 0 ? num(v / st.gamma_R) : json(); };
  j["regime_label"] = completed ? c.label : "undetermined (the run did not complete)";
  j["creep"] = {{"from_step", c.from_step},
                {"to_step", c.to_step},
                {"rows", c.rows},
                {"block_rows", c.block},
                {"velocity", num(c.velocity)},
                {"velocity_se", num(c.se)},
                {"velocity_gamma_R", in_gR(c.velocity)},
                {"velocity_se_gamma_R", in_gR(c.se)},
                {"resolution", num(c.resolution)},
                {"resolution_gamma_R", in_gR(c.resolution)},
                {"resolved", c.resolved},
                {"displacement_2e6", num(c.displacement_2e6)},
                {"resolution_2e6", num(c.resolution_2e6)},
                {"unit", "dx/dt (velocity), dx (displacement over the paper's 2e6 steps at s = "
                         "1); resolution = 3 standard errors of the fitted slope"}};
  {
    const std::string& cap = st.capsule;
    const auto w = read_csv_columns(dir + "/timeseries.csv",
                                    {"step", cap + ".omega_y", cap + ".r_mean", cap + ".vcom_x"});
    const double t0 = cols[0].front(), t1 = cols[0].back();
    j["slip_ratio"] = w[0].empty()
                          ? json(nullptr)
                          : num(slip_ratio(w[0], w[1], w[2], w[3], t0 + 0.25 * (t1 - t0), t1));
    j["slip_ratio_meaning"] = "mean(omega_y r_mean) / mean(vcom_x) over the rows of the last "
                              "three quarters of the run (1: rolling without slip, 0: sliding)";
  }
  j["regime_rule"] = {
      {"start_step", st.rule.start_step},           {"window", st.rule.window},
      {"moving_velocity", st.rule.moving_velocity}, {"min_displacement", st.rule.min_displacement},
      {"noise_factor", st.rule.noise_factor},       {"windows", r.windows},
      {"moving_windows", r.moving_windows},         {"stops", r.stops},
      {"first_moving_step", r.first_moving_step}};
  return j;
}
} // namespace

void OutputWriter::verify_files() const {
  if (dir_id_.second != 0) {
    struct stat st {};
    if (::stat(dir_.c_str(), &st) != 0)
      throw IoError(fmt::format("the output folder '{}' was removed during the run", dir_));
    if (std::pair(std::uint64_t(st.st_dev), std::uint64_t(st.st_ino)) != dir_id_)
      throw IoError(fmt::format("the output folder '{}' was replaced during the run", dir_));
  }
  csv_.verify();
  for (const auto& f : event_files_)
    f.verify();
}

// The payload: the scheduler's archive, then section "outputs" with what restore() needs to
// continue the files: their lengths and CRC-32s, the event stream names, the .pvd entries.
std::string OutputWriter::checkpoint_bytes(const Scheduler& s) {
  verify_files(); // the record is of the files this run wrote, as it wrote them
  StateWriter w;
  s.save_state(w);
  w.section("outputs");
  w.put_value<std::uint64_t>("timeseries_bytes", csv_.is_open() ? csv_.size() : 0);
  w.put_value<std::uint32_t>("timeseries_crc", csv_.is_open() ? csv_.crc() : 0);
  const auto& sys = s.system();
  event_streams_.resize(sys.adhesion.size());
  event_files_.resize(sys.adhesion.size());
  for (std::size_t i = 0; i < sys.adhesion.size(); ++i) {
    const std::string& stream = event_streams_[i];
    w.put("event_stream", as_bytes(stream));
    std::uint64_t bytes = 0;
    std::uint32_t crc = 0;
    if (event_files_[i].is_open()) {
      bytes = event_files_[i].size();
      crc = event_files_[i].crc();
    } else if (!stream.empty()) { // continued from a checkpoint, no event since
      bytes = restored_event_bytes_.at(i);
      crc = restored_event_crc_.at(i);
    }
    w.put_value<std::uint64_t>("event_bytes", bytes);
    w.put_value<std::uint32_t>("event_crc", crc);
  }
  std::vector<double> times;
  std::string parts, files;
  for (const auto& e : pvd_.entries()) {
    times.push_back(e.time);
    parts += e.part + '\n';
    files += e.file + '\n';
  }
  w.put("pvd_times", times);
  w.put("pvd_parts", as_bytes(parts));
  w.put("pvd_files", as_bytes(files));
  std::string cols;
  for (const auto& c : columns_)
    cols += c + '\n';
  w.put("timeseries_columns", as_bytes(cols));
  return encode_checkpoint(scene_, s.completed_steps(), w.bytes());
}

void OutputWriter::write_checkpoint(const Scheduler& s) {
  s.check_state();                                 // a checkpoint is always of a valid state
  if (dir_id_.second == 0) make_directories(dir_); // (called before on_start)
  write_file_atomic(checkpoint_path(), checkpoint_bytes(s));
}

void OutputWriter::restore(Scheduler& s, const std::string& path) {
  restore_bytes(s, read_file(path), path);
}

void OutputWriter::restore_bytes(Scheduler& s, std::string_view bytes, const std::string& path,
                                 bool verify_checksum) {
  lock_folder(); // before the appended files are looked at and cut
  const CheckpointFile file = decode_checkpoint(bytes, path, verify_checksum);
  require_same_scene(file, scene_, path);
  StateReader r(file.payload, path);
  s.load_state(r);
  if (s.completed_steps() != file.step)
    r.fail(fmt::format("header step {} but scheduler step {}", file.step, s.completed_steps()));
  r.section("outputs");
  const auto ts_bytes = r.get_value<std::uint64_t>("timeseries_bytes");
  const auto ts_crc = r.get_value<std::uint32_t>("timeseries_crc");
  const auto& sys = s.system();
  struct Recorded {
    std::string stream;
    std::uint64_t bytes;
    std::uint32_t crc;
  };
  std::vector<Recorded> events;
  for (std::size_t i = 0; i < sys.adhesion.size(); ++i) {
    std::vector<std::uint8_t> name;
    r.get_resize("event_stream", name, 64);
    const auto n = r.get_value<std::uint64_t>("event_bytes");
    const auto c = r.get_value<std::uint32_t>("event_crc");
    events.push_back({from_bytes(name), n, c});
  }
  std::vector<double> times;
  std::vector<std::uint8_t> parts, files;
  r.get_resize("pvd_times", times, std::size_t(1) << 24);
  r.get_resize("pvd_parts", parts, std::size_t(1) << 30);
  r.get_resize("pvd_files", files, std::size_t(1) << 30);
  std::vector<std::uint8_t> cols;
  r.get_resize("timeseries_columns", cols, std::size_t(1) << 24);
  r.expect_end();
  // The appended files must be those the checkpoint recorded (length and CRC-32 of their
  // first bytes); then they are cut back to that length.
  if (ts_bytes == 0 && !cols.empty() && scene_.output.timeseries_interval > 0)
    throw CheckpointError(fmt::format(
        "'{}/timeseries.csv' is recorded with 0 bytes though the run that wrote the checkpoint "
        "wrote its header: the checkpoint is of a run whose outputs were lost",
        dir_));
  auto cut = [&](const std::string& f, std::uint64_t n, std::uint32_t crc) {
    const std::uint64_t have = size_of(f);
    if (have < n)
      throw CheckpointError(fmt::format(
          "'{}' has {} bytes, {} at the checkpoint: the outputs of this run were lost or "
          "replaced; restart into the folder the checkpoint came from",
          f, have, n));
    if (n > 0 && file_crc32(f, n) != crc)
      throw CheckpointError(fmt::format(
          "the first {} bytes of '{}' are not those the checkpoint recorded (CRC-32 {:08x}, "
          "the file has {:08x}): the outputs were replaced or edited; restart into the folder "
          "the checkpoint came from, with its files as the run wrote them",
          n, f, crc, file_crc32(f, n)));
    std::error_code ec;
    if (n == 0)
      std::filesystem::remove(f, ec);
    else
      std::filesystem::resize_file(f, n, ec);
    if (ec) throw IoError(fmt::format("cannot truncate '{}': {}", f, ec.message()));
  };
  if (scene_.output.timeseries_interval > 0) cut(dir_ + "/timeseries.csv", ts_bytes, ts_crc);
  event_streams_.assign(sys.adhesion.size(), std::string());
  restored_event_bytes_.assign(sys.adhesion.size(), 0);
  restored_event_crc_.assign(sys.adhesion.size(), 0);
  for (std::size_t i = 0; i < events.size(); ++i) {
    event_streams_[i] = events[i].stream;
    restored_event_bytes_[i] = events[i].bytes;
    restored_event_crc_[i] = events[i].crc;
    if (!events[i].stream.empty())
      cut(event_path(s, i, events[i].stream), events[i].bytes, events[i].crc);
  }
  pvd_.clear();
  std::istringstream ps(from_bytes(parts)), fs(from_bytes(files));
  for (double t : times) {
    std::string part, f;
    if (!std::getline(ps, part) || !std::getline(fs, f))
      r.fail("the snapshot index lists fewer names than times");
    pvd_.add(t, part, f);
  }
  // The columns of the continued timeseries: those of the header already in the file. (Not
  // from observe(): a module may count "per interval" in it, and an extra call would move
  // its interval boundary.)
  columns_.clear();
  std::istringstream cs(from_bytes(cols));
  for (std::string c; std::getline(cs, c);)
    columns_.push_back(c);
}

void OutputWriter::record_failure(const Scheduler& s, const std::exception& e, const Log& log) {
  if (!lock_) return; // the folder is not ours (another run holds it): nothing to record there
  // An I/O failure (a full disk, a removed folder) is not answered with more writes of the
  // size of a snapshot onto the disk that caused it.
  if (!dynamic_cast<const IoError*>(&e)) {
    try {
      write_failure(s, e.what());
    } catch (const std::exception& f) {
      log.warn(std::string("could not write the failure snapshot: ") + f.what());
    }
  }
  try {
    write_summary(s, std::string("failed: ") + e.what());
  } catch (const std::exception& f) {
    log.warn(std::string("could not write summary.json: ") + f.what());
  }
}

void OutputWriter::write_failure(const Scheduler& s, const std::string& what) {
  const std::string folder = dir_ + "/failure";
  make_directories(folder);
  write_file_atomic(folder + "/error.txt", fmt::format("step {}\n{}\n", s.completed_steps(), what));
  write_snapshot_files(s, "failure", nullptr);
  StateWriter w;
  s.save_state(w);
  write_file_atomic(folder + "/state.ckpt",
                    encode_checkpoint(scene_, s.completed_steps(), w.bytes()));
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
    csv_.write(header + '\n');
  }
  CAPSIM_CHECK(obs_.names().size() == columns_.size(), "observable columns changed during a run");
  std::string row;
  for (std::size_t i = 0; i < obs_.values().size(); ++i)
    row += fmt::format("{}{:.10g}", i ? "," : "", obs_.values()[i]);
  csv_.write(row + '\n');
  if (prepare_) record_contact();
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
    AppendFile& f = event_files_[i];
    if (!f.is_open()) {
      const std::string path = event_path(s, i, t.stream);
      // A continued run appends to the file restore() cut back; a new one starts it.
      const bool append = first_step_ > 0 && !fresh_ && size_of(path) > 0;
      f.open(path, append);
      if (event_streams_.size() < sys.adhesion.size()) event_streams_.resize(sys.adhesion.size());
      event_streams_[i] = t.stream;
      if (!append) f.write(csv_header(t));
    }
    f.write(csv_rows(t));
  }
}

void OutputWriter::write_snapshot(const Scheduler& s) {
  write_snapshot_files(s, "snapshots", &pvd_);
  write_file_atomic(dir_ + "/snapshots.pvd", pvd_.str());
}

void OutputWriter::write_snapshot_files(const Scheduler& s, const std::string& folder,
                                        PvdIndex* index) {
  const auto& sys = s.system();
  const std::int64_t n = s.completed_steps();
  if (sys.fluid) {
    const std::string f = fmt::format("{}/fluid_{:010d}.vti", folder, n);
    write_file_atomic(dir_ + "/" + f, vti_fluid(*sys.fluid));
    if (index) index->add(double(n), "fluid", f);
  }
  // Bodies are shown in the fluid's periodic box (x and y), where the .vti puts the fluid.
  PeriodicBox box;
  if (sys.fluid) box = {double(sys.fluid->extent().nx), double(sys.fluid->extent().ny)};
  for (const auto& b : sys.bodies) {
    const std::string f = fmt::format("{}/{}_{:010d}.vtp", folder, b->name(), n);
    write_file_atomic(dir_ + "/" + f, vtp_body(*b, box));
    if (index) index->add(double(n), b->name(), f);
  }
}

void OutputWriter::write_summary(const Scheduler& s, const std::string& status) const {
  using nlohmann::json;
  const auto& sys = s.system();
  json j;
  j["status"] = status;
  j["source"] = scene_.source;
  j["steps"] = s.completed_steps();
  j["first_step"] = first_step_; // > 0: this segment continued a checkpoint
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
                {"viscosity_m2_s", sys.units.nu()},
                // Raw values hold this compression; every physical figure here (the time
                // column, the groups' [Pa], [1/s], [K]) is the uncompressed s = 1 value.
                {"time_compression", sys.units.compression()}};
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
  json fin = json::object(), fin_units = json::object();
  for (std::size_t i = 0; i < obs.names().size(); ++i) {
    const double v = obs.values()[i];
    fin[obs.names()[i]] = std::isfinite(v) ? json(v) : json(nullptr);
    fin_units[obs.names()[i]] = obs.units()[i];
  }
  j["final"] = fin;
  j["final_units"] = fin_units; // the unit of each "final" value ("dx", "dt", "s", "1", ...)
  if (study_.on) {
    const auto x = fin.find(study_.capsule + ".com_x");
    j["study"] = study_summary(study_, dir_, status == "completed", double(s.completed_steps()),
                               x != fin.end() && x->is_number() ? x->get<double>() : NAN);
    regime_label_ = j["study"].value("regime_label", std::string());
    if (prepare_) {
      json checks = json::array();
      const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
      for (const auto& c : contact_.checks)
        checks.push_back({{"observable", c.name},
                          {"mean", num(c.mean)},
                          {"change_per_1e5", num(c.change)},
                          {"change_se_per_1e5", num(c.se)},
                          {"relative", num(c.relative)},
                          {"held", c.held}});
      j["study"]["prepare"] = {
          {"converged", contact_.converged},
          {"step", contact_.step},
          {"window", prepare_window_},
          {"tolerance", prepare_tolerance_},
          {"reason", contact_.reason},
          {"criteria", checks},
          {"meaning", "each observable's least-squares slope over the last window, per 1e5 "
                      "steps at s = 1; it held when |change| + 2 se <= tolerance x |mean| "
                      "(com_z: the height above the floor)"}};
    }
  }
  if (fresh_) j["started_from"] = {{"checkpoint", from_path_}, {"step", from_step_}};
  write_file_atomic(dir_ + "/summary.json", j.dump(2) + "\n");
}

namespace {
/// A name a run writes into its output folder (output.hpp), temporaries of atomic writes too.
bool is_run_output(const std::string& name, bool directory) {
  if (directory) return name == "snapshots" || name == "failure" || name == "figures";
  static const char* const files[] = {"scene.yaml", "summary.json", "checkpoint.ckpt",
                                      "snapshots.pvd"};
  for (const char* f : files)
    if (name == f || name.rfind(std::string(f) + ".tmp.", 0) == 0) return true;
  const auto csv = name.find(".csv");
  return csv != std::string::npos &&
         (csv + 4 == name.size() || name.compare(csv + 4, 5, ".tmp.") == 0);
}
} // namespace

OutputFolder inspect_output_folder(const std::string& dir) {
  namespace fs = std::filesystem;
  OutputFolder f;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return f;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name == "capsim.lock") continue; // the folder's lock (a run's own, or a dead one's)
    (is_run_output(name, it->is_directory(ec)) ? f.outputs : f.others).push_back(name);
  }
  if (ec) throw IoError(fmt::format("cannot list '{}': {}", dir, ec.message()));
  std::sort(f.outputs.begin(), f.outputs.end());
  std::sort(f.others.begin(), f.others.end());
  return f;
}

void clear_run_outputs(const std::string& dir) {
  namespace fs = std::filesystem;
  for (const auto& name : inspect_output_folder(dir).outputs) {
    std::error_code ec;
    fs::remove_all(fs::path(dir) / name, ec);
    if (ec) throw IoError(fmt::format("cannot remove '{}/{}': {}", dir, name, ec.message()));
  }
}

} // namespace capsim::io
