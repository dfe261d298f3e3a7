// Study `rig`: real-time factor of the reference vehicle rig.
//
// The rig: a Velodyne HDL-32E (sensors/lidar.hpp hdl32e(): 2250x32 beams,
// 1 sample per beam, range noise 2 cm, 0.1 s rolling scan) at 10 Hz on the
// roof, a 1280x720 shaded camera at 30 Hz looking ahead (FOV lens 80.7 deg,
// a sun with shadow rays, ambient and sky: bench/rigs.hpp), a GPS at 10 Hz
// and an IMU at 100 Hz, on the vehicle driving at 10 m/s through the
// reference scene (bench/drive.hpp), dynamics at 100 Hz, on the default
// device(s) (--device-kind; all devices of that kind). Ray-traced frames are
// available 0.1 s after their window closes.
//
// Configurations, one after another in this process (same devices, same
// scene): the full rig, then each sensor alone, so the cost split is
// visible. Real-time factor = simulated seconds / wall seconds (>= 1: the
// simulation keeps up with real time). Per-kernel device times come from
// Device::stats() over the timed segment; host time = wall - the busiest
// device's kernel time (what no kernel covered: uploads, launches,
// read-backs, host-side frame work, dynamics, lockstep sensors).
#include <algorithm>
#include <chrono>
#include <functional>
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
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/lidar.hpp"

