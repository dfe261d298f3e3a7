// Study `devices`: the same heavy rig on 1, 2, ... N devices.
//
// The rig (fixed; --quick: 320x180 cameras, 1 sample per beam): 4 shaded cameras 640x360 at 30 Hz (sunlit, shadow rays,
// FOV lens; yawed 90 deg apart) and 4 HDL-32E lidars at 10 Hz with 9 samples
// per beam (sample radius 2; rolling 0.1 s scan), on the vehicle driving
// through the reference scene (bench/drive.hpp). 81 M rays per simulated
// second: the scheduler deals both groups over the devices.
//
// Devices:
//  - A machine with real devices (GPUs, or accelerators; --device-kind any
//    picks GPUs when there are any): 1 .. N of them, N = their count.
//  - A CPU-only machine (or --device-kind cpu): N PoCL devices that share
//    the cores, POCL_DEVICES="basic basic ..." - the basic driver runs each
//    device's kernels on SensorCL's worker thread of that device, so N
//    devices have N threads (a "pthread" device list would share ONE PoCL
//    thread pool per process; bench/child_process.hpp). N = 1 .. the number
//    of hardware threads; plus the baseline, one device over all of them
//    (POCL_DEVICES=pthread, POCL_MAX_PTHREAD_COUNT = cores).
//  --max-count N sets the largest device count (the rig is fixed, so the
//  study's "count" is devices); on a CPU it may exceed the cores, to see
//  what oversubscription costs.
//
// Every configuration runs in its own process (PoCL reads its device list
// at start-up; bench/child_process.hpp), configurations alternated round by
// round, best round each. Speed-up = wall(1 device) / wall(N devices), with
// 1 device = one 1-thread device on a CPU. Every run must deliver the same
// frames, or the study fails.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "bench/child_process.hpp"
#include "bench/drive.hpp"
#include "bench/report.hpp"
#include "bench/rigs.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/lidar.hpp"

