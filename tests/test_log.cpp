// The logger (engine/base/log.hpp) and the manager's progress callback
// (engine/progress.hpp): level filtering, SENSORCL_LOG, the stderr format,
// user sinks fed from several threads, what the library reports (devices,
// program builds with their build logs, meshes, the plan, a clamped input),
// and progress reports in a real run and in the main job.
#include <doctest/doctest.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "sensorcl/engine/opencl.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "tests/process.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

struct Message {
  LogLevel level;
  std::string text;
};

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Installs a sink that records every message and sets `level`; restores the
// stderr sink and the previous level when the test is done, so tests do not
// leak their logging into each other.
class CapturedLog {
public:
  explicit CapturedLog(LogLevel level) : previous_(log_level()) {
    set_log_level(level);
    set_log_sink([this](LogLevel l, std::string_view text) { messages_.push_back({l, std::string(text)}); });
  }
  ~CapturedLog() {
    set_log_sink(nullptr);
    set_log_level(previous_);
  }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;

  // The sink runs one message at a time, so reading after the logging
  // threads are joined needs no lock.
  const std::vector<Message>& messages() const { return messages_; }
  std::vector<std::string> texts_containing(const std::string& part) const {
    std::vector<std::string> found;
    for (const auto& m : messages_)
      if (contains(m.text, part)) found.push_back(m.text);
    return found;
  }
  std::optional<Message> first_containing(const std::string& part) const {
    for (const auto& m : messages_)
      if (contains(m.text, part)) return m;
    return std::nullopt;
  }

private:
  LogLevel previous_;
  std::vector<Message> messages_;
};

// What this process writes to file descriptor 2 while it lives.
class CapturedStderr {
public:
  CapturedStderr() : file_(dir_ / "stderr") {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int fd = ::open(file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    REQUIRE(fd >= 0);
    ::dup2(fd, 2);
    ::close(fd);
  }
  ~CapturedStderr() { restore(); }
  CapturedStderr(const CapturedStderr&) = delete;
  CapturedStderr& operator=(const CapturedStderr&) = delete;

  std::string text() {
    restore();
    return test::slurp(file_);
  }

private:
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
    saved_ = -1;
  }
  test::TempDir dir_{"sensorcl-log"};
  fs::path file_;
  int saved_ = -1;
};

// Sets an environment variable for a scope; the old value comes back after.
class ScopedEnv {
public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

private:
  const char* name_;
  std::optional<std::string> old_;
};

// Counts how often it is formatted: a disabled level must not format.
struct CountsFormatting {
  int* count;
};
std::ostream& operator<<(std::ostream& out, const CountsFormatting& c) {
  ++*c.count;
  return out << "formatted";
}

// A kernel source no cache has seen (PoCL keeps built binaries on disk and
// a cached build need not repeat the compiler's diagnostics), with a
// warning that is on by default, so the build succeeds and its log is not
// empty.
std::string fresh_noisy_source(const std::string& kernel) {
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  return "// " + std::to_string(now) + " " + std::to_string(::getpid()) + "\n" + "kernel void " + kernel +
         "(global int* out) { int x = out[0]; if (x = 2) out[1] = x; }\n";
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
}

}  // namespace

