// The state archive and the checkpoint file: round trips, and a clear CheckpointError (never
// undefined behaviour) for every way a file can be wrong.
#include <capsim/capsim.hpp>

#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <functional>
#include <unistd.h>

using namespace capsim;

namespace {
std::string scene_text(double tau = 0.8, int steps = 50) {
  return "run: {steps: " + std::to_string(steps) +
         ", seed: 5}\n"
         "output: {timeseries_interval: 10}\n"
         "fluid: {model: lbm_d3q19, nx: 6, ny: 5, nz: 4, tau: " +
         std::to_string(tau) + ", top_wall_velocity: 0.01}\n";
}
Registry& registry() {
  static Registry r = [] {
    Registry x;
    register_builtin_modules(x);
    return x;
  }();
  return r;
}
bool has_lbm() {
  return registry().find("lbm_d3q19") != nullptr;
}

std::string tmpdir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("capsim_test_checkpoint_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

void require_refused(const std::function<void()>& f, const std::string& part) {
  try {
    f();
    FAIL("no CheckpointError");
  } catch (const CheckpointError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).find(part) != std::string::npos);
  }
}
} // namespace

TEST_CASE("state archive round trip and record checks", "[checkpoint]") {
  StateWriter w;
  w.section("mod");
  const std::vector<double> d = {1.5, -2.0, 3.25};
  const std::vector<std::int8_t> q = {1, -7};
  w.put("d", d);
  w.put("q", q);
  w.put_value<std::int64_t>("n", 42);
  w.put_bool("flag", true);
  const std::string bytes = w.bytes();

  {
    StateReader r(bytes, "buf");
    r.section("mod");
    std::vector<double> d2(3);
    r.get("d", d2);
    CHECK(d2 == d);
    std::vector<std::int8_t> q2;
    r.get_resize("q", q2, 10);
    CHECK(q2 == q);
    CHECK(r.get_value<std::int64_t>("n") == 42);
    CHECK(r.get_bool("flag"));
    CHECK(r.at_end());
    r.expect_end();
  }
  SECTION("wrong name") {
    StateReader r(bytes, "buf");
    r.section("mod");
    std::vector<double> d2(3);
    require_refused([&] { r.get("e", d2); }, "expected record 'e' (f64), found 'd' (f64)");
  }
  SECTION("wrong type") {
    StateReader r(bytes, "buf");
    r.section("mod");
    std::vector<std::int64_t> d2(3);
    require_refused([&] { r.get("d", d2); }, "found 'd' (f64)");
  }
  SECTION("wrong count") {
    StateReader r(bytes, "buf");
    r.section("mod");
    std::vector<double> d2(4);
    require_refused([&] { r.get("d", d2); }, "has 3 elements, this scene needs 4");
  }
  SECTION("too many for a resizable record") {
    StateReader r(bytes, "buf");
    r.section("mod");
    std::vector<double> d2;
    require_refused([&] { r.get_resize("d", d2, 2); }, "at most 2");
  }
  SECTION("every truncation is refused") {
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      StateReader r(std::string_view(bytes).substr(0, n), "buf");
      CHECK_THROWS_AS(
          [&] {
            r.section("mod");
            std::vector<double> d2(3);
            r.get("d", d2);
            std::vector<std::int8_t> q2;
            r.get_resize("q", q2, 10);
            (void)r.get_value<std::int64_t>("n");
            (void)r.get_bool("flag");
          }(),
          CheckpointError);
    }
  }
  SECTION("a huge claimed count does not allocate") {
    std::string bad = bytes;
    // The count of record "d" sits after: section record (1+2+3+8), type 1, len 2, name 1.
    const std::size_t at = (1 + 2 + 3 + 8) + 1 + 2 + 1;
    const std::uint64_t huge = std::uint64_t(1) << 60;
    std::memcpy(bad.data() + at, &huge, 8);
    StateReader r(bad, "buf");
    r.section("mod");
    std::vector<double> d2;
    require_refused([&] { r.get_resize("d", d2, std::size_t(-1)); }, "truncated");
    CHECK(d2.capacity() == 0);
  }
}