namespace sensorcl::bench {
namespace {

constexpr const char* kStudy = "devices";
constexpr double kPi = 3.14159265358979323846;
constexpr int kCameras = 4, kLidars = 4;
constexpr double kCamRate = 30.0, kLidarRate = 10.0;
constexpr double kWarmup = 0.1;

// The rig's sizes: the full rig, or a fifth of its rays under --quick.
struct RigSize {
  uint32_t cam_width, cam_height;
  uint32_t lidar_radius;  // samples per beam (2r - 1)^2
  uint32_t samples() const { return (2 * lidar_radius - 1) * (2 * lidar_radius - 1); }
  std::string describe() const {
    return std::to_string(kCameras) + " cam " + std::to_string(cam_width) + "x" + std::to_string(cam_height) +
           " + " + std::to_string(kLidars) + " lidar 2250x32x" + std::to_string(samples());
  }
};
constexpr RigSize kFullRig{640, 360, 2}, kQuickRig{320, 180, 1};

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

void add_heavy_rig(Drive& drive, const RigSize& size) {
  const BodyId car = drive.vehicle();
  for (int i = 0; i < kCameras; ++i) {
    Pose mount;
    mount.position = {0.0, 0.0, 0.4};
    mount.orientation = Eigen::AngleAxisd(2.0 * kPi * i / kCameras, Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(5.0 * kPi / 180.0, Eigen::Vector3d::UnitY());
    drive.add(std::make_shared<Camera>("cam" + std::to_string(i), Mount{car, mount}, rig_timing(kCamRate),
                                       sunlit_camera(size.cam_width, size.cam_height)));
  }
  LidarParams lp = hdl32e();
  lp.sample_radius = size.lidar_radius;
  for (int i = 0; i < kLidars; ++i) {
    Pose mount;  // roof corners
    mount.position = {i < 2 ? 1.0 : -1.0, i % 2 == 0 ? 0.8 : -0.8, 0.6};
    drive.add(std::make_shared<Lidar>("lidar" + std::to_string(i), Mount{car, mount},
                                      rig_timing(kLidarRate, 1.0 / kLidarRate), lp));
  }
}

// A short form of the plan for tables: "d0 40.5M 30Hz part x2 + 10Hz part x2; d1 ...".
std::string short_plan(const Plan& plan) {
  std::ostringstream s;
  for (size_t d = 0; d < plan.device_count; ++d) {
    s << (d ? "; " : "") << "d" << d << " " << fmt(plan.device_cost[d] * 1e-6, 1) << "M";
    bool first = true;
    for (const auto& g : plan.groups) {
      if (g.device != d) continue;
      s << (first ? " " : " + ") << g.rate << "Hz" << (g.split ? " part" : "") << " x" << g.sensors.size();
      first = false;
    }
    if (first) s << " idle";
  }
  return s.str();
}

// --- One configuration (in a child) -------------------------------------------

Fields run_config(const Fields& spec, const StudyOptions& opt) {
  const std::string where = "devices child";
  const auto want = static_cast<size_t>(field_number(spec, "devices", where));
  const double sim = field_number(spec, "sim", where);
  const RigSize size = field_text(spec, "rig", where) == "quick" ? kQuickRig : kFullRig;
  DeviceSelector sel;
  sel.kind = parse_device_kind(field_text(spec, "kind", where));
  sel.max_devices = static_cast<unsigned>(want);
  DeviceSet devices = DeviceSet::open(sel);
  if (devices.size() != want)
    throw Error("wanted " + std::to_string(want) + " devices, " + std::to_string(devices.size()) +
                    " opened (check POCL_DEVICES)",
                where);

  const auto t_scene = std::chrono::steady_clock::now();
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  const double scene_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_scene).count();
  DriveSpec ds;
  ds.sim_seconds = sim;
  ds.warmup_seconds = kWarmup;
  ds.start = reference_start(info, kWarmup + sim);
  ds.seed = opt.seed;
  Drive drive(scene, devices, ds);
  add_heavy_rig(drive, size);

  std::vector<uint64_t> frames0;
  std::vector<double> kernel0;
  double cpu0 = 0;
  drive.on_timed_start([&] {
    for (const auto& rep : drive.manager().report()) frames0.push_back(rep.frames_rendered);
    kernel0 = kernel_seconds_per_device(devices);
    cpu0 = process_cpu_seconds();
  });
  const DriveResult r = drive.run();
  const double cpu = process_cpu_seconds() - cpu0;
  const auto kernel1 = kernel_seconds_per_device(devices);
  std::vector<uint64_t> frames_per_device;
  std::vector<double> kernel_per_device;
  const auto report = drive.manager().report();
  for (size_t d = 0; d < report.size(); ++d) {
    frames_per_device.push_back(report[d].frames_rendered - frames0.at(d));
    kernel_per_device.push_back(kernel1[d] - kernel0.at(d));
  }
  std::vector<unsigned> cus;
  for (auto& d : devices) cus.push_back(d->info().compute_units);

  auto n = [](double v) {
    std::ostringstream s;
    s << std::setprecision(12) << v;
    return s.str();
  };
  return {{"devices", std::to_string(devices.size())},
          {"cus", join(cus)},
          {"device", devices[0].info().name},
          {"scene", n(scene_seconds)},
          {"setup", n(r.setup_seconds)},
          {"wall", n(r.measurement.wall_seconds)},
          {"sim", n(r.measurement.sim_seconds)},
          {"rays", n(r.measurement.rays)},
          {"frames", std::to_string(r.frames)},
          {"frames_per_device", join(frames_per_device)},
          {"kernel_seconds", join(kernel_per_device)},
          {"cpu", n(cpu)},
          {"threads", std::to_string(process_threads())},
          {"plan", r.plan},
          {"plan_short", short_plan(drive.manager().plan())}};
}

// --- The parent ---------------------------------------------------------------

struct Config {
  std::string name;    // CSV config
  std::string driver;  // "basic", "pthread" (PoCL) or the device kind
  size_t devices = 1;
  unsigned threads = 0;  // per device, PoCL's compute units (0: not checked)
  std::vector<std::pair<std::string, std::string>> env;
};

struct Run {
  double wall = 0, sim = 0, rays = 0, cpu = 0, setup = 0;
  uint64_t frames = 0;
  size_t devices = 0, threads = 0;
  std::vector<unsigned> cus;
  std::vector<uint64_t> frames_per_device;
  std::vector<double> kernel_seconds;
  std::string plan, plan_short, device;
  double busiest_share() const {
    return kernel_seconds.empty() ? 0.0 : *std::max_element(kernel_seconds.begin(), kernel_seconds.end()) / wall;
  }
};

Run to_run(const Fields& f) {
  const std::string where = "devices child result";
  Run r;
  r.wall = field_number(f, "wall", where);
  r.sim = field_number(f, "sim", where);
  r.rays = field_number(f, "rays", where);
  r.cpu = field_number(f, "cpu", where);
  r.setup = field_number(f, "setup", where);
  r.frames = static_cast<uint64_t>(field_number(f, "frames", where));
  r.devices = static_cast<size_t>(field_number(f, "devices", where));
  r.threads = static_cast<size_t>(field_number(f, "threads", where));
  r.cus = split_numbers<unsigned>(field_text(f, "cus", where));
  r.frames_per_device = split_numbers<uint64_t>(field_text(f, "frames_per_device", where));
  r.kernel_seconds = split_numbers<double>(field_text(f, "kernel_seconds", where));
  r.plan = field_text(f, "plan", where);
  r.plan_short = field_text(f, "plan_short", where);
  r.device = field_text(f, "device", where);
  return r;
}

std::string repeat_word(const std::string& w, size_t n) {
  std::string s;
  for (size_t i = 0; i < n; ++i) s += (i ? " " : "") + w;
  return s;
}

int run_parent(const StudyOptions& opt) {
  // Which devices: real ones (GPUs, else accelerators) unless --device-kind
  // cpu or there are none; then PoCL CPU devices sharing the cores.
  std::string kind = opt.device_kind;
  size_t real_count = 0;
  if (kind != "cpu") {
    const auto all = DeviceSet::enumerate();
    auto count = [&](DeviceKind k) {
      return size_t(std::count_if(all.begin(), all.end(), [&](const DeviceInfo& d) { return d.kind == k; }));
    };
    if (kind == "any") {
      if (count(DeviceKind::Gpu) > 0) kind = "gpu";
      else if (count(DeviceKind::Accelerator) > 0) kind = "accelerator";
      else kind = "cpu";
    }
    if (kind != "cpu") {
      real_count = count(parse_device_kind(kind));
      if (real_count == 0) throw Error("no " + kind + " device found", kStudy);
    }
  }
  const bool pocl = kind == "cpu";
  const unsigned cores = hardware_threads();
  const size_t available = pocl ? cores : real_count;
  const size_t max_n = opt.max_count > 0 ? (pocl ? size_t(opt.max_count) : std::min<size_t>(opt.max_count, available))
                                         : available;

  std::vector<Config> configs;
  if (pocl) {
    configs.push_back({"1x" + std::to_string(cores) + "-pthread", "pthread", 1, cores,
                       {{"POCL_DEVICES", "pthread"}, {"POCL_MAX_PTHREAD_COUNT", std::to_string(cores)}}});
    for (size_t n = 1; n <= max_n; ++n)
      configs.push_back({std::to_string(n) + "x1-basic", "basic", n, 1, {{"POCL_DEVICES", repeat_word("basic", n)}}});
  } else {
    for (size_t n = 1; n <= max_n; ++n) configs.push_back({std::to_string(n) + "x" + kind, kind, n, 0, {}});
  }
  const double sim = opt.sim(10.0, 0.2);
  const RigSize& size = opt.quick ? kQuickRig : kFullRig;
  const int reps = opt.quick ? 1 : 2;

  const std::string load_before = load_average();
  const double machine0 = machine_busy_seconds(), own0 = own_cpu_seconds();
  const auto study_start = std::chrono::steady_clock::now();
  Progress progress(kStudy, configs.size() * size_t(reps));
  std::vector<std::vector<Run>> runs(configs.size());
  for (int rep = 0; rep < reps; ++rep)
    for (size_t i = 0; i < configs.size(); ++i) {
      const Config& c = configs[i];
      progress.step(c.name + (reps > 1 ? " (round " + std::to_string(rep + 1) + ")" : ""));
      ChildRun child;
      child.study = kStudy;
      child.label = c.name;
      child.spec = {{"devices", std::to_string(c.devices)}, {"kind", pocl ? "cpu" : kind}, {"sim", cell(sim)},
                    {"rig", opt.quick ? "quick" : "full"}};
      child.env = c.env;
      // A 1-thread device renders the rig at ~5 wall s per simulated s here.
      child.timeout_seconds = 180.0 + 60.0 * sim;
      Run r = to_run(run_child(child, opt));
      if (r.devices != c.devices)
        throw Error(c.name + ": the child opened " + std::to_string(r.devices) + " devices", kStudy);
      for (unsigned cu : r.cus)
        if (c.threads && cu != c.threads)
          throw Error(c.name + ": PoCL reports " + std::to_string(cu) + " compute units per device, " +
                          std::to_string(c.threads) + " wanted (POCL_DEVICES / POCL_MAX_PTHREAD_COUNT not honoured?)",
                      kStudy);
      runs[i].push_back(std::move(r));
    }
  const double study_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - study_start).count();
  const double others = std::max(0.0, (machine_busy_seconds() - machine0) - (own_cpu_seconds() - own0));
  const std::string load_after = load_average();