namespace sensorcl::bench {
namespace {

constexpr const char* kStudy = "rig";
constexpr double kPi = 3.14159265358979323846;
constexpr uint32_t kCamWidth = 1280, kCamHeight = 720;
constexpr double kCamRate = 30.0, kGpsRate = 10.0, kImuRate = 100.0;

std::string fmt(double v, int precision = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

struct Sensors {
  bool lidar = false, camera = false, gps = false, imu = false;
  bool sun = true;  // the camera's sun (shadow rays); false: ambient and sky only
};

void add_rig(Drive& drive, const Sensors& s, uint32_t cam_width, uint32_t cam_height) {
  const BodyId car = drive.vehicle();
  if (s.lidar) {
    Pose mount;
    mount.position = {0.0, 0.0, 0.6};
    drive.add(std::make_shared<Lidar>("hdl32e", Mount{car, mount}, rig_timing(kVelodyneRate, 1.0 / kVelodyneRate),
                                      hdl32e()));
  }
  if (s.camera) {
    Pose mount;
    mount.position = {1.2, 0.0, 0.3};
    mount.orientation = Eigen::AngleAxisd(5.0 * kPi / 180.0, Eigen::Vector3d::UnitY());
    CameraParams p = sunlit_camera(cam_width, cam_height);
    if (!s.sun) p.lights.clear();
    drive.add(std::make_shared<Camera>("front", Mount{car, mount}, rig_timing(kCamRate), p));
  }
  if (s.gps) {
    Pose mount;
    mount.position = {0.0, 0.0, 0.5};
    GpsParams p;
    p.noise.noise_stddev = {1.5, 1.5, 3.0};  // a consumer GNSS receiver, m
    drive.add(std::make_shared<Gps>("gps", Mount{car, mount}, SensorTiming{.rate = kGpsRate}, p));
  }
  if (s.imu) {
    ImuParams p;  // a MEMS IMU: white noise only
    p.accel.noise.noise_stddev = Eigen::Vector3d::Constant(0.02);   // m/s^2
    p.gyro.noise.noise_stddev = Eigen::Vector3d::Constant(1e-3);    // rad/s
    drive.add(std::make_shared<Imu>("imu", Mount{car, Pose{}}, SensorTiming{.rate = kImuRate}, p));
  }
}

struct Config {
  std::string name;
  Sensors sensors;
};

struct Result {
  DriveResult drive;
  std::map<std::string, KernelStat> kernels;  // timed segment, all devices
  std::vector<double> kernel_per_device;
  double cpu = 0;
  double rtf() const { return drive.measurement.sim_seconds / drive.measurement.wall_seconds; }
  double busiest() const {
    return kernel_per_device.empty() ? 0.0 : *std::max_element(kernel_per_device.begin(), kernel_per_device.end());
  }
  double kernel_seconds(const std::function<bool(const std::string&)>& pick) const {
    double s = 0;
    for (const auto& [name, k] : kernels) s += pick(name) ? k.seconds : 0.0;
    return s;
  }
};

bool is_camera_kernel(const std::string& n) { return n == "camera" || n == "box downsample"; }
bool is_lidar_kernel(const std::string& n) { return n.rfind("lidar", 0) == 0; }

}  // namespace

int run_rig(const StudyOptions& opt) {
  DeviceSelector sel;
  sel.kind = parse_device_kind(opt.device_kind);
  DeviceSet devices = DeviceSet::open(sel);
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  const double sim = opt.sim(10.0, 0.2);
  // --quick: the camera at a quarter of its pixels (the CSV's camera column).
  const uint32_t cam_w = opt.quick ? kCamWidth / 2 : kCamWidth, cam_h = opt.quick ? kCamHeight / 2 : kCamHeight;
  const std::string camera_size = std::to_string(cam_w) + "x" + std::to_string(cam_h);
  constexpr double kWarmup = 0.1;

  const std::vector<Config> configs = {
      {"full", {true, true, true, true}},
      {"camera", {false, true, false, false}},
      {"camera-no-sun", {false, true, false, false, false}},
      {"lidar", {true, false, false, false}},
      {"gps", {false, false, true, false}},
      {"imu", {false, false, false, true}},
  };
  const std::string load_before = load_average();
  Progress progress(kStudy, configs.size());
  std::vector<Result> results;
  for (const Config& c : configs) {
    progress.step(c.name);
    DriveSpec ds;
    ds.sim_seconds = sim;
    ds.warmup_seconds = kWarmup;
    ds.start = reference_start(info, kWarmup + sim);
    ds.seed = opt.seed;
    Drive drive(scene, devices, ds);
    add_rig(drive, c.sensors, cam_w, cam_h);
    std::map<std::string, KernelStat> k0;
    std::vector<double> d0;
    double cpu0 = 0;
    drive.on_timed_start([&] {
      k0 = kernel_stats(devices);
      d0 = kernel_seconds_per_device(devices);
      cpu0 = process_cpu_seconds();
    });
    Result r;
    r.drive = drive.run();
    r.cpu = process_cpu_seconds() - cpu0;
    r.kernels = stats_delta(kernel_stats(devices), k0);
    const auto d1 = kernel_seconds_per_device(devices);
    for (size_t d = 0; d < d1.size(); ++d) r.kernel_per_device.push_back(d1[d] - d0.at(d));
    results.push_back(std::move(r));
  }
  const std::string load_after = load_average();

  StudyReport report(kStudy, {"config", "config_index", "sensors", "camera", "frames", "camera_kernel_s", "lidar_kernel_s",
                              "other_kernel_s", "host_s", "cpu_cores_busy", "real_time_factor"});
  std::cout << std::fixed << std::setprecision(3);
  for (size_t i = 0; i < configs.size(); ++i) {
    const Config& c = configs[i];
    const Result& r = results[i];
    const auto& m = r.drive.measurement;
    const double cam = r.kernel_seconds(is_camera_kernel), lid = r.kernel_seconds(is_lidar_kernel);
    const double other = r.kernel_seconds([](const std::string& n) { return !is_camera_kernel(n) && !is_lidar_kernel(n); });
    const double host = std::max(0.0, m.wall_seconds - r.busiest());
    std::string sensors;
    for (auto [on, name] : {std::pair{c.sensors.lidar, "lidar"}, {c.sensors.camera, "camera"},
                            {c.sensors.gps, "gps"}, {c.sensors.imu, "imu"}})
      if (on) sensors += (sensors.empty() ? "" : " + ") + std::string(name);
    if (c.sensors.camera && !c.sensors.sun) sensors += " (no sun)";
    report.add({c.name, cell(uint64_t(i + 1)), sensors, c.sensors.camera ? camera_size : "", cell(r.drive.frames), cell(cam), cell(lid), cell(other),
                cell(host), cell(r.cpu / m.wall_seconds), cell(r.rtf())},
               m);
    std::cout << "rig " << c.name << ": " << r.drive.frames << " frames, " << m.wall_seconds << " s wall for "
              << m.sim_seconds << " simulated s, real-time factor " << r.rtf() << " (kernels: camera " << cam
              << " s, lidar " << lid << " s, other " << other << " s; host " << host << " s)\n";
  }
  const Result& full = results[0];
  const std::string rtf_line = "rig real-time factor " + fmt(full.rtf());
  std::cout << rtf_line << "\n";

  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "config_index",
                                .y = "real_time_factor",
                                .series = "config",
                                .log_y = true,
                                .title = "rig: real-time factor (simulated s / wall s), full rig and each sensor alone",
                                .x_label = "configuration",
                                .y_label = "real-time factor"});

