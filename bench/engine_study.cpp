// Study `engine`: what the sensor manager costs around the ray caster.
//
// The rig: 16 depth cameras (320x180, hfov 90 deg, pitched 10 deg down, yawed
// 22.5 deg apart) on one kinematic-bicycle vehicle driving straight through
// the reference scene at 10 m/s; even cameras at 30 Hz, odd ones at 10 Hz,
// every frame available `kLag` after its start; dynamics stepped at 100 Hz.
//
// 1. Scheduling overhead. The rig on one PoCL device with two threads
//    (config a: POCL_DEVICES=pthread, POCL_MAX_PTHREAD_COUNT=2) and on two
//    PoCL devices with one thread each (config b: POCL_DEVICES="pthread
//    pthread", POCL_MAX_PTHREAD_COUNT=1). PoCL reads these at start-up, so
//    every run is a child process (bench/child_process.hpp: this binary
//    again, `engine` with the child's spec in SENSORCL_BENCH_CHILD, a hidden
//    worker that runs one rig and prints one result line). PoCL's pthread driver has one
//    thread pool per process, so b's two devices share a single thread; the
//    headline therefore uses c, POCL_DEVICES="basic basic" (each device's
//    kernels run on the engine's worker thread of that device: one thread
//    per device), ratio = wall(a) / wall(c). Controls: b, and d, "pthread
//    pthread" over a pool of two (a's compute, two devices).
// 2. Asynchrony. The rig on the default PoCL device with a busy-wait of D ms
//    per dynamics step (a heavy physics step): T_render (D = 0), T_dyn (the
//    stepping alone, no sensors) and T_both (rig with D) give the share of
//    dynamics time hidden behind rendering. D defaults to kDefaultBusyMs;
//    SENSORCL_ENGINE_BUSY_MS overrides it.
//
// Timing: each run first simulates kWarmup seconds (kernel builds or PoCL
// cache loads, geometry upload, worker start-up), flushes, and only then
// times its `sim` seconds (stepping, updates and the final flush; 10 by
// default, --sim-seconds). Runs are repeated alternating the configurations;
// the best of each is reported: engine.csv has one row per configuration
// (the best run, and every round's wall time), engine.png its wall time per
// simulated second, engine.md the table and the findings.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "bench/child_process.hpp"
#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/opencl.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/depth_camera.hpp"

namespace sensorcl::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

constexpr const char* kStudy = "engine";
constexpr const char* kBusyEnv = "SENSORCL_ENGINE_BUSY_MS";
constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 0.01;             // dynamics step, s (100 Hz)
constexpr double kWarmup = 0.1;          // simulated seconds run before timing
constexpr double kLag = 0.1;             // frame availability after its start, s
constexpr double kDefaultBusyMs = 5.0;   // busy-wait per dynamics step in part 2
constexpr double kSpeed = 10.0;          // vehicle, m/s
constexpr double kStartX = -20.0;        // vehicle start, m (drives along +x at y = 0)
constexpr uint32_t kWidth = 320, kHeight = 180;
constexpr int kCameras = 16;

void spin_for(double ms) {
  if (ms <= 0) return;
  const auto until = Clock::now() + std::chrono::duration<double, std::milli>(ms);
  while (Clock::now() < until) {
  }
}

// --- The rig (run inside a child) ---------------------------------------------

struct RigSpec {
  std::string label;  // for messages
  size_t devices = 1;
  double sim = 2.0;      // timed simulated seconds
  double busy_ms = 0.0;  // busy-wait per dynamics step
};

struct RigResult {
  size_t devices = 0;
  std::vector<unsigned> compute_units;  // per device
  std::string device_name;
  double setup = 0;    // scene build, device open, manager, warm-up (wall s)
  double wall = 0;     // timed segment (wall s)
  double blocked = 0;  // of which inside update() and flush()
  double cpu = 0;      // CPU seconds of all threads during the timed segment
  size_t threads = 0;  // threads of the process at the end of the timed segment
  uint64_t frames = 0, rays = 0;
  std::vector<uint64_t> frames_per_device;
  std::vector<uint64_t> scene_updates;  // per device, top levels uploaded
  std::vector<double> kernel_seconds;  // per device, device time of the camera kernels
  std::vector<double> device_cost;     // per device, the plan's rays per simulated second
  std::vector<double> plan_updates;    // per device, the plan's scene updates per simulated second
  double hit_share = 0;                // pixels with a finite range in the newest frames (sanity)
  std::string plan;
};

