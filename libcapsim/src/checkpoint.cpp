#include <capsim/core/scheduler.hpp>
#include <capsim/core/version.hpp>
#include <capsim/io/checkpoint.hpp>
#include <capsim/io/files.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <sstream>

namespace capsim::io {

std::uint32_t crc32(std::string_view bytes) {
  return crc32_update(0, bytes);
}

std::string checkpoint_scene_text(const Scene& scene) {
  Scene s = scene;
  s.run.steps = 0;
  s.run.threads = 1;
  s.run.check_interval = 1;
  s.output = OutputConfig{};
  s.output.dir.assign(1, '-');         // (operator= of a literal trips GCC 12 bug 105329)
  if (s.study) s.study->notes.clear(); // comments on how the controls were resolved
  return to_yaml(s);
}

std::uint32_t scene_hash(const Scene& scene) {
  return crc32(checkpoint_scene_text(scene));
}

namespace {
template <class T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

class Cursor {
public:
  Cursor(std::string_view b, const std::string& origin) : b_(b), origin_(origin) {}
  [[noreturn]] void fail(const std::string& msg) const {
    throw CheckpointError(fmt::format("checkpoint '{}': {}", origin_, msg));
  }
  template <class T>
  T take(const char* what) {
    if (b_.size() - pos_ < sizeof(T))
      fail(fmt::format("truncated: the file ends inside the {} field", what));
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string_view take_bytes(std::uint64_t n, const char* what) {
    if (n > b_.size() - pos_)
      fail(fmt::format("truncated: the {} needs {} bytes, {} are left", what, n, b_.size() - pos_));
    const std::string_view v = b_.substr(pos_, std::size_t(n));
    pos_ += std::size_t(n);
    return v;
  }
  std::size_t left() const { return b_.size() - pos_; }

private:
  std::string_view b_;
  const std::string& origin_;
  std::size_t pos_ = 16;
};
} // namespace

std::string encode_checkpoint(const Scene& scene, std::int64_t step, std::string_view payload) {
  const std::string text = checkpoint_scene_text(scene);
  const std::string ver = version();
  std::string body;
  body.reserve(payload.size() + text.size() + 64);
  put<std::int64_t>(body, step);
  put<std::uint32_t>(body, crc32(text));
  put<std::uint32_t>(body, static_cast<std::uint32_t>(ver.size()));
  body += ver;
  put<std::uint64_t>(body, text.size());
  body += text;
  put<std::uint64_t>(body, payload.size());
  body.append(payload);
  std::string out(checkpoint_magic, sizeof checkpoint_magic);
  put<std::uint32_t>(out, checkpoint_format_version);
  put<std::uint32_t>(out, crc32(body));
  out += body;
  return out;
}

CheckpointFile decode_checkpoint(std::string_view bytes, const std::string& origin,
                                 bool verify_checksum) {
  Cursor c(bytes, origin);
  if (bytes.size() < 16)
    c.fail(fmt::format("truncated: {} bytes, a checkpoint has at least 16", bytes.size()));
  if (std::memcmp(bytes.data(), checkpoint_magic, sizeof checkpoint_magic) != 0)
    c.fail("not a capsim checkpoint (the file does not start with \"CAPSIMCK\")");
  CheckpointFile f;
  std::memcpy(&f.version, bytes.data() + 8, 4);
  if (f.version != checkpoint_format_version)
    c.fail(fmt::format("format version {}; this capsim ({}) reads version {} only", f.version,
                       version(), checkpoint_format_version));
  std::uint32_t stored = 0;
  std::memcpy(&stored, bytes.data() + 12, 4);
  if (verify_checksum) {
    const std::uint32_t actual = crc32(bytes.substr(16));
    if (actual != stored)
      c.fail(fmt::format("checksum mismatch (stored {:08x}, computed {:08x}): the file is "
                         "corrupted or truncated",
                         stored, actual));
  }
  f.step = c.take<std::int64_t>("step");
  if (f.step < 0) c.fail(fmt::format("negative step {}", f.step));
  f.scene_hash = c.take<std::uint32_t>("scene hash");
  const auto nver = c.take<std::uint32_t>("version length");
  if (nver > 256) c.fail(fmt::format("version text of {} bytes", nver));
  f.capsim_version = std::string(c.take_bytes(nver, "version text"));
  const auto ntext = c.take<std::uint64_t>("scene length");
  f.scene_text = std::string(c.take_bytes(ntext, "scene text"));
  if (verify_checksum && crc32(f.scene_text) != f.scene_hash)
    c.fail("the scene hash does not match the scene text (corrupted file)");
  const auto npay = c.take<std::uint64_t>("payload length");
  f.payload = c.take_bytes(npay, "state payload");
  if (c.left() != 0) c.fail(fmt::format("{} bytes after the end of the payload", c.left()));
  return f;
}

void require_same_scene(const CheckpointFile& file, const Scene& scene, const std::string& origin) {
  const std::string now = checkpoint_scene_text(scene);
  if (crc32(now) == file.scene_hash && now == file.scene_text) return;
  std::istringstream a(file.scene_text), b(now);
  std::string la, lb;
  int line = 0;
  while (true) {
    ++line;
    const bool ga = bool(std::getline(a, la)), gb = bool(std::getline(b, lb));
    if (!ga && !gb) break;
    if (!ga) la = "(end)";
    if (!gb) lb = "(end)";
    if (la != lb || !ga || !gb) break;
  }
  throw CheckpointError(fmt::format(
      "checkpoint '{}' was written for a different scene (hash {:08x}, this scene {:08x}); first "
      "difference at line {} of the effective scene: checkpoint '{}', scene '{}'. Only run.steps, "
      "run.threads, run.check_interval and output.* may change on a restart",
      origin, file.scene_hash, crc32(now), line, la, lb));
}

void require_compatible_scene(const CheckpointFile& file, const Scene& scene,
                              const Registry& registry, const std::string& origin) {
  Scene was;
  try {
    was = load_scene_string(file.scene_text, registry);
  } catch (const Error& e) {
    throw CheckpointError(fmt::format("checkpoint '{}': the scene it was written for cannot be "
                                      "read with this capsim's modules: {}",
                                      origin, e.what()));
  }
  std::vector<std::string> diff;
  const auto differ = [&diff](const std::string& what, const std::string& a, const std::string& b) {
    if (a != b) diff.push_back(fmt::format("{}: checkpoint {}, scene {}", what, a, b));
  };
  const auto model = [](const std::optional<ModuleSpec>& m) {
    return m ? "'" + m->model + "'" : std::string("(none)");
  };
  const SceneSizes sa = scene_sizes(was, registry), sb = scene_sizes(scene, registry);
  differ("fluid", model(was.fluid), model(scene.fluid));
  const auto box = [](const ModuleSizes& m) {
    return fmt::format("{} x {} x {}", m.lattice[0], m.lattice[1], m.lattice[2]);
  };
  if (was.fluid && scene.fluid) differ("fluid box", box(sa.fluid), box(sb.fluid));
  const auto names = [](const std::vector<ModuleSpec>& v) {
    std::string s;
    for (const auto& m : v)
      s += (s.empty() ? "" : ", ") + m.name + " (" + m.model + ")";
    return "[" + s + "]";
  };
  differ("bodies", names(was.bodies), names(scene.bodies));
  if (names(was.bodies) == names(scene.bodies))
    for (std::size_t i = 0; i < scene.bodies.size(); ++i)
      differ(scene.bodies[i].key_path + " nodes", std::to_string(sa.bodies[i].nodes),
             std::to_string(sb.bodies[i].nodes));
  differ("coupling", model(was.coupling), model(scene.coupling));
  const auto adhesion = [](const std::vector<AdhesionSpec>& v) {
    std::string s;
    for (const auto& m : v)
      s += (s.empty() ? "" : ", ") + m.name + " (" + m.model + " between " + m.body_a + ", " +
           m.body_b + ")";
    return "[" + s + "]";
  };
  differ("adhesion", adhesion(was.adhesion), adhesion(scene.adhesion));
  const auto compression = [](const Scene& s) {
    return fmt::format("{}", s.study ? s.study->params.real("compression_applied") : 1.0);
  };
  differ("time compression (study.compression_applied)", compression(was), compression(scene));
  if (diff.empty()) return;
  std::string list;
  for (const auto& d : diff)
    list += "; " + d;
  throw CheckpointError(fmt::format(
      "checkpoint '{}' does not fit this scene: {}. A run started from a checkpoint needs the "
      "same fluid box, the same bodies (names, models, node counts), coupling and adhesion, "
      "and the same time compression; other keys (shear, rates, stiffnesses, seed) may differ",
      origin, list.substr(2)));
}

std::string read_file(const std::string& path) {
  // Only a regular file: a FIFO would block the reader forever, a folder reads as nothing.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw IoError(fmt::format("cannot read '{}': not a regular file", path));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw IoError(fmt::format("cannot read '{}': {}", path, std::strerror(errno)));
  std::string s;
  char buf[1 << 16];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
    s.append(buf, n);
  const bool err = std::ferror(f) != 0;
  std::fclose(f);
  if (err) throw IoError(fmt::format("cannot read '{}'", path));
  return s;
}

} // namespace capsim::io
