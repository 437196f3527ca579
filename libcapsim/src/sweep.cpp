// Parameter sweeps: parsing, expansion, run-folder bookkeeping, aggregation, Slurm script.
// yaml-cpp reads the sweep file; nlohmann_json reads the runs' summary.json.
#include <capsim/core/error.hpp>
#include <capsim/core/params.hpp>
#include <capsim/core/scene.hpp>
#include <capsim/io/checkpoint.hpp>
#include <capsim/io/files.hpp>
#include <capsim/io/sweep.hpp>

#include <yaml-cpp/yaml.h>

#include "yaml_util.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace capsim::io {

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kSweepKeys = {"scene", "out",  "workers", "replicas",   "seed",
                                             "set",   "grid", "list",    "observables"};
constexpr int kMaxWorkers = 1024;
constexpr std::int64_t kMaxReplicas = 100000;
constexpr std::size_t kMaxRuns = 1000000;
constexpr std::size_t kMaxSweepBytes = 4u << 20;

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (const auto& x : v)
    s += (s.empty() ? "" : sep) + x;
  return s;
}

using detail::describe;
using detail::suggest_in;

/// Keys of a mapping in the order written; duplicates and non-scalar keys refused.
std::vector<std::string> map_keys(const YAML::Node& n, const std::string& path) {
  std::vector<std::string> keys;
  std::set<std::string> seen;
  for (const auto& kv : n) {
    if (!kv.first.IsScalar())
      throw ConfigError(path, describe(kv.first), "a plain key", "",
                        "mapping keys must be scalars");
    const std::string k = kv.first.Scalar();
    if (!seen.insert(k).second)
      throw ConfigError(path.empty() ? k : path + "." + k, "", "each key once", "",
                        "duplicate key");
    keys.push_back(k);
  }
  return keys;
}

/// A grid or list value as override text: a scalar or a flow list of scalars (a Vec3).
std::string value_text(const YAML::Node& n, const std::string& path) {
  if (n.IsScalar()) {
    if (n.Scalar().empty())
      throw ConfigError(path, "(empty)", "a scalar or a list of scalars", "", "empty value");
    YAML::Emitter e;
    e << n;
    return e.c_str();
  }
  if (n.IsSequence()) {
    for (const auto& x : n)
      if (!x.IsScalar())
        throw ConfigError(path, describe(n), "a scalar or a list of scalars", "", "wrong type");
    YAML::Emitter e;
    e << YAML::Flow << n;
    return e.c_str();
  }
  throw ConfigError(path, describe(n), "a scalar or a list of scalars", "", "wrong type");
}

/// A swept or common override key: a dotted scene path the sweep does not own itself.
void check_sweep_key(const std::string& key, const std::string& path) {
  bool ok = !key.empty() && key.find('=') == std::string::npos && key.front() != '.' &&
            key.back() != '.' && key.find("..") == std::string::npos;
  if (!ok)
    throw ConfigError(path, "'" + key + "'", "a scene key path such as fluid.tau", "", "bad key");
  if (key == "run.seed")
    throw ConfigError(path, "'" + key + "'", "a key other than run.seed", "",
                      "the sweep sets run.seed = seed + replica; use 'seed' and 'replicas'");
  if (key == "output.dir")
    throw ConfigError(path, "'" + key + "'", "a key other than output.dir", "",
                      "the sweep puts every run into <out>/runs/<id>");
}