int steps_for(double seconds) { return static_cast<int>(std::lround(seconds / kDt)); }

RigResult run_rig(const RigSpec& spec, const StudyOptions& opt) {
  const auto t_setup = Clock::now();
  DeviceSelector sel;
  sel.kind = opt.device_kind == "any" ? DeviceKind::Cpu : parse_device_kind(opt.device_kind);
  if (sel.kind != DeviceKind::Cpu)
    throw Error("this study measures PoCL CPU devices; use --device-kind cpu or any", "engine");
  sel.max_devices = static_cast<unsigned>(spec.devices);
  DeviceSet devices = DeviceSet::open(sel);
  if (devices.size() != spec.devices)
    throw Error("config " + spec.label + " wants " + std::to_string(spec.devices) + " devices but " +
                    std::to_string(devices.size()) + " opened (check POCL_DEVICES)",
                "engine");

  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  // The vehicle keeps its height: 2 m above the highest ground along its path.
  const double path_end = kStartX + kSpeed * (kWarmup + spec.sim) + 2.0;
  float ground = -1e30f;
  for (double x = kStartX - 2.0; x <= path_end; x += 0.5)
    for (double y = -3.0; y <= 3.0; y += 0.5) ground = std::max(ground, info.ground_height(float(x), float(y)));
  World world;
  Pose start;
  start.position = {kStartX, 0.0, ground + 2.0};
  const BodyId car = world.add_vehicle(start, BicycleParams{});
  world.set_vehicle_input(car, kSpeed, 0.0);

  SensorManager manager(scene, world, devices, {.seed = opt.seed});
  std::vector<std::shared_ptr<DepthCamera>> cams;
  for (int i = 0; i < kCameras; ++i) {
    Pose mount;
    mount.orientation = Eigen::AngleAxisd(2.0 * kPi * i / kCameras, Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(10.0 * kPi / 180.0, Eigen::Vector3d::UnitY());
    const SensorTiming timing{.rate = i % 2 == 0 ? 30.0 : 10.0, .lag = kLag};
    cams.push_back(std::make_shared<DepthCamera>("cam" + std::to_string(i), Mount{car, mount}, timing,
                                                 DepthCameraParams{kWidth, kHeight, kPi / 2, 200.0}));
    cams.back()->output().set_history(1);  // bounded memory; frames are not read
    manager.add_sensor(cams.back());
  }

  RigResult r;
  r.devices = devices.size();
  for (auto& d : devices) r.compute_units.push_back(d->info().compute_units);
  r.device_name = devices[0].info().name;
  r.plan = manager.plan().describe();
  r.device_cost = manager.plan().device_cost;
  r.plan_updates = manager.plan().device_updates_per_second;

  double blocked = 0;
  auto step = [&] {
    world.step(kDt);
    spin_for(spec.busy_ms);
    const auto t = Clock::now();
    manager.update();
    blocked += seconds_since(t);
  };
  auto kernel_seconds = [&] {
    std::vector<double> s;
    for (auto& d : devices) {
      const auto stats = d->stats();
      const auto it = stats.find("depth camera");
      s.push_back(it == stats.end() ? 0.0 : it->second.seconds);
    }
    return s;
  };
  auto frames_per_device = [&] {
    std::vector<uint64_t> f;
    for (const auto& rep : manager.report()) f.push_back(rep.frames_rendered);
    return f;
  };
  auto updates_per_device = [&] {
    std::vector<uint64_t> u;
    for (const auto& rep : manager.report()) u.push_back(rep.scene_updates);
    return u;
  };

  for (int i = 0, n = steps_for(kWarmup); i < n; ++i) step();
  manager.flush();
  const auto frames0 = frames_per_device();
  const auto updates0 = updates_per_device();
  const auto kernel0 = kernel_seconds();
  r.setup = seconds_since(t_setup);

  blocked = 0;
  const double cpu0 = process_cpu_seconds();
  const auto t0 = Clock::now();
  for (int i = 0, n = steps_for(spec.sim); i < n; ++i) step();
  const auto tf = Clock::now();
  r.threads = process_threads();
  manager.flush();
  blocked += seconds_since(tf);
  r.wall = seconds_since(t0);
  r.cpu = process_cpu_seconds() - cpu0;
  r.blocked = blocked;

  const auto frames1 = frames_per_device();
  const auto updates1 = updates_per_device();
  const auto kernel1 = kernel_seconds();
  for (size_t d = 0; d < frames1.size(); ++d) {
    r.frames_per_device.push_back(frames1[d] - frames0[d]);
    r.frames += frames1[d] - frames0[d];
    r.scene_updates.push_back(updates1[d] - updates0[d]);
    r.kernel_seconds.push_back(kernel1[d] - kernel0[d]);
  }
  r.rays = r.frames * uint64_t(kWidth) * kHeight;
  size_t hits = 0, pixels = 0;
  for (auto& cam : cams)
    if (const auto f = cam->output().newest())
      if (const Channel* c = f->find("range")) {
        for (float v : c->floats()) hits += std::isfinite(v);
        pixels += c->size();
      }
  r.hit_share = pixels ? double(hits) / pixels : 0.0;
  return r;
}

// --- Child protocol (bench/child_process.hpp) ----------------------------------

using ChildEnv = std::vector<std::pair<std::string, std::string>>;  // set in the child's environment

Fields encode(const RigSpec& s) {
  return {{"label", s.label}, {"devices", std::to_string(s.devices)}, {"sim", cell(s.sim)}, {"busy_ms", cell(s.busy_ms)}};
}

int child_main(const std::string& text, const StudyOptions& opt) {
  const std::string where = "engine child";
  const Fields f = decode_spec(text);
  RigSpec spec;
  spec.label = f.count("label") ? f.at("label") : "?";
  spec.devices = static_cast<size_t>(field_number(f, "devices", where));
  spec.sim = field_number(f, "sim", where);
  spec.busy_ms = field_number(f, "busy_ms", where);
  RigResult r;
  try {
    r = run_rig(spec, opt);
  } catch (const cl::Error& e) {
    throw opencl_error("OpenCL error", e, where);
  }
  auto n = [](double v) {
    std::ostringstream s;
    s << std::setprecision(9) << v;
    return s.str();
  };
  print_child_result({{"devices", std::to_string(r.devices)},
                      {"cus", join(r.compute_units)},
                      {"setup", n(r.setup)},
                      {"wall", n(r.wall)},
                      {"cpu", n(r.cpu)},
                      {"threads", std::to_string(r.threads)},
                      {"blocked", n(r.blocked)},
                      {"frames", std::to_string(r.frames)},
                      {"rays", std::to_string(r.rays)},
                      {"frames_per_device", join(r.frames_per_device)},
                      {"scene_updates", join(r.scene_updates)},
                      {"kernel_seconds", join(r.kernel_seconds)},
                      {"device_cost", join(r.device_cost)},
                      {"plan_updates", join(r.plan_updates)},
                      {"hit_share", n(r.hit_share)},
                      {"device", r.device_name},
                      {"plan", r.plan}});
  return 0;
}

// Runs one rig in a child with `env` set (PoCL's variables).
Fields run_child(const RigSpec& spec, const ChildEnv& env, const StudyOptions& opt) {
  ChildRun run;
  run.study = kStudy;
  run.label = spec.label;
  run.spec = encode(spec);
  run.env = env;
  run.timeout_seconds = 120.0 + 30.0 * spec.sim;
  return sensorcl::bench::run_child(run, opt);
}

// --- The parent ---------------------------------------------------------------

struct Run {
  std::string config;  // CSV name
  size_t devices = 1;
  unsigned threads = 0;  // per device
  double sim = 0, wall = 0, blocked = 0, cpu = 0, hit_share = 0;
  size_t process_threads = 0;
  uint64_t frames = 0, rays = 0;
  std::vector<uint64_t> frames_per_device, scene_updates;
  std::vector<double> kernel_seconds;
  std::vector<double> device_cost, plan_updates;
  std::string plan, device;
  double busy_ms = 0;
};

Run to_run(const std::string& config, double sim, const Fields& f, const RigSpec& spec) {
  const std::string where = "engine child result";
  Run r;
  r.config = config;
  r.sim = sim;
  r.busy_ms = spec.busy_ms;
  r.devices = static_cast<size_t>(field_number(f, "devices", where));
  const auto cus = split_numbers<unsigned>(field_text(f, "cus", where));
  r.threads = cus.empty() ? 0 : cus[0];
  r.wall = field_number(f, "wall", where);
  r.blocked = field_number(f, "blocked", where);
  r.cpu = field_number(f, "cpu", where);
  r.hit_share = field_number(f, "hit_share", where);
  r.process_threads = static_cast<size_t>(field_number(f, "threads", where));
  r.frames = static_cast<uint64_t>(field_number(f, "frames", where));
  r.rays = static_cast<uint64_t>(field_number(f, "rays", where));
  r.frames_per_device = split_numbers<uint64_t>(field_text(f, "frames_per_device", where));
  r.scene_updates = split_numbers<uint64_t>(field_text(f, "scene_updates", where));
  r.kernel_seconds = split_numbers<double>(field_text(f, "kernel_seconds", where));
  r.device_cost = split_numbers<double>(field_text(f, "device_cost", where));
  r.plan_updates = split_numbers<double>(field_text(f, "plan_updates", where));
  r.plan = field_text(f, "plan", where);
  r.device = f.count("device") ? f.at("device") : "";
  if (r.devices != spec.devices) throw Error("child opened " + std::to_string(r.devices) + " devices", kStudy);
  return r;
}

void check_threads(const Run& r, unsigned want) {
  if (r.threads != want)
    throw Error("config " + r.config + ": PoCL reports " + std::to_string(r.threads) + " compute units per device, " +
                    std::to_string(want) + " wanted (POCL_MAX_PTHREAD_COUNT not honoured?)",
                kStudy);
}

// Dynamics alone: the same vehicle stepped with the busy-wait, no sensors.
double dynamics_only(double sim, double busy_ms) {
  World world;
  const BodyId car = world.add_vehicle(Pose{}, BicycleParams{});
  world.set_vehicle_input(car, kSpeed, 0.0);
  const auto t0 = Clock::now();
  for (int i = 0, n = steps_for(sim); i < n; ++i) {
    world.step(kDt);
    spin_for(busy_ms);
  }
  return seconds_since(t0);
}

const Run& best_of(const std::vector<Run>& runs, const std::string& config) {
  const Run* best = nullptr;
  for (const auto& r : runs)
    if (r.config == config && (!best || r.wall < best->wall)) best = &r;
  if (!best) throw Error("no run of " + config, kStudy);
  return *best;
}

int run_parent(const StudyOptions& opt) {
  if (opt.device_kind != "any" && opt.device_kind != "cpu")
    throw Error("this study measures PoCL CPU devices; use --device-kind cpu or any", kStudy);
  const double sim = opt.sim(10.0, 0.3);
  const int reps = opt.quick ? 1 : 3;
  double busy_ms = kDefaultBusyMs;
  if (const char* b = std::getenv(kBusyEnv)) {
    char* end = nullptr;
    busy_ms = std::strtod(b, &end);
    if (end == b || *end || !(busy_ms > 0) || busy_ms > 1000)
      throw Error(std::string("bad ") + kBusyEnv + " '" + b + "' (milliseconds, in (0, 1000])", kStudy);
  }

  const RigSpec spec_a{"a", 1, sim, 0.0}, spec_b{"b", 2, sim, 0.0};
  const ChildEnv env_a{{"POCL_DEVICES", "pthread"}, {"POCL_MAX_PTHREAD_COUNT", "2"}};
  const ChildEnv env_b{{"POCL_DEVICES", "pthread pthread"}, {"POCL_MAX_PTHREAD_COUNT", "1"}};
  const RigSpec spec_render{"render", 1, sim, 0.0}, spec_both{"both", 1, sim, busy_ms};
  const ChildEnv env_default{};
  const ChildEnv env_one{{"POCL_DEVICES", "pthread"}, {"POCL_MAX_PTHREAD_COUNT", "1"}};

  const std::string load_before = load_average();
  const double machine0 = machine_busy_seconds(), own0 = own_cpu_seconds();
  const auto study_start = Clock::now();
  std::vector<Run> runs;
  std::cout << std::fixed << std::setprecision(3);
  auto note = [](const Run& r) {
    std::cout << r.config << ": " << r.devices << "x" << r.threads << " threads, " << r.frames << " frames in "
              << r.wall << " s wall (" << r.wall / r.sim << " s per simulated s, "
              << r.rays / r.wall * 1e-6 << " Mrays/s; main thread in update/flush " << r.blocked << " s)\n";
  };
  Progress progress(kStudy, size_t(reps) * 9);
  // Part 1: a and b as the issue asks, plus two controls (see the Markdown):
  // c, two PoCL "basic" devices, each running its kernels on the engine's
  // worker thread of that device, and d, two pthread devices over PoCL's one
  // process-wide pool of two threads. Alternated, so that a slow moment of
  // the shared machine does not hit one configuration only.
  struct Config {
    const char* name;
    RigSpec spec;
    ChildEnv env;
    unsigned threads;  // compute units per device PoCL must report
  };
  const RigSpec spec_c{"c", 2, sim, 0.0}, spec_d{"d", 2, sim, 0.0};
  const ChildEnv env_c{{"POCL_DEVICES", "basic basic"}};
  const ChildEnv env_d{{"POCL_DEVICES", "pthread pthread"}, {"POCL_MAX_PTHREAD_COUNT", "2"}};
  const std::vector<Config> part1 = {
      {"a-1x2", spec_a, env_a, 2},
      {"b-2x1", spec_b, env_b, 1},
      {"c-2x1-basic", spec_c, env_c, 1},
      {"d-2x2-shared-pool", spec_d, env_d, 2},
  };
  auto step = [&](const std::string& name, int i) {
    progress.step(name + (reps > 1 ? " (round " + std::to_string(i + 1) + ")" : ""));
  };
  for (int i = 0; i < reps; ++i)
    for (const Config& c : part1) {
      step(c.name, i);
      runs.push_back(to_run(c.name, sim, run_child(c.spec, c.env, opt), c.spec));
      check_threads(runs.back(), c.threads);
      note(runs.back());
    }
  // Part 2: render / both alternating, on PoCL's default device and, for
  // comparison, on a 1-thread device that leaves a core to the dynamics;
  // dynamics alone in this process.
  std::vector<double> t_dyn;
  for (int i = 0; i < reps; ++i) {
    step("async-render", i);
    runs.push_back(to_run("async-render", sim, run_child(spec_render, env_default, opt), spec_render));
    note(runs.back());
    step("async-both", i);
    runs.push_back(to_run("async-both", sim, run_child(spec_both, env_default, opt), spec_both));
    note(runs.back());
    step("async-render-1thread", i);
    runs.push_back(to_run("async-render-1thread", sim, run_child(spec_render, env_one, opt), spec_render));
    check_threads(runs.back(), 1);
    note(runs.back());
    step("async-both-1thread", i);
    runs.push_back(to_run("async-both-1thread", sim, run_child(spec_both, env_one, opt), spec_both));
    note(runs.back());
    step("async-dynamics", i);
    t_dyn.push_back(dynamics_only(sim, busy_ms));
    std::cout << "async-dynamics: " << steps_for(sim) << " steps with " << busy_ms << " ms busy-wait each in "
              << t_dyn.back() << " s wall\n";
  }
  const double dyn = *std::min_element(t_dyn.begin(), t_dyn.end());

  const std::string load_after = load_average();
  const double study_wall = seconds_since(study_start);
  const double others =
      std::max(0.0, (machine_busy_seconds() - machine0) - (own_cpu_seconds() - own0));  // CPU s of other work
  const std::string noise_line = "other work on the machine during the study: " + fmt(others, 1) + " CPU s in " +
                                 fmt(study_wall, 1) + " s (" + fmt(others / study_wall, 2) + " cores on average)";
  const Run& a = best_of(runs, "a-1x2");
  const Run& b = best_of(runs, "b-2x1");
  const double ratio = a.wall / b.wall;
  const Run& c = best_of(runs, "c-2x1-basic");
  const Run& d = best_of(runs, "d-2x2-shared-pool");
  const Run& render = best_of(runs, "async-render");
  const Run& both = best_of(runs, "async-both");
  const Run& render1 = best_of(runs, "async-render-1thread");
  const Run& both1 = best_of(runs, "async-both-1thread");
  auto hidden_share = [&](double t_render, double t_both) {
    return std::clamp((t_render + dyn - t_both) / std::min(t_render, dyn), 0.0, 1.0);
  };
  const double hidden = hidden_share(render.wall, both.wall);
  const double hidden1 = hidden_share(render1.wall, both1.wall);
  const int steps = steps_for(sim);

  // The headline: two devices with a thread each (PoCL's "basic" driver runs
  // a device's kernels on the worker thread that drives it) against one
  // device with two threads. Two "pthread" devices share one PoCL thread pool
  // of POCL_MAX_PTHREAD_COUNT threads, so b has one thread in all (control).
  const std::string ratio_line = "ratio devices-2x1-vs-1x2 " + fmt(a.wall / c.wall);
  const std::string ratio_c_line = "control devices-2x1pthread-sharedpool-vs-1x2 " + fmt(ratio);
  const std::string ratio_d_line = "control devices-2x2sharedpool-vs-1x2 " + fmt(a.wall / d.wall);
  const std::string hidden_line = "hidden-dynamics-share " + fmt(hidden);
  const std::string times_line = "T_render " + fmt(render.wall) + " s, T_dyn " + fmt(dyn) + " s, T_both " +
                                 fmt(both.wall) + " s (D = " + fmt(busy_ms, 2) + " ms x " + std::to_string(steps) +
                                 " steps)";
  const std::string hidden1_line = "hidden-dynamics-share-free-core " + fmt(hidden1);
  const std::string times1_line = "T_render " + fmt(render1.wall) + " s, T_dyn " + fmt(dyn) + " s, T_both " +
                                  fmt(both1.wall) + " s (1-thread device)";
  for (const auto& l : {noise_line, ratio_line, ratio_c_line, ratio_d_line, hidden_line, times_line, hidden1_line,
                        times1_line})
    std::cout << l << "\n";

  // One row per configuration: its best run, and every round's wall time.
  auto busiest = [](const Run& r) {
    return r.kernel_seconds.empty() ? 0.0 : *std::max_element(r.kernel_seconds.begin(), r.kernel_seconds.end());
  };
  auto slash = [](const auto& v, int precision) {
    std::string out;
    for (size_t i = 0; i < v.size(); ++i) out += (i ? " / " : "") + fmt(double(v[i]), precision);
    return out;
  };
  StudyReport report(kStudy, {"config", "config_index", "part", "threads_per_device", "busy_ms", "rounds",
                              "wall_all_rounds", "frames", "frames_per_device", "scene_uploads_per_device",
                              "kernel_s_per_device", "busiest_device_busy", "cpu_cores_busy", "update_flush_s",
                              "process_threads", "dynamics_only_s"});
  const char* order[] = {"a-1x2", "b-2x1", "c-2x1-basic", "d-2x2-shared-pool",
                         "async-render", "async-both", "async-render-1thread", "async-both-1thread"};
  for (size_t i = 0; i < std::size(order); ++i) {
    const Run& r = best_of(runs, order[i]);
    std::vector<double> walls;
    for (const Run& x : runs)
      if (x.config == r.config) walls.push_back(x.wall);
    const bool async = r.config.rfind("async", 0) == 0;
    report.add({r.config, cell(uint64_t(i + 1)), async ? "asynchrony" : "overhead", cell(uint64_t(r.threads)),
                cell(r.busy_ms), cell(uint64_t(walls.size())), slash(walls, 3), cell(r.frames),
                slash(r.frames_per_device, 0), slash(r.scene_updates, 0), slash(r.kernel_seconds, 3),
                cell(busiest(r) / r.wall), cell(r.cpu / r.wall), cell(r.blocked), cell(uint64_t(r.process_threads)),
                async ? cell(dyn) : ""},
               Measurement{r.sim, r.wall, double(r.rays), r.devices});
  }
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "config_index",
                                .y = "wall_per_sim_second",
                                .series = "config",
                                .title = "engine: 16-camera rig, wall seconds per simulated second (best of " +
                                         std::to_string(reps) + ")",
                                .x_label = "configuration",
                                .y_label = "wall s per simulated s"});

  std::ostringstream intro, md;
  intro << "Rig: " << kCameras << " depth cameras " << kWidth << "x" << kHeight
        << " (hfov 90 deg) on a vehicle driving at " << kSpeed << " m/s through the reference scene (seed " << opt.seed
        << "), 8 at 30 Hz and 8 at 10 Hz, frame lag " << kLag << " s, dynamics at " << 1.0 / kDt << " Hz; " << sim
        << " simulated seconds timed per run, best of " << reps << (opt.quick ? " (quick run)" : "")
        << ". Device: " << a.device << "; " << hardware_threads() << " hardware threads; "
        << fmt(100.0 * a.hit_share, 0)
        << "% of the pixels of the cameras' last frames hit the scene; 1-minute load average " << load_before
        << " before the study, " << load_after << " after; " << noise_line
        << " - other work slows the runs it overlaps.\n\n"
        << "Warm-up: every run (a child process) first simulates " << kWarmup
        << " s that are not timed - kernel build or PoCL cache load, geometry upload, worker start-up - then "
           "flushes and times stepping, updates and the final flush. No separate warm-up child.\n\n"
        << "One row per configuration: its best round (wall_all_rounds: every round). cpu_cores_busy: CPU time of "
           "all the child's threads over its wall time. process_threads: the child's threads at the end of the "
           "timed segment - the main thread, one worker per used device, and PoCL's pool. kernel_s_per_device: "
           "device time of the camera kernels (profiling events). busiest_device_busy: its kernel time over the "
           "wall time; the rest it waited for the host (uploads, launches, read-backs, or a thread not scheduled) "
           "or, with a shared pool, for the other device. update_flush_s: the main thread inside update() and "
           "flush(). dynamics_only_s (asynchrony rows): T_dyn, the stepping with the busy-wait alone.";
  double cost_sum = 0, cost_max = 0;
  for (double v : b.device_cost) cost_sum += v, cost_max = std::max(cost_max, v);
  const double fair = b.device_cost.empty() ? 0 : cost_sum / b.device_cost.size();
  std::string costs;
  for (size_t i = 0; i < b.device_cost.size(); ++i) costs += (i ? " / " : "") + fmt(b.device_cost[i] * 1e-6, 2);
  md << "## 1. Scheduling overhead: two 1-thread devices against one 2-thread device\n\n    " << ratio_line
     << "\n    " << ratio_c_line << "\n    " << ratio_d_line
     << "\n\nratio = best wall(a) / best wall(c); >= 0.9 is the target (two 1-thread devices must not lose to one "
        "2-thread device by more than 10%). Each configuration runs in its own process:\n\n"
        "- a-1x2: POCL_DEVICES=pthread POCL_MAX_PTHREAD_COUNT=2 - one device, two threads.\n"
        "- c-2x1-basic (the headline): POCL_DEVICES=\"basic basic\" - two devices whose kernels run on the thread "
        "that waits for them, i.e. on the engine's worker thread of each device: really one thread per device.\n"
        "- b-2x1 (control): POCL_DEVICES=\"pthread pthread\" POCL_MAX_PTHREAD_COUNT=1 - two devices that share "
        "one PoCL thread (see below).\n"
        "- d-2x2-shared-pool (control): POCL_DEVICES=\"pthread pthread\" POCL_MAX_PTHREAD_COUNT=2 - two devices "
        "over the same two pool threads as a.\n\n"
     << "**b does not have two threads.** PoCL's pthread driver starts one thread pool per process, sized by "
        "POCL_MAX_PTHREAD_COUNT when the first pthread device is initialised, and every pthread device queues "
        "its work there. In b the two devices share one thread: the child has "
     << b.process_threads << " threads (main, " << b.devices << " device workers, pool) against a's "
     << a.process_threads << " (main, 1 worker, pool), and keeps " << fmt(b.cpu / b.wall, 2)
     << " cores busy against a's " << fmt(a.cpu / a.wall, 2)
     << ". So b/a compares one compute thread with two and mostly measures PoCL's 2-thread speed-up, not the "
        "engine. The controls separate the two: c gives each device its own thread (" << fmt(c.cpu / c.wall, 2)
     << " cores busy), d gives two devices exactly a's pool, so a/d is the engine's cost of driving two devices "
        "instead of one (two workers, two scene copies and uploads, the split plan) with the compute held "
        "equal.\n\n"
     << "Plan of a (1 device):\n\n";
  std::istringstream pa(a.plan), pb(b.plan);
  for (std::string l; std::getline(pa, l);) md << "    " << l << "\n";
  md << "\nPlan of b, c and d (2 devices; the plan depends only on the sensors and the device count):\n\n";
  for (std::string l; std::getline(pb, l);) md << "    " << l << "\n";
  const double imbalance = fair > 0 ? cost_max / fair : 0;
  md << "\nBalance: with two devices the plan gives them " << costs
     << " Mrays per simulated second against a fair share of " << fmt(fair * 1e-6, 2)
     << ", so the busier device carries " << fmt(imbalance, 2)
     << "x the fair share (1.00 is perfect balance; the scheduler deals a group that does not fit whole sensor "
        "by sensor, so devices differ by at most one sensor's cost). With a thread per device (c) the busier "
        "device was busy "
     << fmt(100.0 * busiest(c) / c.wall, 0) << "% of the wall time.\n\n";
  auto per_sim = [](const Run& r) {
    std::string out;
    for (size_t i = 0; i < r.scene_updates.size(); ++i) out += (i ? " / " : "") + fmt(r.scene_updates[i] / r.sim, 0);
    return out;
  };
  md << "Scene uploads: the plan expects " << join(a.plan_updates, " / ") << " scene updates per simulated second "
        "on a's device and " << join(b.plan_updates, " / ") << " on b's; measured " << per_sim(a) << " and "
     << per_sim(b) << ": the 10 Hz frames start at moments whose top level the 30 Hz "
        "group already uploaded, which the plan's count does not see.\n\n"
     << "On a 2-core machine shared with other work the figures are noisy; compare runs taken together.\n";
  md << "\n## 2. Asynchrony: dynamics hidden behind rendering\n\n    " << hidden_line << "\n    " << times_line
     << "\n\nEach dynamics step busy-waits D ms on std::chrono::steady_clock (a heavy physics step). D comes from "
     << kBusyEnv << ", default " << kDefaultBusyMs << " ms: that makes T_dyn comparable to T_render, so the "
        "share is not lost in run-to-run noise (" << kBusyEnv << "=1 gives the issue's 1 ms example). "
        "T_render: the rig with D = 0; T_dyn: the " << steps << " steps with D alone, no sensors (in the parent "
        "process); T_both: the rig with D. Both rigs on one PoCL device with PoCL's default thread count ("
     << render.threads << "). Hidden share = (T_render + T_dyn - T_both) / min(T_render, T_dyn), clamped to "
        "[0, 1]: 1 means the dynamics ran entirely while the devices rendered, 0 means dynamics and rendering "
        "took turns. In the best T_both run the main thread still waited " << fmt(both.blocked) << " s in "
        "update()/flush() (the rendering is slower than real time, so it always ends up waiting for frames).\n\n"
     << "T_dyn of every round: " << slash(t_dyn, 3) << " s.\n\n"
     << "Overlap is possible only because frames become available " << kLag
     << " s after their start: update() submits a frame when its window closes and blocks only when a frame is "
        "due and unfinished, so the dynamics runs ahead of the devices by up to the lag. With lag 0 every frame "
        "is due the moment it is submitted, update() waits for it, and nothing overlaps (this follows from "
        "SensorManager::update(); it is not measured here).\n\n"
     << "On this machine the busy-wait is not free for the renderer: PoCL's device runs " << render.threads
     << " threads on " << hardware_threads()
     << " hardware threads, and the spinning dynamics thread takes one of them for D ms per step. While it "
        "spins the kernels run on what is left, so part of T_dyn reappears as slower rendering even when the "
        "engine overlaps perfectly. The share measured here is therefore a lower bound of the engine's "
        "asynchrony, and part of what is missing to 1 is the cores, not the engine.\n\n"
     << "The same measurement on a 1-thread PoCL device (POCL_DEVICES=pthread POCL_MAX_PTHREAD_COUNT=1), which "
        "leaves the second core to the dynamics, comes closer to the engine's own overlap (the device's worker "
        "thread still shares that core with the spinning one):\n\n    "
     << hidden1_line << "\n    " << times1_line << "\n";
  report.write_markdown(opt.out, intro.str(), md.str());
  return 0;
}

}  // namespace

int run_engine(const StudyOptions& opt) {
  try {
    if (const char* spec = child_spec(kStudy)) return child_main(spec, opt);
    return run_parent(opt);
  } catch (const Error&) {
    throw;
  } catch (const cl::Error& e) {
    throw opencl_error("OpenCL error", e, "engine");
  } catch (const std::exception& e) {
    throw Error(e.what(), "engine");
  }
}

}  // namespace sensorcl::bench