  std::ostringstream intro;
  intro << "Rig: HDL-32E lidar (2250x32 beams, 1 sample per beam, 0.1 s rolling scan) at " << kVelodyneRate
        << " Hz, a " << camera_size << " shaded camera at " << kCamRate
        << " Hz (FOV lens 80.7 deg, a sun with shadow rays: 2 rays per pixel), GPS at " << kGpsRate << " Hz, IMU at "
        << kImuRate << " Hz, on a vehicle driving at 10 m/s through the reference scene (seed " << opt.seed
        << "), dynamics at 100 Hz, ray-traced frames available " << kRigLag << " s after their window. "
        << fmt(sim, 2) << " simulated seconds timed per configuration after a " << kWarmup
        << " s warm-up, one run each"
        << (opt.quick ? " (quick run: the camera at a quarter of the reference rig's " + std::to_string(kCamWidth) + "x" +
                            std::to_string(kCamHeight) + " pixels)"
                      : "")
        << ". Devices: " << devices.size() << " ("
        << devices[0].info().name << ", " << devices[0].info().compute_units << " compute units); "
        << hardware_threads() << " hardware threads; 1-minute load average " << load_before << " before, "
        << load_after << " after.\n\n"
        << "real_time_factor = sim_seconds / wall_seconds (>= 1: real time). Kernel columns: device time of the "
           "timed segment's kernels (Device::stats(), profiling events), all devices summed; camera = `camera` + "
           "`box downsample`, lidar = `lidar samples` + `lidar reduce`. host_s = wall - the busiest device's kernel "
           "time: what no kernel covered.";
  std::ostringstream findings;
  findings << "    " << rtf_line << "          (goal >= 1.0 on 2 CPU cores)\n\n";
  const double wall = full.drive.measurement.wall_seconds;
  findings << "Where the full rig's " << fmt(wall) << " wall s go (per kernel, device time, share of the wall):\n\n"
           << "| kernel | launches | device s | share of wall |\n|---|---|---|---|\n";
  for (const auto& [name, k] : full.kernels)
    findings << "| " << name << " | " << k.launches << " | " << fmt(k.seconds) << " | " << fmt(100.0 * k.seconds / wall, 1)
             << "% |\n";
  findings << "| (host: no kernel running on the busiest device) | | " << fmt(std::max(0.0, wall - full.busiest()))
           << " | " << fmt(100.0 * std::max(0.0, wall - full.busiest()) / wall, 1) << "% |\n\n"
           << "Alone, the sensors take " << fmt(results[1].drive.measurement.wall_seconds) << " s (camera; "
           << fmt(results[2].drive.measurement.wall_seconds) << " s without its sun, i.e. without shadow rays), "
           << fmt(results[3].drive.measurement.wall_seconds) << " s (lidar), "
           << fmt(results[4].drive.measurement.wall_seconds) << " s (GPS) and "
           << fmt(results[5].drive.measurement.wall_seconds) << " s (IMU); together " << fmt(wall) << " s.\n\n"
           << "Plan of the full rig:\n\n";
  std::istringstream plan(full.drive.plan);
  for (std::string l; std::getline(plan, l);) findings << "    " << l << "\n";
  report.write_markdown(opt.out, intro.str(), findings.str());
  return 0;
}

}  // namespace sensorcl::bench