std::int64_t integer_of(const YAML::Node& n, const std::string& path, std::int64_t lo,
                        std::int64_t hi) {
  long long v = 0;
  bool ok = n.IsScalar();
  if (ok) {
    try {
      v = n.as<long long>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok)
    throw ConfigError(path, describe(n), fmt::format("[{}, {}]", lo, hi), "",
                      "expected an integer");
  if (v < lo || v > hi)
    throw ConfigError(path, describe(n), fmt::format("[{}, {}]", lo, hi), "", "out of range");
  return v;
}

std::string text_of(const YAML::Node& n, const std::string& path, const std::string& what) {
  if (!n.IsScalar() || n.Scalar().empty())
    throw ConfigError(path, describe(n), what, "", "expected a non-empty string");
  return n.Scalar();
}

std::vector<std::string> string_list(const YAML::Node& n, const std::string& path,
                                     const std::string& what) {
  std::vector<std::string> v;
  if (!n || n.IsNull()) return v;
  if (!n.IsSequence()) throw ConfigError(path, describe(n), "a list of " + what, "", "wrong type");
  for (std::size_t i = 0; i < n.size(); ++i)
    v.push_back(text_of(n[i], fmt::format("{}[{}]", path, i), what));
  return v;
}

void check_depth(const YAML::Node& n, int depth, const std::string& path) {
  if (depth > 16)
    throw ConfigError(path.empty() ? "(sweep)" : path, "", "at most 16 levels", "",
                      "YAML nested too deeply");
  if (n.IsMap())
    for (const auto& kv : n)
      check_depth(kv.second, depth + 1, path);
  else if (n.IsSequence())
    for (const auto& x : n)
      check_depth(x, depth + 1, path);
}

/// Loads the scene of one point; on failure names the sweep entry that caused it.
Scene load_point(const Sweep& sw, const Registry& reg, std::size_t point,
                 const std::vector<std::string>& point_keys, const std::string& run_id,
                 const std::vector<std::string>& overrides) {
  try {
    return load_scene_file(sw.scene, reg, overrides);
  } catch (const ConfigError& e) {
    // Which entry: the common overrides alone, then the point's values one by one.
    std::string culprit = point_keys.empty() ? "set" : point_keys.back();
    std::vector<std::string> partial = sw.sets;
    bool found = false;
    try {
      (void)load_scene_file(sw.scene, reg, partial);
    } catch (const ConfigError&) {
      culprit = "set";
      found = true;
    }
    for (std::size_t k = 0; !found && k < sw.keys.size(); ++k) {
      partial.push_back(sw.keys[k] + "=" + sw.points[point][k]);
      try {
        (void)load_scene_file(sw.scene, reg, partial);
      } catch (const ConfigError&) {
        culprit = point_keys[k];
        found = true;
      }
    }
    std::string sets;
    for (const auto& o : overrides)
      sets += " --set " + o;
    throw ConfigError(culprit, e.value(), e.allowed(), e.unit(),
                      fmt::format("run {} of sweep '{}': scene '{}' with{}: {}", run_id, sw.file,
                                  sw.scene, sets, e.what()));
  }
}

// The points of a grid: the cartesian product of its value lists, first key slowest.
void read_grid(const YAML::Node& grid, Sweep& sw, std::vector<std::string>& point_keys) {
  if (!grid.IsMap() || grid.size() == 0)
    throw ConfigError("grid", describe(grid), "a mapping key: [values...]", "",
                      grid.IsMap() ? "empty grid" : "wrong type");
  sw.keys = map_keys(grid, "grid");
  std::vector<std::vector<std::string>> values;
  for (const auto& k : sw.keys) {
    const std::string path = "grid." + k;
    check_sweep_key(k, path);
    point_keys.push_back(path);
    const YAML::Node v = grid[k];
    if (!v.IsSequence() || v.size() == 0)
      throw ConfigError(path, describe(v), "a non-empty list of values", "",
                        v.IsSequence() ? "empty list of values" : "wrong type");
    std::vector<std::string> texts;
    for (std::size_t i = 0; i < v.size(); ++i) {
      texts.push_back(value_text(v[i], fmt::format("{}[{}]", path, i)));
      if (std::find(texts.begin(), texts.end() - 1, texts.back()) != texts.end() - 1)
        throw ConfigError(fmt::format("{}[{}]", path, i), texts.back(), "each value once", "",
                          "duplicate value");
    }
    values.push_back(std::move(texts));
  }
  std::size_t n = 1;
  for (const auto& v : values) {
    if (n > kMaxRuns / v.size())
      throw ConfigError("grid", "", fmt::format("at most {} runs", kMaxRuns), "", "grid too large");
    n *= v.size();
  }
  for (std::size_t p = 0; p < n; ++p) {
    std::vector<std::string> pt(values.size());
    std::size_t rest = p;
    for (std::size_t k = values.size(); k-- > 0;) {
      pt[k] = values[k][rest % values[k].size()];
      rest /= values[k].size();
    }
    sw.points.push_back(std::move(pt));
  }
}

// The points of a list: one mapping per point, every item setting the same keys.
void read_list(const YAML::Node& list, Sweep& sw, std::vector<std::string>& point_keys) {
  if (!list.IsSequence() || list.size() == 0)
    throw ConfigError("list", describe(list), "a non-empty list of mappings key: value", "",
                      list.IsSequence() ? "empty list" : "wrong type");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = fmt::format("list[{}]", i);
    const YAML::Node item = list[i];
    if (!item.IsMap() || item.size() == 0)
      throw ConfigError(path, describe(item), "a non-empty mapping key: value", "", "wrong type");
    const auto ks = map_keys(item, path);
    if (i == 0) {
      sw.keys = ks;
      for (const auto& k : ks) {
        check_sweep_key(k, path + "." + k);
        point_keys.push_back("list." + k);
      }
    } else {
      std::set<std::string> a(sw.keys.begin(), sw.keys.end()), b(ks.begin(), ks.end());
      if (a != b)
        throw ConfigError(path, "keys " + join(ks, ", "),
                          "the keys of list[0]: " + join(sw.keys, ", "), "",
                          "every list item sets the same keys");
    }
    std::vector<std::string> pt;
    for (const auto& k : sw.keys)
      pt.push_back(value_text(item[k], path + "." + k));
    if (std::find(sw.points.begin(), sw.points.end(), pt) != sw.points.end())
      throw ConfigError(path, "", "each point once", "", "duplicate point");
    sw.points.push_back(std::move(pt));
  }
}