TEST_CASE("log: levels are named, parsed exactly and filter what reaches the sink") {
  for (LogLevel level : {LogLevel::Error, LogLevel::Warning, LogLevel::Info, LogLevel::Debug})
    CHECK(parse_log_level(log_level_name(level)) == level);
  CHECK(std::string(log_level_name(LogLevel::Warning)) == "warning");
  for (const char* bad : {"", "INFO", "warn", "verbose", "info ", "3"}) {
    CAPTURE(bad);
    CHECK_FALSE(parse_log_level(bad).has_value());
  }

  // Each level lets through itself and everything more severe, nothing else.
  const std::vector<LogLevel> all = {LogLevel::Error, LogLevel::Warning, LogLevel::Info, LogLevel::Debug};
  for (LogLevel threshold : all) {
    CAPTURE(log_level_name(threshold));
    CapturedLog log(threshold);
    CHECK(log_level() == threshold);
    log_error("e ", 1);
    log_warning("w ", 2);
    log_info("i ", 3);
    log_debug("d ", 4);
    std::vector<LogLevel> expected;
    for (LogLevel l : all)
      if (static_cast<int>(l) <= static_cast<int>(threshold)) expected.push_back(l);
    REQUIRE(log.messages().size() == expected.size());
    const char* texts[] = {"e 1", "w 2", "i 3", "d 4"};
    for (size_t i = 0; i < expected.size(); ++i) {
      CHECK(log.messages()[i].level == expected[i]);
      CHECK(log.messages()[i].text == texts[i]);
      CHECK(log_enabled(expected[i]));
    }
  }
}

TEST_CASE("log: a disabled level formats nothing") {
  int formatted = 0;
  {
    CapturedLog log(LogLevel::Warning);
    log_info("info ", CountsFormatting{&formatted});
    log_debug("debug ", CountsFormatting{&formatted});
    CHECK(formatted == 0);
    CHECK(log.messages().empty());
    log_warning("warning ", CountsFormatting{&formatted});
    CHECK(formatted == 1);
    REQUIRE(log.messages().size() == 1);
    CHECK(log.messages()[0].text == "warning formatted");
  }
}

TEST_CASE("log: SENSORCL_LOG sets the level; any other value warns once, naming the accepted values") {
  const LogLevel before = log_level();
  for (const char* value : {"error", "warning", "info", "debug"}) {
    CAPTURE(value);
    ScopedEnv env("SENSORCL_LOG", value);
    CapturedLog log(LogLevel::Error);
    configure_log_from_environment();
    CHECK(log_level() == *parse_log_level(value));
    CHECK(log.messages().empty());
  }
  for (const char* unset : {static_cast<const char*>(nullptr), ""}) {
    ScopedEnv env("SENSORCL_LOG", unset);
    CapturedLog log(LogLevel::Debug);
    configure_log_from_environment();
    CHECK(log_level() == LogLevel::Warning);  // the default
    CHECK(log.messages().empty());
  }
  for (const char* bad : {"verbose", "INFO", "2"}) {
    CAPTURE(bad);
    ScopedEnv env("SENSORCL_LOG", bad);
    CapturedLog log(LogLevel::Debug);
    configure_log_from_environment();
    CHECK(log_level() == LogLevel::Warning);
    REQUIRE(log.messages().size() == 1);
    const Message& m = log.messages()[0];
    CHECK(m.level == LogLevel::Warning);
    CHECK(contains(m.text, std::string("'") + bad + "'"));
    for (const char* name : {"error", "warning", "info", "debug"}) CHECK(contains(m.text, name));
  }
  set_log_level(before);
}

TEST_CASE("log: the default sink writes one prefixed line per line to stderr; nullptr restores it") {
  const LogLevel before = log_level();
  set_log_level(LogLevel::Debug);
  std::string err;
  {
    CapturedStderr capture;
    log_warning("disk ", 90, "% full");
    log_debug("build log:\nline one\nline two\n");  // one trailing newline is not an empty line
    log_info("");
    err = capture.text();
  }
  CHECK(err ==
        "sensorcl: warning: disk 90% full\n"
        "sensorcl: debug: build log:\n"
        "sensorcl: debug: line one\n"
        "sensorcl: debug: line two\n"
        "sensorcl: info: \n");

  // A user sink takes over; nullptr gives stderr back.
  {
    CapturedStderr capture;
    {
      CapturedLog log(LogLevel::Debug);
      log_error("to the sink");
      CHECK(log.messages().size() == 1);
    }  // set_log_sink(nullptr)
    set_log_level(LogLevel::Debug);
    log_error("to stderr again");
    err = capture.text();
  }
  CHECK(err == "sensorcl: error: to stderr again\n");
  set_log_level(before);
}