  // Every run must have delivered the same frames: the schedule is the
  // simulation's, never the devices'.
  const uint64_t frames = runs[0][0].frames;
  for (size_t i = 0; i < configs.size(); ++i)
    for (const Run& r : runs[i])
      if (r.frames != frames)
        throw Error(configs[i].name + " delivered " + std::to_string(r.frames) + " frames, " + configs[0].name +
                        " " + std::to_string(frames),
                    kStudy);

  std::vector<const Run*> best;
  for (const auto& rs : runs)
    best.push_back(&*std::min_element(rs.begin(), rs.end(), [](const Run& a, const Run& b) { return a.wall < b.wall; }));
  auto index_of = [&](const std::string& name) -> int {
    for (size_t i = 0; i < configs.size(); ++i)
      if (configs[i].name == name) return int(i);
    return -1;
  };
  const int ref = pocl ? index_of("1x1-basic") : 0;
  const double ref_wall = best[size_t(ref)]->wall;

  StudyReport report(kStudy, {"rig", "config", "driver", "layout", "device_count", "threads_per_device", "rounds", "wall_all_rounds",
                              "frames", "frames_per_device", "speedup", "efficiency", "cpu_cores_busy",
                              "busiest_device_busy", "plan"});
  std::cout << std::fixed << std::setprecision(3);
  std::vector<std::string> lines;
  for (size_t i = 0; i < configs.size(); ++i) {
    const Config& c = configs[i];
    const Run& r = *best[i];
    const double speedup = ref_wall / r.wall;
    std::vector<double> walls;
    for (const Run& x : runs[i]) walls.push_back(x.wall);
    std::string all;
    for (size_t k = 0; k < walls.size(); ++k) all += (k ? " / " : "") + fmt(walls[k]);
    std::string fpd;
    for (size_t k = 0; k < r.frames_per_device.size(); ++k) fpd += (k ? " / " : "") + std::to_string(r.frames_per_device[k]);
    const unsigned threads = r.cus.empty() ? 0 : r.cus[0];
    const std::string layout = c.driver == "pthread" ? "1 device x " + std::to_string(cores) + " threads (pthread)"
                               : c.driver == "basic"  ? "N devices x 1 thread (basic)"
                                                      : "N " + kind + " devices";
    report.add({size.describe(), c.name, c.driver, layout, cell(uint64_t(c.devices)), cell(uint64_t(threads)), cell(uint64_t(reps)), all,
                cell(r.frames), fpd, cell(speedup), cell(speedup / double(c.devices)), cell(r.cpu / r.wall),
                cell(r.busiest_share()), r.plan_short},
               Measurement{r.sim, r.wall, r.rays, r.devices});
    std::cout << "devices " << c.name << ": " << r.frames << " frames (" << fpd << ") in " << r.wall
              << " s wall for " << r.sim << " simulated s, " << r.rays / r.wall * 1e-6 << " Mrays/s, speed-up "
              << speedup << "\n";
    if (c.driver != "pthread") lines.push_back("speedup devices-" + std::to_string(c.devices) + " " + fmt(speedup));
  }
  std::string ratio_line;
  const int one_by_all = pocl ? index_of("1x" + std::to_string(cores) + "-pthread") : -1;
  const int all_by_one = pocl ? index_of(std::to_string(cores) + "x1-basic") : -1;
  if (one_by_all >= 0 && all_by_one >= 0 && cores > 1)
    ratio_line = "ratio devices-" + std::to_string(cores) + "x1-vs-1x" + std::to_string(cores) + " " +
                 fmt(best[size_t(one_by_all)]->wall / best[size_t(all_by_one)]->wall);
  for (const auto& l : lines) std::cout << l << "\n";
  if (!ratio_line.empty()) std::cout << ratio_line << "\n";
  const std::string noise_line = "other work on the machine during the study: " + fmt(others, 1) + " CPU s in " +
                                 fmt(study_wall, 1) + " s (" + fmt(others / study_wall, 2) + " cores on average)";
  std::cout << noise_line << "\n";

  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "device_count",
                                .y = "speedup",
                                .series = "layout",
                                .title = "devices: heavy rig speed-up over one device",
                                .x_label = "devices",
                                .y_label = "wall(1 device) / wall(N devices)"});

  const Run& r0 = *best[0];
  std::ostringstream intro;
  intro << "Rig: " << kCameras << " shaded cameras " << size.cam_width << "x" << size.cam_height << " at " << kCamRate
        << " Hz (FOV lens 80.7 deg, a sun with shadow rays: 2 rays per pixel) and " << kLidars
        << " HDL-32E lidars (2250x32 beams, " << size.samples() << " sample(s) per beam, 0.1 s rolling scan) at "
        << kLidarRate
        << " Hz on a vehicle driving at 10 m/s through the reference scene (seed " << opt.seed
        << "), frames available " << kRigLag << " s after their window; " << fmt(r0.rays / r0.sim * 1e-6, 1)
        << " M rays per simulated second. " << fmt(sim, 2) << " simulated seconds timed per run after a " << kWarmup
        << " s warm-up, " << reps << " round(s), configurations alternated, best round each"
        << (opt.quick ? " (quick run: the rig scaled down to " + size.describe() + ", a fifth of the full rig's rays)"
                      : "")
        << ". Device: " << r0.device << "; " << cores
        << " hardware threads; 1-minute load average " << load_before << " before, " << load_after << " after; "
        << noise_line << ".\n\n";
  if (pocl)
    intro << "CPU-only machine: N PoCL devices sharing the cores, `POCL_DEVICES=\"basic ...\"` (the basic driver "
             "runs each device's kernels on SensorCL's worker thread of that device: one thread per device), N = 1.."
          << max_n << (opt.max_count ? " (--max-count)" : " (the hardware threads; --max-count sets another cap)")
          << "; baseline 1x" << cores << "-pthread: one device over all cores (`POCL_DEVICES=pthread "
          << "POCL_MAX_PTHREAD_COUNT=" << cores
          << "`). Every configuration in its own process. Speed-up = best wall of 1x1-basic / best wall of the "
             "configuration; efficiency = speed-up / devices.";
  else
    intro << "Real devices (" << kind << "): 1.." << max_n << " of " << real_count
          << ", every configuration in its own process. Speed-up = best wall of 1 device / best wall of N.";

  std::ostringstream findings;
  findings << "Frames: every run delivered " << frames << " frames in its timed segment (checked).\n\n";
  for (const auto& l : lines) findings << "    " << l << "\n";
  if (!ratio_line.empty())
    findings << "    " << ratio_line << "          (wall 1x" << cores << "-pthread / wall " << cores
             << "x1-basic; target >= 0.9)\n";
  else if (pocl)
    findings << "\n(no ratio line: it needs " << cores << "x1-basic, which --max-count left out)\n";
  findings << "\nTarget on several real devices: speed-up >= 0.8 N.\n\n"
           << "CPU cores busy: the child's CPU time over its wall time. Busiest device busy: its kernels' device time "
              "(profiling events, Device::stats()) over the wall time; the rest it waited for the host (uploads, "
              "launches, read-backs, filters on the host) or for a core.\n\n"
           << "## Plans\n\n";
  for (size_t i = 0; i < configs.size(); ++i) {
    if (i > 0 && configs[i].driver == configs[i - 1].driver && best[i]->devices == best[i - 1]->devices) continue;
    findings << configs[i].name << ":\n\n";
    std::istringstream p(best[i]->plan);
    for (std::string l; std::getline(p, l);) findings << "    " << l << "\n";
    findings << "\n";
  }
  report.write_markdown(opt.out, intro.str(), findings.str());
  return 0;
}

}  // namespace

int run_devices(const StudyOptions& opt) {
  try {
    if (const char* spec = child_spec(kStudy)) {
      print_child_result(run_config(decode_spec(spec), opt));
      return 0;
    }
    return run_parent(opt);
  } catch (const Error&) {
    throw;
  } catch (const cl::Error& e) {
    throw opencl_error("OpenCL error", e, kStudy);
  } catch (const std::exception& e) {
    throw Error(e.what(), kStudy);
  }
}

}  // namespace sensorcl::bench