// The runs: each point times its replicas; the scene of each point is loaded and checked.
void expand_runs(Sweep& sw, const Registry& reg, const std::vector<std::string>& point_keys) {
  // The replicas differ only in run.seed, whose range from_yaml checked.
  const std::size_t n_runs = sw.points.size() * std::size_t(sw.replicas);
  const std::size_t width = std::max<std::size_t>(4, std::to_string(n_runs - 1).size());
  for (std::size_t p = 0; p < sw.points.size(); ++p) {
    std::vector<std::string> ov = sw.sets;
    for (std::size_t k = 0; k < sw.keys.size(); ++k)
      ov.push_back(sw.keys[k] + "=" + sw.points[p][k]);
    for (int r = 0; r < sw.replicas; ++r) {
      SweepRun run;
      run.index = p * std::size_t(sw.replicas) + std::size_t(r);
      run.id = fmt::format("{:0{}d}", run.index, width);
      run.point = p;
      run.replica = r;
      run.seed = sw.seed + std::uint64_t(r);
      run.dir = sw.runs_dir() + "/" + run.id;
      run.overrides = ov;
      run.overrides.push_back(fmt::format("run.seed={}", run.seed));
      if (r == 0) {
        const Scene s = load_point(sw, reg, p, point_keys, run.id, run.overrides);
        run.threads = s.run.threads;
        run.steps = s.run.steps;
      } else {
        run.threads = sw.runs.back().threads;
        run.steps = sw.runs.back().steps;
      }
      sw.runs.push_back(std::move(run));
    }
  }
}

Sweep from_yaml(const YAML::Node& root, const std::string& file, const Registry& reg) {
  if (!root.IsMap())
    throw ConfigError(file, describe(root), "a mapping (scene, out, grid, ...)", "",
                      "not a sweep file");
  check_depth(root, 0, "");
  const auto keys = map_keys(root, "");
  for (const auto& k : keys) {
    if (std::find(kSweepKeys.begin(), kSweepKeys.end(), k) != kSweepKeys.end()) continue;
    const std::string s = suggest_in(k, kSweepKeys);
    throw ConfigError(k, "", "one of: " + join(kSweepKeys, ", "), "",
                      s.empty() ? "unknown key in sweep file"
                                : "unknown key in sweep file; did you mean '" + s + "'?");
  }
  Sweep sw;
  sw.file = file;
  if (!root["scene"]) throw ConfigError("scene", "(missing)", "a scene file", "", "required key");
  const fs::path scene = text_of(root["scene"], "scene", "a scene file");
  sw.scene = scene.is_absolute()
                 ? scene.string()
                 : (fs::path(file).parent_path() / scene).lexically_normal().string();
  if (std::error_code ec; !fs::is_regular_file(sw.scene, ec))
    throw ConfigError("scene", "'" + sw.scene + "'", "a readable scene file", "", "cannot open");
  if (!root["out"]) throw ConfigError("out", "(missing)", "an output folder", "", "required key");
  sw.out = fs::path(text_of(root["out"], "out", "an output folder")).lexically_normal().string();
  if (!sw.out.empty() && sw.out.size() > 1 && sw.out.back() == '/') sw.out.pop_back();
  if (root["workers"]) sw.workers = int(integer_of(root["workers"], "workers", 1, kMaxWorkers));
  if (root["replicas"])
    sw.replicas = int(integer_of(root["replicas"], "replicas", 1, kMaxReplicas));
  constexpr std::int64_t seed_max = std::numeric_limits<std::int64_t>::max();
  if (root["seed"]) sw.seed = std::uint64_t(integer_of(root["seed"], "seed", 0, seed_max));
  if (sw.seed > std::uint64_t(seed_max - (sw.replicas - 1)))
    throw ConfigError(
        "seed", std::to_string(sw.seed),
        fmt::format("at most {} with {} replicas", seed_max - (sw.replicas - 1), sw.replicas), "",
        "run.seed = seed + replica must fit");
  sw.sets = string_list(root["set"], "set", "key.path=value overrides");
  for (std::size_t i = 0; i < sw.sets.size(); ++i) {
    const auto eq = sw.sets[i].find('=');
    const std::string path = fmt::format("set[{}]", i);
    if (eq == std::string::npos || eq == 0)
      throw ConfigError(path, "'" + sw.sets[i] + "'", "key.path=value", "", "malformed override");
    check_sweep_key(sw.sets[i].substr(0, eq), path);
  }
  sw.observables = string_list(root["observables"], "observables", "observable names");

  // The points: a grid (cartesian product, first key slowest) or a list, or neither (one
  // point: replicas of the scene as it is).
  std::vector<std::string> point_keys; // sweep key path of each swept key, for messages
  const YAML::Node grid = root["grid"], list = root["list"];
  if (grid && list)
    throw ConfigError("list", "", "either grid or list", "", "a sweep has a grid or a list");
  if (grid)
    read_grid(grid, sw, point_keys);
  else if (list)
    read_list(list, sw, point_keys);
  else
    sw.points.emplace_back();
  for (const auto& s : sw.sets) {
    const std::string k = s.substr(0, s.find('='));
    if (std::find(sw.keys.begin(), sw.keys.end(), k) != sw.keys.end())
      throw ConfigError(grid ? "grid." + k : "list." + k, "", "a key not also in 'set'", "",
                        "swept and set at once");
  }
  if (sw.points.size() > kMaxRuns / std::size_t(sw.replicas))
    throw ConfigError("replicas", std::to_string(sw.replicas),
                      fmt::format("at most {} runs in all", kMaxRuns), "", "too many runs");

  expand_runs(sw, reg, point_keys);
  return sw;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s)
    q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csv_row(const std::vector<std::string>& cells) {
  std::string s;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) s += ',';
    s += csv_cell(cells[i]);
  }
  return s + "\n";
}