TEST_CASE("log: a sink that logs itself sends that message to stderr instead of deadlocking") {
  const LogLevel before = log_level();
  set_log_level(LogLevel::Info);
  std::vector<std::string> seen;
  std::string err;
  {
    CapturedStderr capture;
    set_log_sink([&seen](LogLevel, std::string_view text) {
      seen.emplace_back(text);
      log_warning("from inside the sink");
    });
    log_info("outer");
    set_log_sink(nullptr);
    err = capture.text();
  }
  CHECK(seen == std::vector<std::string>{"outer"});
  CHECK(err == "sensorcl: warning: from inside the sink\n");
  set_log_level(before);
}

TEST_CASE("log: a sink gets every message of several threads, whole and in each thread's order") {
  constexpr int kThreads = 8, kPerThread = 250;
  std::map<int, std::vector<int>> by_thread;
  {
    CapturedLog log(LogLevel::Info);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t)
      threads.emplace_back([t] {
        for (int i = 0; i < kPerThread; ++i) log_info("thread ", t, " message ", i);
      });
    for (auto& th : threads) th.join();
    REQUIRE(log.messages().size() == size_t(kThreads) * kPerThread);
    for (const Message& m : log.messages()) {
      int t = -1, i = -1;
      REQUIRE(std::sscanf(m.text.c_str(), "thread %d message %d", &t, &i) == 2);
      CHECK(m.text == "thread " + std::to_string(t) + " message " + std::to_string(i));
      by_thread[t].push_back(i);
    }
  }
  REQUIRE(by_thread.size() == size_t(kThreads));
  for (const auto& entry : by_thread) {
    const int t = entry.first;  // not a structured binding: clang before 16 cannot capture those in CAPTURE
    const auto& indices = entry.second;
    CAPTURE(t);
    REQUIRE(indices.size() == size_t(kPerThread));
    for (int i = 0; i < kPerThread; ++i) CHECK(indices[size_t(i)] == i);
  }
}

TEST_CASE("log: opening devices reports each device and its packet width (info)") {
  CapturedLog log(LogLevel::Info);
  DeviceSet set = DeviceSet::open();
  REQUIRE(set.size() >= 1);
  for (auto& device : set) {
    const auto found = log.texts_containing("opened " + device->label());
    REQUIRE(found.size() == 1);
    CHECK(contains(found[0], "packet width " + std::to_string(device->packet_width())));
    CHECK(contains(found[0], device->info().platform));
  }
}

TEST_CASE("log: a program build reports its time (info) and its full build log (debug), even when it succeeds") {
  Device& device = test::device();
  {
    CapturedLog log(LogLevel::Debug);
    const std::string source = fresh_noisy_source("log_probe");
    device.kernel_from_source("log_probe.cl", source, "log_probe");
    const auto built = log.first_containing("built program 'log_probe.cl' in ");
    REQUIRE(built.has_value());
    CHECK(built->level == LogLevel::Info);
    CHECK(contains(built->text, device.label()));
    const auto build_log = log.first_containing("build log of program 'log_probe.cl'");
    REQUIRE(build_log.has_value());
    CHECK(build_log->level == LogLevel::Debug);
    // The compiler's own diagnostic of this build (the same one -Werror
    // turns into an error in test_kernel_builds.cpp).
    CHECK(contains(build_log->text, "assignment as a condition"));
    CHECK(contains(build_log->text, device.base_options()));

    // A second kernel of the same program: no second build, no second report.
    const size_t before = log.messages().size();
    device.kernel_from_source("log_probe.cl", source, "log_probe");
    CHECK(log.messages().size() == before);
  }
  {
    CapturedLog log(LogLevel::Info);  // the time, not the log
    device.kernel_from_source("log_probe_info.cl", fresh_noisy_source("log_probe_info"), "log_probe_info");
    CHECK(log.texts_containing("built program 'log_probe_info.cl'").size() == 1);
    CHECK(log.texts_containing("build log").empty());
  }
  {
    CapturedLog log(LogLevel::Warning);  // the default: silent
    device.kernel_from_source("log_probe_quiet.cl", fresh_noisy_source("log_probe_quiet"), "log_probe_quiet");
    CHECK(log.messages().empty());
  }
}