TEST_CASE("checkpoint file: header checks", "[checkpoint]") {
  if (!has_lbm()) return;
  const Scene scene = load_scene_string(scene_text(), registry());
  const std::string payload = "payload bytes";
  const std::string file = io::encode_checkpoint(scene, 17, payload);
  const auto ok = io::decode_checkpoint(file, "f");
  CHECK(ok.step == 17);
  CHECK(ok.payload == payload);
  CHECK(ok.version == io::checkpoint_format_version);
  CHECK(ok.scene_hash == io::scene_hash(scene));
  io::require_same_scene(ok, scene, "f");

  SECTION("truncated anywhere") {
    for (std::size_t n = 0; n < file.size(); ++n)
      CHECK_THROWS_AS(io::decode_checkpoint(std::string_view(file).substr(0, n), "f"),
                      CheckpointError);
    require_refused([&] { io::decode_checkpoint(file.substr(0, 10), "f"); }, "truncated");
    require_refused([&] { io::decode_checkpoint(file.substr(0, file.size() - 1), "f"); },
                    "checksum mismatch");
  }
  SECTION("one flipped bit anywhere after the header") {
    for (std::size_t i = 16; i < file.size(); ++i) {
      std::string bad = file;
      bad[i] = char(bad[i] ^ 0x10);
      CHECK_THROWS_AS(io::decode_checkpoint(bad, "f"), CheckpointError);
    }
  }
  SECTION("not a checkpoint") {
    require_refused([&] { io::decode_checkpoint(std::string(64, 'x'), "f"); },
                    "not a capsim checkpoint");
  }
  SECTION("another format version") {
    std::string bad = file;
    const std::uint32_t v = 99;
    std::memcpy(bad.data() + 8, &v, 4);
    require_refused([&] { io::decode_checkpoint(bad, "f"); }, "format version 99");
  }
  SECTION("another scene") {
    const Scene other = load_scene_string(scene_text(0.9), registry());
    require_refused([&] { io::require_same_scene(ok, other, "f"); }, "tau");
    // What a restart may change does not matter.
    const Scene longer =
        load_scene_string(scene_text(0.8, 5000), registry(), {"run.threads=2", "output.dir=x"});
    io::require_same_scene(ok, longer, "f");
  }
}

TEST_CASE("restore through the output writer: bit-identical continuation", "[checkpoint]") {
  if (!has_lbm()) return;
  const std::string dir_a = tmpdir("a"), dir_b = tmpdir("b");
  Scene scene = load_scene_string(scene_text(), registry());
  scene.output.progress = false;
  auto run = [&](const std::string& dir, std::int64_t steps, bool restart) {
    Scene s = scene;
    s.output.dir = dir;
    s.output.checkpoint_final = true;
    auto sys = build_system(s, registry(), Log{});
    Scheduler sch(*sys, s.run);
    io::OutputWriter out(s, dir);
    if (restart) out.restore(sch, out.checkpoint_path());
    sch.run(steps - sch.completed_steps(), &out);
  };
  run(dir_a, 50, false);
  run(dir_b, 23, false);
  run(dir_b, 50, true);
  CHECK(io::read_file(dir_a + "/timeseries.csv") == io::read_file(dir_b + "/timeseries.csv"));
  const auto a = io::read_file(dir_a + "/checkpoint.ckpt");
  const auto b = io::read_file(dir_b + "/checkpoint.ckpt");
  const auto fa = io::decode_checkpoint(a, "a"), fb = io::decode_checkpoint(b, "b");
  // Everything before the timing section (the physical state) is identical.
  const auto cut = [](std::string_view p) { return p.substr(0, p.find("timing")); };
  CHECK(cut(fa.payload) == cut(fb.payload));

  SECTION("a checkpoint of another scene is refused by restore") {
    Scene other = load_scene_string(scene_text(0.7), registry());
    auto sys = build_system(other, registry(), Log{});
    Scheduler sch(*sys, other.run);
    io::OutputWriter out(other, dir_a);
    require_refused([&] { out.restore(sch, dir_a + "/checkpoint.ckpt"); }, "different scene");
  }
  SECTION("lost outputs are refused") {
    std::filesystem::resize_file(dir_b + "/timeseries.csv", 10);
    auto sys = build_system(scene, registry(), Log{});
    Scheduler sch(*sys, scene.run);
    io::OutputWriter out(scene, dir_b);
    require_refused([&] { out.restore(sch, dir_b + "/checkpoint.ckpt"); }, "were lost");
  }
  std::filesystem::remove_all(dir_a);
  std::filesystem::remove_all(dir_b);
}

TEST_CASE("stop signal: the run stops after the current step and says so", "[checkpoint]") {
  if (!has_lbm()) return;
  const std::string dir = tmpdir("sig");
  Scene scene = load_scene_string(scene_text(), registry());
  scene.output.dir = dir;
  auto sys = build_system(scene, registry(), Log{});
  Scheduler sch(*sys, scene.run);
  io::OutputWriter out(scene, dir);
  struct Stopper : RunObserver {
    void on_step(const Scheduler& s) override {
      if (s.completed_steps() == 7) io::request_stop(15);
    }
  } stopper;
  struct Both : RunObserver {
    RunObserver *a, *b;
    void on_start(const Scheduler& s) override { a->on_start(s), b->on_start(s); }
    void on_step(const Scheduler& s) override { a->on_step(s), b->on_step(s); }
    void on_finish(const Scheduler& s) override { a->on_finish(s), b->on_finish(s); }
    bool stop_requested() const override { return a->stop_requested() || b->stop_requested(); }
  } both;
  both.a = &stopper;
  both.b = &out;
  sch.run(50, &both);
  io::clear_stop_signal();
  CHECK(sch.stopped_early());
  CHECK(sch.completed_steps() == 7);
  const auto f = io::decode_checkpoint(io::read_file(dir + "/checkpoint.ckpt"), "c");
  CHECK(f.step == 7);
  CHECK(io::read_file(dir + "/summary.json").find("interrupted") != std::string::npos);
  std::filesystem::remove_all(dir);
}