std::string number(double v) {
  return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string("nan");
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string identity_text(const SweepRun& run) {
  return join(run.overrides, "\n") + "\n";
}

/// The observable columns: the requested ones, or every name of the completed runs' "final"
/// in the order of the first run that has it.
std::vector<std::string> table_observables(const Sweep& sw, const std::vector<RunRecord>& rec) {
  if (!sw.observables.empty()) return sw.observables;
  std::vector<std::string> names;
  std::set<std::string> seen;
  for (const auto& r : rec)
    if (r.state == RunState::completed)
      for (const auto& [k, v] : r.final)
        if (seen.insert(k).second) names.push_back(k);
  return names;
}

double value_of(const RunRecord& r, const std::string& name) {
  for (const auto& [k, v] : r.final)
    if (k == name) return v;
  return std::numeric_limits<double>::quiet_NaN();
}

} // namespace

Sweep load_sweep_string(const std::string& yaml, const std::string& file,
                        const Registry& registry) {
  if (yaml.size() > kMaxSweepBytes)
    throw ConfigError(file, fmt::format("{} bytes", yaml.size()),
                      fmt::format("at most {} bytes", kMaxSweepBytes), "", "sweep file too large");
  if (yaml.find('\0') != std::string::npos)
    throw ConfigError(file, "binary data", "a YAML text file", "", "sweep file contains NUL bytes");
  // One document, within the node budget of every YAML text capsim reads (yaml_util.hpp).
  return from_yaml(detail::load_one_document(yaml, file), file, registry);
}

bool is_sweep_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || fs::file_size(path, ec) > kMaxSweepBytes) return false;
  try {
    const YAML::Node root = YAML::LoadFile(path);
    return root.IsMap() && root["scene"] && root["scene"].IsScalar();
  } catch (const YAML::Exception&) {
    return false;
  }
}

Sweep load_sweep_file(const std::string& path, const Registry& registry) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw ConfigError(path, "", "a readable sweep file", "", "cannot open");
  if (fs::file_size(path, ec) > kMaxSweepBytes)
    throw ConfigError(path, "", fmt::format("at most {} bytes", kMaxSweepBytes), "",
                      "sweep file too large");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "", "a readable sweep file", "", "cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return load_sweep_string(s.str(), path, registry);
}

void check_observables(const Sweep& sweep, const std::vector<std::string>& available) {
  for (std::size_t i = 0; i < sweep.observables.size(); ++i) {
    const std::string& o = sweep.observables[i];
    if (std::find(available.begin(), available.end(), o) != available.end()) continue;
    const std::string s = suggest_in(o, available);
    throw ConfigError(
        fmt::format("observables[{}]", i), "'" + o + "'", "one of: " + join(available, ", "), "",
        s.empty() ? "unknown observable" : "unknown observable; did you mean '" + s + "'?");
  }
}