TEST_CASE("log: loading a mesh reports it (info) and warns of what it cannot honour") {
  test::TempDir dir("sensorcl-log-mesh");
  CapturedLog log(LogLevel::Info);

  write_text(dir / "plain.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n");
  const Mesh plain = load_mesh(dir / "plain.obj");
  const auto loaded = log.texts_containing("loaded mesh " + (dir / "plain.obj").string());
  REQUIRE(loaded.size() == 1);
  CHECK(contains(loaded[0], std::to_string(plain.positions.size()) + " vertices, " +
                                std::to_string(plain.triangles.size()) + " triangles"));
  CHECK(contains(loaded[0], "4 vertices, 2 triangles"));
  for (const Message& m : log.messages()) CHECK(m.level == LogLevel::Info);

  // A library that is not there, and a material nobody defines: both load
  // (with default properties), both are said.
  write_text(dir / "materials.obj", "mtllib absent.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl paint\nf 1 2 3\n");
  const Mesh painted = load_mesh(dir / "materials.obj");
  CHECK(painted.materials.size() == 1);
  const auto library = log.first_containing("'absent.mtl' not found");
  REQUIRE(library.has_value());
  CHECK(library->level == LogLevel::Warning);
  CHECK(contains(library->text, "line 1"));
  CHECK(contains(library->text, (dir / "materials.obj").string()));
  const auto material = log.first_containing("material 'paint' is defined by no material library");
  REQUIRE(material.has_value());
  CHECK(material->level == LogLevel::Warning);

  // Normals or colours for some vertices only are dropped: said, not silent.
  write_text(dir / "some_normals.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2 4 3\n");
  CHECK(load_mesh(dir / "some_normals.obj").normals.empty());
  const auto normals = log.first_containing("some_normals.obj: vertex normals given for only some");
  REQUIRE(normals.has_value());
  CHECK(normals->level == LogLevel::Warning);
  write_text(dir / "some_colours.obj", "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  CHECK(load_mesh(dir / "some_colours.obj").colors.empty());
  CHECK(log.first_containing("some_colours.obj: vertex colours given for only some").has_value());
  // Complete normals: kept, nothing to warn of.
  const size_t warnings = log.texts_containing("given for only some").size();
  write_text(dir / "all_normals.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n");
  CHECK(load_mesh(dir / "all_normals.obj").normals.size() == 3);
  CHECK(log.texts_containing("given for only some").size() == warnings);
  CHECK(contains(log.texts_containing("all_normals.obj").at(0), "normals"));
}

TEST_CASE("log: a clamped steering input warns once per vehicle") {
  CapturedLog log(LogLevel::Warning);
  World world;
  const BicycleParams params{};
  const BodyId a = world.add_vehicle(Pose{}, params);
  const BodyId b = world.add_vehicle(Pose{}, params);
  world.set_vehicle_input(a, 5, 0.5 * params.max_steer);  // within bounds: nothing
  CHECK(log.messages().empty());
  world.set_vehicle_input(a, 5, 10.0);
  world.set_vehicle_input(a, 5, -10.0);
  world.set_vehicle_input(b, 5, -2.0);
  REQUIRE(log.messages().size() == 2);
  CHECK(log.messages()[0].level == LogLevel::Warning);
  CHECK(contains(log.messages()[0].text, "vehicle " + std::to_string(a)));
  CHECK(contains(log.messages()[0].text, "clamped"));
  CHECK(contains(log.messages()[1].text, "vehicle " + std::to_string(b)));
}

namespace {

// A wall 20 m ahead, a body moving towards it, a small depth camera (10 Hz)
// and an IMU (100 Hz) on the body: frames of both kinds to count.
struct SmallRig {
  Scene scene;
  World world;
  std::shared_ptr<DepthCamera> camera;
  std::shared_ptr<Imu> imu;
  uint64_t frames_seen = 0;  // by the outputs' callbacks, independently of Progress

  SmallRig() {
    const MeshId box = scene.add_mesh(make_box({0.5f, 20.0f, 20.0f}), "wall");
    scene.add_instance(box, Eigen::Affine3f(Eigen::Translation3f(20.5f, 0, 0)));
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{1.0, 0, 0}, {0, 0, 0}});
    DepthCameraParams p;
    p.width = 8;
    p.height = 8;
    p.hfov = 0.2;
    camera = std::make_shared<DepthCamera>("cam", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
    imu = std::make_shared<Imu>("imu", Mount{body, Pose{}}, SensorTiming{.rate = 100}, ImuParams{});
    for (Sensor* s : {static_cast<Sensor*>(camera.get()), static_cast<Sensor*>(imu.get())}) {
      s->output().set_history(1);
      s->output().on_frame([this](const Frame&) { ++frames_seen; });
    }
  }
};

}  // namespace