void check_run_dirs(const Sweep& sweep) {
  for (const auto& run : sweep.runs) {
    const std::string path = run.dir + "/sweep-run.txt";
    std::error_code ec;
    if (!fs::exists(path, ec)) continue;
    const std::string have = slurp(path);
    if (have == identity_text(run)) continue;
    std::string had = have;
    std::replace(had.begin(), had.end(), '\n', ' ');
    throw ConfigError(fmt::format("run {}", run.id), "'" + had + "'",
                      "the overrides of this sweep: " + join(run.overrides, " "), "",
                      fmt::format("folder '{}' was made by a different sweep; use another "
                                  "'out' or delete the folder",
                                  run.dir));
  }
}

std::string manifest_csv(const Sweep& sweep) {
  std::vector<std::string> head = {"id", "replica", "seed"};
  head.insert(head.end(), sweep.keys.begin(), sweep.keys.end());
  head.push_back("folder");
  std::string s = csv_row(head);
  for (const auto& r : sweep.runs) {
    std::vector<std::string> row = {r.id, std::to_string(r.replica), std::to_string(r.seed)};
    row.insert(row.end(), sweep.points[r.point].begin(), sweep.points[r.point].end());
    row.push_back(r.dir);
    s += csv_row(row);
  }
  return s;
}

void write_manifest(const Sweep& sweep) {
  make_directories(sweep.out);
  write_file_atomic(sweep.manifest_path(), manifest_csv(sweep));
}

const char* to_string(RunState s) {
  switch (s) {
  case RunState::pending: return "pending";
  case RunState::completed: return "completed";
  case RunState::interrupted: return "interrupted";
  case RunState::failed: return "failed";
  }
  return "?";
}

RunRecord read_run(const SweepRun& run) {
  RunRecord r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.wall_time_s = r.step_time_s = nan;
  r.creep_gR = r.creep_se_gR = r.creep_resolution_gR = r.creep_2e6 = nan;
  std::error_code ec;
  r.has_checkpoint = fs::exists(run.dir + "/checkpoint.ckpt", ec);
  std::string summary_status;
  const std::string text = slurp(run.dir + "/summary.json");
  if (!text.empty()) {
    try {
      const auto j = nlohmann::json::parse(text);
      summary_status = j.value("status", std::string());
      if (j.contains("wall_time_s") && j["wall_time_s"].is_number())
        r.wall_time_s = j["wall_time_s"].get<double>();
      if (j.contains("step_time_s") && j["step_time_s"].is_number())
        r.step_time_s = j["step_time_s"].get<double>();
      if (j.contains("steps") && j["steps"].is_number_integer())
        r.steps = j["steps"].get<std::int64_t>();
      if (j.contains("final") && j["final"].is_object())
        for (const auto& [k, v] : j["final"].items())
          r.final.emplace_back(k, v.is_number() ? v.get<double>() : nan);
      if (j.contains("study") && j["study"].is_object()) {
        const auto& st = j["study"];
        r.regime = st.value("regime", std::string());
        if (st.contains("creep") && st["creep"].is_object()) {
          const auto& c = st["creep"];
          const auto get = [&](const char* k) {
            return c.contains(k) && c[k].is_number() ? c[k].get<double>() : nan;
          };
          r.creep_gR = get("velocity_gamma_R");
          r.creep_se_gR = get("velocity_se_gamma_R");
          r.creep_resolution_gR = get("resolution_gamma_R");
          r.creep_2e6 = get("displacement_2e6");
          if (c.contains("resolved") && c["resolved"].is_boolean())
            r.creep_resolved = c["resolved"].get<bool>() ? 1 : 0;
        }
        for (const char* k : {"mean_velocity", "mean_velocity_gamma0_R", "slip_ratio"})
          if (st.contains(k))
            r.final.emplace_back(std::string("study.") + k,
                                 st[k].is_number() ? st[k].get<double>() : nan);
      }
    } catch (const nlohmann::json::exception&) {
      summary_status = "unreadable summary.json";
    }
  }
  const std::string exit_text = slurp(run.dir + "/exit.txt");
  if (!exit_text.empty()) {
    try {
      r.exit_code = std::stoi(exit_text);
    } catch (const std::exception&) {
      r.exit_code = 1;
    }
  }
  // The summary of a completed run is final. Otherwise the last attempt's exit code decides
  // (5: interrupted, continued from its checkpoint; any other non-zero: failed), then the
  // summary of a run whose exit the sweep did not see (a killed sweep, a cluster task).
  auto failed = [&](const std::string& status) {
    r.state = RunState::failed;
    std::string why = status;
    if (why.rfind("failed: ", 0) == 0) why = why.substr(8);
    if (why.rfind("interrupted", 0) == 0) why.clear(); // an older attempt's summary
    if (why.empty() && r.exit_code > 128)
      why = fmt::format("killed by signal {}", r.exit_code - 128);
    if (why.empty()) why = "see log.txt";
    r.status =
        r.exit_code > 0 ? fmt::format("failed (exit {}): {}", r.exit_code, why) : "failed: " + why;
  };
  if (summary_status == "completed" && (r.exit_code == 0 || r.exit_code == -1)) {
    r.state = RunState::completed;
    r.status = "completed";
  } else if (r.exit_code == 5) {
    r.state = RunState::interrupted;
    r.status = summary_status.rfind("interrupted", 0) == 0 ? summary_status : "interrupted";
  } else if (r.exit_code > 0) {
    failed(summary_status);
  } else if (summary_status.rfind("interrupted", 0) == 0) {
    r.state = RunState::interrupted;
    r.status = summary_status;
  } else if (!summary_status.empty() && summary_status != "completed") {
    failed(summary_status);
  } else {
    r.state = RunState::pending;
    r.status = r.has_checkpoint ? "pending (checkpoint)" : "pending";
  }
  if (r.state != RunState::completed) r.final.clear();
  return r;
}