TEST_CASE("progress: with interval 0 every update reports, times increase, counts match the outputs") {
  SmallRig rig;
  std::vector<Progress> reports;
  std::vector<uint64_t> seen_then;
  ManagerOptions options{.seed = 3};
  options.progress_interval = 0;
  options.progress = [&](const Progress& p) {
    reports.push_back(p);
    seen_then.push_back(rig.frames_seen);
  };
  SensorManager manager(rig.scene, rig.world, test::devices(), options);
  manager.add_sensor(rig.camera);
  manager.add_sensor(rig.imu);
  constexpr int kSteps = 100;
  manager.update();
  for (int i = 0; i < kSteps; ++i) {
    rig.world.step(0.01);
    manager.update();
  }
  manager.flush();

  REQUIRE(reports.size() == size_t(kSteps) + 2);  // every update, then the flush
  for (size_t i = 0; i < reports.size(); ++i) {
    CAPTURE(i);
    const Progress& p = reports[i];
    CHECK(p.simulated_start == 0.0);
    CHECK(p.frames_delivered == seen_then[i]);
    CHECK(p.final == (i + 1 == reports.size()));
    if (i + 1 < reports.size()) CHECK(p.updates == i + 1);
    if (i == 0) continue;
    const Progress& q = reports[i - 1];
    if (!p.final) CHECK(p.simulated_time > q.simulated_time);
    CHECK(p.wall_seconds >= q.wall_seconds);
    CHECK(p.frames_delivered >= q.frames_delivered);
  }
  const Progress& last = reports.back();
  CHECK(last.simulated_time == doctest::Approx(rig.world.time()));
  CHECK(last.frames_in_flight == 0);
  CHECK(last.frames_delivered == rig.camera->output().delivered() + rig.imu->output().delivered());
  CHECK(last.frames_delivered > 100);  // 1 s of a 100 Hz IMU and a 10 Hz camera
  CHECK(last.wall_seconds > 0);
  CHECK(last.real_time_factor() == doctest::Approx(1.0 / last.wall_seconds));
}