RunAction next_action(const RunRecord& record) {
  if (record.state == RunState::completed) return RunAction::skip;
  // A numerical failure repeats bit for bit; delete the run folder to try again.
  if (record.state == RunState::failed && record.exit_code == 3) return RunAction::skip;
  return record.has_checkpoint ? RunAction::restart : RunAction::start;
}

void begin_attempt(const SweepRun& run) {
  make_directories(run.dir);
  write_file_atomic(run.dir + "/sweep-run.txt", identity_text(run));
  std::error_code ec;
  fs::remove(run.dir + "/exit.txt", ec);
  if (ec) throw IoError(fmt::format("cannot remove '{}/exit.txt': {}", run.dir, ec.message()));
}

void record_exit(const SweepRun& run, int exit_code) {
  write_file_atomic(run.dir + "/exit.txt", fmt::format("{}\n", exit_code));
}

std::string point_regime(const std::vector<std::string>& regimes) {
  std::size_t rolling = 0, stationary = 0, undetermined = 0, any = 0;
  for (const auto& r : regimes) {
    if (r.empty()) continue;
    ++any;
    rolling += r == "rolling";
    stationary += r == "stationary";
    undetermined += r == "undetermined";
  }
  if (any == 0) return "";
  // A replica whose regime is unknown leaves the point's regime unknown: counting it as
  // saltation would colour the phase map with a regime nobody observed.
  if (undetermined == any) return "undetermined";
  if (undetermined > 0) return fmt::format("undetermined ({} of {})", undetermined, any);
  if (rolling == any) return "rolling";
  if (stationary == any) return "stationary";
  return "saltation";
}

namespace {
// Mean and standard error of the mean (sample standard deviation / sqrt(n)) over the
// completed replicas; a non-finite value makes both nan, the SEM of one replica is nan.
template <class Value>
std::pair<double, double> mean_sem(const std::vector<const RunRecord*>& done, Value value) {
  const double n = double(done.size());
  double sum = 0;
  for (const auto* d : done)
    sum += value(*d);
  const double mean = done.empty() ? std::numeric_limits<double>::quiet_NaN() : sum / n;
  double ss = 0;
  for (const auto* d : done)
    ss += (value(*d) - mean) * (value(*d) - mean);
  const double sem =
      done.size() < 2 ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(ss / (n - 1) / n);
  return {mean, sem};
}

bool has_regimes(const std::vector<RunRecord>& records) {
  for (const auto& r : records)
    if (!r.regime.empty()) return true;
  return false;
}
} // namespace

std::string sweep_table(const Sweep& sweep, const std::vector<RunRecord>& records) {
  CAPSIM_CHECK(records.size() == sweep.runs.size(), "one record per run");
  const auto obs = table_observables(sweep, records);
  const bool regimes = has_regimes(records);
  std::vector<std::string> head = {"id", "replica", "seed"};
  head.insert(head.end(), sweep.keys.begin(), sweep.keys.end());
  for (const char* c : {"status", "wall_time_s", "step_time_s", "steps"})
    head.emplace_back(c);
  if (regimes)
    for (const char* c : {"regime", "creep_velocity_gamma_R", "creep_se_gamma_R",
                          "creep_resolution_gamma_R", "creep_displacement_2e6", "creep_resolved"})
      head.emplace_back(c);
  head.insert(head.end(), obs.begin(), obs.end());
  std::string s = csv_row(head);
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    const auto& run = sweep.runs[i];
    const auto& r = records[i];
    std::vector<std::string> row = {run.id, std::to_string(run.replica), std::to_string(run.seed)};
    row.insert(row.end(), sweep.points[run.point].begin(), sweep.points[run.point].end());
    row.push_back(r.status);
    row.push_back(number(r.wall_time_s));
    row.push_back(number(r.step_time_s));
    row.push_back(r.steps >= 0 ? std::to_string(r.steps) : std::string());
    if (regimes) {
      const bool done = r.state == RunState::completed;
      row.push_back(done ? r.regime : std::string());
      for (double v : {r.creep_gR, r.creep_se_gR, r.creep_resolution_gR, r.creep_2e6})
        row.push_back(done ? number(v) : std::string());
      row.push_back(done && r.creep_resolved >= 0 ? (r.creep_resolved ? "yes" : "no")
                                                  : std::string());
    }
    for (const auto& o : obs)
      row.push_back(r.state == RunState::completed ? number(value_of(r, o)) : std::string());
    s += csv_row(row);
  }
  return s;
}

std::string summary_table(const Sweep& sweep, const std::vector<RunRecord>& records) {
  CAPSIM_CHECK(records.size() == sweep.runs.size(), "one record per run");
  const auto obs = table_observables(sweep, records);
  const bool regimes = has_regimes(records);
  std::vector<std::string> head = sweep.keys;
  for (const char* c : {"n", "n_failed", "n_pending", "status"})
    head.emplace_back(c);
  if (regimes)
    for (const char* c : {"regime", "creep_velocity_gamma_R_mean", "creep_velocity_gamma_R_sem",
                          "creep_resolution_gamma_R_max", "creep_resolved"})
      head.emplace_back(c);
  for (const auto& o : obs) {
    head.push_back(o + "_mean");
    head.push_back(o + "_sem");
  }
  std::string s = csv_row(head);
  const std::size_t reps = std::size_t(sweep.replicas);
  for (std::size_t p = 0; p < sweep.points.size(); ++p) {
    std::vector<const RunRecord*> done;
    std::size_t failed = 0, pending = 0;
    for (std::size_t r = 0; r < reps; ++r) {
      const RunRecord& rec = records[p * reps + r];
      if (rec.state == RunState::completed)
        done.push_back(&rec);
      else if (rec.state == RunState::failed)
        ++failed;
      else
        ++pending;
    }
    std::vector<std::string> row = sweep.points[p];
    row.push_back(std::to_string(done.size()));
    row.push_back(std::to_string(failed));
    row.push_back(std::to_string(pending));
    // The point's status, a category for phase maps: failed wins (a stability map), then
    // pending, then completed.
    row.emplace_back(failed ? "failed" : pending ? "pending" : "completed");
    if (regimes) {
      std::vector<std::string> rs;
      for (const auto* d : done)
        rs.push_back(d->regime);
      row.push_back(point_regime(rs));
      const auto [mean, sem] = mean_sem(done, [](const RunRecord& d) { return d.creep_gR; });
      row.push_back(number(mean));
      row.push_back(number(sem));
      // The coarsest resolution of the replicas, and how many resolved their velocity.
      double worst = done.empty() ? std::numeric_limits<double>::quiet_NaN() : 0.0;
      std::size_t resolved = 0, known = 0;
      for (const auto* d : done) {
        worst = std::isnan(d->creep_resolution_gR) ? d->creep_resolution_gR
                                                   : std::max(worst, d->creep_resolution_gR);
        known += d->creep_resolved >= 0;
        resolved += d->creep_resolved == 1;
      }
      row.push_back(number(worst));
      row.push_back(known ? fmt::format("{} of {}", resolved, known) : std::string());
    }
    for (const auto& o : obs) {
      const auto [mean, sem] = mean_sem(done, [&o](const RunRecord& d) { return value_of(d, o); });
      row.push_back(number(mean));
      row.push_back(number(sem));
    }
    s += csv_row(row);
  }
  return s;
}