TEST_CASE("progress: a long interval reports at the first update and at flush only; bad intervals are refused") {
  SmallRig rig;
  std::vector<Progress> reports;
  ManagerOptions options;
  options.progress_interval = 1e6;
  options.progress = [&](const Progress& p) { reports.push_back(p); };
  SensorManager manager(rig.scene, rig.world, test::devices(), options);
  manager.add_sensor(rig.camera);
  manager.update();
  for (int i = 0; i < 30; ++i) {
    rig.world.step(0.01);
    manager.update();
  }
  manager.flush();
  REQUIRE(reports.size() == 2);
  CHECK(reports[0].updates == 1);
  CHECK_FALSE(reports[0].final);
  CHECK(reports[1].updates == 31);
  CHECK(reports[1].final);
  CHECK(reports[1].simulated_time == doctest::Approx(0.3));

  for (double bad : {-1.0, std::nan(""), HUGE_VAL}) {
    ManagerOptions o;
    o.progress_interval = bad;
    CHECK_THROWS_AS(SensorManager(rig.scene, rig.world, test::devices(), o), Error);
  }
}

TEST_CASE("log: the manager's plan is reported at the first update (info)") {
  SmallRig rig;
  CapturedLog log(LogLevel::Info);
  SensorManager manager(rig.scene, rig.world, test::devices(), {.name = "car 7"});
  manager.add_sensor(rig.camera);
  manager.add_sensor(rig.imu);
  CHECK(log.texts_containing("plan:").empty());
  manager.update();
  const auto plans = log.texts_containing("plan:");
  REQUIRE(plans.size() == 1);
  CHECK(contains(plans[0], "'car 7'"));
  CHECK(contains(plans[0], "0 cam, 1 imu"));
  CHECK(contains(plans[0], manager.plan().describe()));
  rig.world.step(0.01);
  manager.update();
  CHECK(log.texts_containing("plan:").size() == 1);  // once
}

TEST_CASE("log: in a fresh process SENSORCL_LOG is read at the first use; the main job's --progress") {
  test::TempDir dir("sensorcl-log-tools");
  write_text(dir / "tri.obj", "v 0 0 5\nv 5 0 5\nv 0 5 5\nf 1 2 3\n");
  write_text(dir / "rays.txt", "1 1 0 0 0 1\n");
  const std::string raycast = test::quote(test::tool("raycast")) + " tri.obj rays.txt --out rc";

  const auto bogus = test::run_process(dir, "SENSORCL_LOG=chatty " + raycast);
  CHECK(bogus.code == 0);
  const auto lines = test::lines_of(bogus.err);
  REQUIRE(lines.size() == 1);
  CHECK(lines[0].rfind("sensorcl: warning: SENSORCL_LOG='chatty' is not a log level", 0) == 0);

  const auto quiet = test::run_process(dir, raycast);
  CHECK(quiet.code == 0);
  CHECK(quiet.err.empty());

  const auto info = test::run_process(dir, "SENSORCL_LOG=info " + raycast);
  CHECK(info.code == 0);
  INFO(info.err);
  CHECK(contains(info.err, "sensorcl: info: loaded mesh tri.obj: 3 vertices, 1 triangles"));
  CHECK(contains(info.err, "sensorcl: info: opened device 0"));
  CHECK(contains(info.err, "sensorcl: info: device 0 ("));
  for (const std::string& line : test::lines_of(info.err)) CHECK(line.rfind("sensorcl: info: ", 0) == 0);

  // The main job: progress lines on stderr (not a terminal here: one per
  // report, the last with the full simulated time), nothing else there.
  const auto job = test::run_process(
      dir, test::quote(test::tool("quickstart")) +
               " --seconds 0.2 --width 16 --height 9 --hood-width 32 --hood-height 18 --progress --out qs");
  REQUIRE(job.code == 0);
  const auto progress = test::lines_of(job.err);
  INFO(job.err);
  REQUIRE(progress.size() >= 2);
  for (const std::string& line : progress) {
    CHECK(line.rfind("quickstart: ", 0) == 0);
    CHECK(contains(line, " of 0.20 s simulated, "));
    CHECK_FALSE(contains(line, "warning"));
  }
  CHECK(progress.back().rfind("quickstart: 0.20 of 0.20 s simulated", 0) == 0);
}