AggregateCounts aggregate(const Sweep& sweep) {
  std::vector<RunRecord> records;
  AggregateCounts c;
  for (const auto& run : sweep.runs) {
    records.push_back(read_run(run));
    switch (records.back().state) {
    case RunState::completed: ++c.completed; break;
    case RunState::interrupted: ++c.interrupted; break;
    case RunState::failed:
      if (c.failed++ == 0)
        c.first_failed_exit = records.back().exit_code > 0 ? records.back().exit_code : 1;
      break;
    case RunState::pending: ++c.pending; break;
    }
  }
  if (!sweep.observables.empty() && c.completed > 0) {
    for (const auto& r : records)
      if (r.state == RunState::completed) {
        std::vector<std::string> names;
        for (const auto& [k, v] : r.final)
          names.push_back(k);
        check_observables(sweep, names);
        break;
      }
  }
  make_directories(sweep.out);
  write_file_atomic(sweep.table_path(), sweep_table(sweep, records));
  write_file_atomic(sweep.summary_path(), summary_table(sweep, records));
  return c;
}

std::string slurm_script(const Sweep& sweep, const SlurmOptions& o) {
  int threads = 1;
  for (const auto& r : sweep.runs)
    threads = std::max(threads, r.threads);
  auto quote = [](const std::string& s) {
    std::string q = "'";
    for (char c : s)
      q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  const fs::path out_abs = fs::absolute(sweep.out).lexically_normal();
  return fmt::format(
      R"(#!/bin/bash
# Slurm job array for the capsim sweep {sweep} ({n} runs), written by `capsim sweep --slurm`.
# Submit from the folder the sweep was prepared in:   sbatch {script}
# Each array task is one run: `capsim sweep SWEEP --only $SLURM_ARRAY_TASK_ID`, which skips a
# completed run, continues a run from its checkpoint, or starts it. Resubmitting the same
# script after a time limit or a crash therefore only does what is left.
#
#SBATCH --job-name=capsim-sweep
#SBATCH --array=0-{last}{throttle}
#   ^ tasks 0..{last}, {throttle_note}
#SBATCH --cpus-per-task={threads}
#   ^ run.threads of the sweep's scene
#SBATCH --time={time}
#   ^ PLACEHOLDER: set a limit your runs fit in, or one the queue allows; with
#     output.checkpoint_interval set, a run cut off at the limit continues when requeued
##SBATCH --mem=4G
##SBATCH --partition=PARTITION
##SBATCH --account=ACCOUNT
#   ^ PLACEHOLDERS (Slurm ignores lines starting with ##): delete one # and set the memory
#     per task (`capsim check` prints a run's "memory needed"; add room for the process),
#     the partition and the account your cluster wants
#SBATCH --signal=B:TERM@120
#   ^ 120 s before the time limit Slurm sends SIGTERM to this script (B: the batch shell);
#     the trap below forwards it to capsim, whose run writes a checkpoint and exits 5
#SBATCH --requeue
#   ^ lets Slurm requeue the task (node failure, preemption, and the scontrol call below)
#SBATCH --output={out}/slurm-%A_%a.out

cd {cwd} || exit 1
{driver} sweep {file} --only "$SLURM_ARRAY_TASK_ID" &
pid=$!
term=0
trap 'term=1; kill -TERM "$pid" 2>/dev/null' TERM
wait "$pid"; rc=$?
# `wait` returns early when the trap runs; wait again for capsim's own exit status.
if [ "$term" -eq 1 ]; then wait "$pid"; r2=$?; [ "$r2" -ne 127 ] && rc=$r2; fi
if [ "$rc" -eq 5 ]; then
  # Stopped with a checkpoint (time limit): put this task back in the queue to continue.
  scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"
fi
exit "$rc"
# When every task has ended, aggregate the tables (and plots) once:
#   sbatch --dependency=afterany:<jobid> --wrap "{driver} sweep {file} --aggregate"
)",
      fmt::arg("sweep", sweep.file), fmt::arg("n", sweep.runs.size()),
      fmt::arg("script", (out_abs / "sweep.slurm").string()),
      fmt::arg("last", sweep.runs.size() - 1),
      fmt::arg("throttle", o.throttle > 0 ? fmt::format("%{}", o.throttle) : std::string()),
      fmt::arg("throttle_note",
               o.throttle > 0
                   ? fmt::format("at most {} at a time (--throttle)", o.throttle)
                   : std::string("as many at a time as the cluster gives (append %N to run at "
                                 "most N at once; `capsim sweep --slurm --throttle N`)")),
      fmt::arg("threads", threads), fmt::arg("out", out_abs.string()), fmt::arg("time", o.time),
      fmt::arg("cwd", quote(fs::current_path().string())), fmt::arg("driver", quote(o.driver)),
      fmt::arg("file", quote(o.sweep_file)));
}

} // namespace capsim::io
