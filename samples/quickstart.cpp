// quickstart: the README's main job. A car with four depth cameras, a shaded
// hood camera, a roof lidar, a GPS and an IMU drives a circle through the
// reference scene; every frame of every sensor is written.
//
//   quickstart [--out DIR] [--seconds S] [--seed N] [--devices N] [--width W] [--height H]
//              [--hood-width W] [--hood-height H] [--progress]
//
// --progress prints the run's progress on stderr about once a wall second
// (ManagerOptions::progress): one line, rewritten in place on a terminal, one
// line per report otherwise. Without it stderr stays silent unless
// something goes wrong (SENSORCL_LOG=info tells what the library does).
//
// The scene is build_reference_scene(seed) (200 m square of terrain, 200
// trees). The car is a kinematic bicycle (World::add_vehicle) driving
// counter-clockwise at 8 m/s with the constant steering angle
// atan(wheelbase / 25 m): a closed circle of radius 25 m around the scene
// centre, one lap in ~19.6 s. The bicycle model keeps z, so the car does not
// follow the terrain; it starts at the highest ground point of the circle
// (sampled every 0.1 degree), its origin 0.5 m above the ground there, so the
// cameras stay at least 2 m above the ground all the way round.
// Cameras (DepthCamera, W x H px, 90 degree horizontal FOV, max range 200 m),
// all 1.5 m above the car's origin:
//
// | sensor | looks    | rate  | window | lag    |
// |--------|----------|-------|--------|--------|
// | front  | forward  | 30 Hz | 0      | 0      |
// | rear   | backward | 30 Hz | 0      | 0      |
// | left   | left     | 10 Hz | 0.01 s | 0.05 s |
// | right  | right    | 10 Hz | 0.01 s | 0.05 s |
//
// The hood camera (sensors/camera.hpp, a shaded Camera): 2.5 m ahead of the
// car's origin (the rear axle) and 0.7 m above it, looking forward, 30 Hz,
// no window or lag, --hood-width x --hood-height px (default 160 x 90), the
// FOV lens of report eq. 3.2 with hfov 1.408 rad (the report's ELP camera).
// Light: a sun (directional, irradiance 1.6, from 40 degrees above the
// horizon, shadows traced), ambient 0.35 and the default sky (0.5, 0.7, 1.0).
// Its chain is report Figure 2.3's: supersample 2 (BoxDownsample 2, the
// first filter), PixelDependentNoise (eq. 3.5, sigma1 0.0325, sigma2
// 0.00627, keyed by --seed, sensor and frame), SrgbEncode, ToRgba8.
//
// Lockstep sensors on the car (sensors/gps.hpp, sensors/imu.hpp):
//
// | sensor | mount          | rate   | window | lag   | noise                                   |
// |--------|----------------|--------|--------|-------|-----------------------------------------|
// | gps    | 1.5 m above    | 10 Hz  | 0      | 0.1 s | white, sigma 0.5 m east/north, 1 m up   |
// | imu    | 1.0 m above    | 100 Hz | 0      | 0     | report Fig. 6.1: accel r_a 0.0075 m/s^2, |
// |        |                |        |        |       | b_0 0.001, t_a 0.1 s; gyro r_a 0.001    |
// |        |                |        |        |       | rad/s; accel range +-16 g               |
//
// The GPS's local frame is the world (x east, y north, z up) with its
// origin at the GpsParams default, 42.283 N 71.35 W, 0 m. The car starts at
// rest and takes its 8 m/s in the first step, so the IMU frame at t = 0.01 s
// reads that jump (800 m/s^2 forward, clamped to 16 g); afterwards it reads
// the centripetal v^2 / R = 2.56 m/s^2 on its +y (left) axis, +9.81 on z,
// and a yaw rate of v / R = 0.32 rad/s.
//
// The world steps at 100 Hz, SensorManager::update() once at t = 0 and
// after each step, flush() at the end; frame k is delivered iff
// k / rate + window + lag <= S. Outputs:
//   DIR/<sensor>/<k:06d>.exr   range in metres, +inf = no return (image_io.hpp)
//   DIR/<sensor>/<k:06d>.png   8-bit preview of every 10th frame (range_to_gray8, 200 m)
//   DIR/manifest.csv           sensor,frame,start_s,end_s,available_s,file - one row per
//                              frame in delivery order; file relative to DIR
//   DIR/plan.txt               sensors, SensorManager::plan().describe(), report() per device
//   DIR/gps.csv                frame,t,latitude_deg,longitude_deg,altitude_m,east_m,north_m,up_m
//                              (t = the fix time; noisy fix, geodetic and local)
//   DIR/imu.csv                t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z (sensor frame, SI)
//   DIR/lidar/<k:06d>.pcd      HDL-32E on the roof (10 Hz, 9 rays per beam, dual returns, a
//                              rolling scan over the whole revolution): binary PCD, fields
//                              x y z intensity ring time return instance class (pointcloud_io.hpp)
//   DIR/hood/<k:06d>.png       every hood camera frame: 8-bit sRGB PNG (RGB, no alpha)
//   DIR/<camera>/camera_info.yaml  each camera's calibration (ROS camera_calibration YAML,
//                              sensors/camera_info.hpp), beside the depth and hood images
// The lidar and the hood camera are added after the GPS and IMU, so the
// sensors before them keep their ids (and so their noise).
// Older <6 digits>.exr/.png/.pcd files in DIR/<sensor>/ are removed first, so the
// directory always matches the manifest. Outputs depend only on the options
// (not on the device count or speed): the same seed gives identical files.
// Exit status: 0 done, 1 runtime error (message on stderr), 2 usage error.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/pointcloud_io.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStep = 0.01;         // s, world step (100 Hz)
constexpr double kSpeed = 8.0;         // m/s
constexpr double kCircleRadius = 25.0;  // m, of the rear axle's path around the scene centre
constexpr double kRideHeight = 0.5;    // m, car origin above the ground at the start
constexpr double kMountHeight = 1.5;   // m, cameras above the car origin
constexpr double kHorizontalFov = kPi / 2;
constexpr double kMaxRange = 200.0;    // m
constexpr uint64_t kPreviewEvery = 10;  // a PNG for every 10th frame
constexpr int kMaxSide = 16384;
constexpr double kMaxSeconds = 86400.0;
constexpr int kMaxDevices = 1024;
constexpr double kGpsHeight = 1.5;  // m, antenna above the car origin
constexpr double kImuHeight = 1.0;  // m
const SensorTiming kGpsTiming{.rate = 10.0, .lag = 0.1};
const SensorTiming kImuTiming{.rate = 100.0};
constexpr double kLidarHeight = 1.9;  // m, roof
const SensorTiming kLidarTiming{.rate = kVelodyneRate, .window = 1.0 / kVelodyneRate};
// The hood camera (see the top of the file).
const SensorTiming kHoodTiming{.rate = 30.0};
constexpr double kHoodForward = 2.5;  // m ahead of the car origin (rear axle; wheelbase 2.7 m)
constexpr double kHoodHeight = 0.7;   // m above the car origin
constexpr double kHoodHfov = 1.408;   // rad, FOV lens (report eq. 3.2, ELP camera)
constexpr uint32_t kHoodSupersample = 2;
constexpr double kSunElevation = 40.0 * kPi / 180.0;
constexpr double kSunAzimuth = 30.0 * kPi / 180.0;  // the sun's bearing, counter-clockwise from +x (east)
constexpr double kSunIrradiance = 1.6;
constexpr double kAmbient = 0.35;
constexpr double kNoiseSigma1 = 0.0325, kNoiseSigma2 = 0.00627;  // eq. 3.5, report Figure 3.4
constexpr int kMaxHoodSide = 4096;

struct CameraSpec {
  const char* name;
  double yaw;  // rad, about the car's z axis; 0 = forward
  SensorTiming timing;
};

const CameraSpec kCameras[] = {
    {"front", 0.0, {.rate = 30.0}},
    {"rear", kPi, {.rate = 30.0}},
    {"left", kPi / 2, {.rate = 10.0, .lag = 0.05, .window = 0.01}},
    {"right", -kPi / 2, {.rate = 10.0, .lag = 0.05, .window = 0.01}},
};

// --progress: simulated seconds of the total, frames delivered, wall time.
// On a terminal the line is rewritten in place ('\r'); in a file each report
// is a line of its own.
ProgressCallback progress_printer(double total_seconds) {
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  return [total_seconds, terminal](const Progress& p) {
    std::fprintf(stderr, "%squickstart: %.2f of %.2f s simulated, %llu frames, %.1f s wall, real-time factor %.2f%s",
                 terminal ? "\r" : "", p.simulated_time, total_seconds,
                 static_cast<unsigned long long>(p.frames_delivered), p.wall_seconds, p.real_time_factor(),
                 terminal && !p.final ? "" : "\n");
    std::fflush(stderr);
  };
}

// printf into a std::string (plan.txt's lines).
template <class... Args>
std::string format(const char* fmt, Args... args) {
  char line[512];
  std::snprintf(line, sizeof line, fmt, args...);
  return line;
}

// plan.txt's line of one sensor: its id, name and timing, then `detail`.
std::string sensor_line(const Sensor& s, const std::string& detail) {
  const SensorTiming& t = s.timing();
  return format("  %u %s: %g Hz, window %g s, lag %g s, %s\n", s.id(), s.name().c_str(), t.rate, t.window, t.lag,
                detail.c_str());
}

std::string frame_stem(uint64_t k) {
  char name[32];
  std::snprintf(name, sizeof name, "%06llu", static_cast<unsigned long long>(k));
  return name;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The polar angle (rad) of the highest ground on the circle of `radius`
// around the scene centre, sampled every 0.1 degree (first one on ties).
double highest_point_on_circle(const ReferenceSceneInfo& info, double radius) {
  double best_angle = 0.0;
  float best_height = std::numeric_limits<float>::lowest();
  for (int i = 0; i < 3600; ++i) {
    const double a = 2.0 * kPi * i / 3600.0;
    const float h =
        info.ground_height(static_cast<float>(radius * std::cos(a)), static_cast<float>(radius * std::sin(a)));
    if (h > best_height) {
      best_height = h;
      best_angle = a;
    }
  }
  return best_angle;
}

// Creates DIR/<sensor>/ and removes frame files of an earlier run from it.
void prepare_sensor_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create directory: " + ec.message(), dir.string());
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const std::string ext = entry.path().extension().string();
    const std::string stem = entry.path().stem().string();
    const bool ours = (ext == ".exr" || ext == ".png" || ext == ".pcd") && stem.size() == 6 &&
                      stem.find_first_not_of("0123456789") == std::string::npos;
    if (ours && entry.is_regular_file()) fs::remove(entry.path(), ec);
    if (ec) throw Error("cannot remove an old frame: " + ec.message(), entry.path().string());
  }
  if (ec) throw Error("cannot list directory: " + ec.message(), dir.string());
}

// Writes each delivered frame and its manifest row, in delivery order.
class Recorder {
public:
  explicit Recorder(fs::path dir) : dir_(std::move(dir)), manifest_(dir_ / "manifest.csv") {
    manifest_ << "sensor,frame,start_s,end_s,available_s,file\n";
  }

  void write(const std::string& sensor, const Frame& frame) {
    const Channel* range = frame.find("range");
    if (!range) throw Error("frame " + std::to_string(frame.sequence) + " has no 'range' channel", sensor);
    const std::string stem = frame_stem(frame.sequence);
    const std::string file = sensor + "/" + stem + ".exr";
    write_exr(dir_ / file, *range);
    if (frame.sequence % kPreviewEvery == 0)
      write_png(dir_ / sensor / (stem + ".png"), range_to_gray8(*range, static_cast<float>(kMaxRange)),
                range->width, range->height, 1);
    row(sensor, frame, file);
  }

  // A shaded camera frame: its "rgba8" channel as an RGB PNG.
  void write_image(const std::string& sensor, const Frame& frame) {
    const Channel* rgba = frame.find("rgba8");
    if (!rgba) throw Error("frame " + std::to_string(frame.sequence) + " has no 'rgba8' channel", sensor);
    const std::span<const uint8_t> rgba_bytes = rgba->values<uint8_t>();
    std::vector<uint8_t> rgb(size_t(rgba->width) * rgba->height * 3);
    for (size_t i = 0, n = rgb.size() / 3; i < n; ++i)
      for (size_t c = 0; c < 3; ++c) rgb[3 * i + c] = rgba_bytes[4 * i + c];
    const std::string file = sensor + "/" + frame_stem(frame.sequence) + ".png";
    write_png(dir_ / file, rgb, rgba->width, rgba->height, 3);
    row(sensor, frame, file);
  }

  // A lidar frame: its valid points as a binary PCD, loadable by PCL.
  void write_cloud(const std::string& sensor, const Frame& frame) {
    const std::string file = sensor + "/" + frame_stem(frame.sequence) + ".pcd";
    write_pcd(dir_ / file, lidar_points(frame), true);
    row(sensor, frame, file);
  }

  void close() { manifest_.close(); }

private:
  // The frame's manifest row; `file` relative to the output directory.
  void row(const std::string& sensor, const Frame& frame, const std::string& file) {
    char times[128];
    std::snprintf(times, sizeof times, "%.6f,%.6f,%.6f", frame.start, frame.end, frame.available);
    manifest_ << sensor << ',' << frame.sequence << ',' << times << ',' << file << '\n';
  }

  fs::path dir_;
  cli::OutputFile manifest_;
};

void write_gps_row(cli::OutputFile& csv, const Frame& f) {
  const std::span<const float> enu = f.channel("enu").floats();
  char line[256];
  std::snprintf(line, sizeof line, "%llu,%.6f,%.9f,%.9f,%.4f,%.4f,%.4f,%.4f\n",
                static_cast<unsigned long long>(f.sequence), gps_value(f, "time"), gps_value(f, "latitude"),
                gps_value(f, "longitude"), gps_value(f, "altitude"), enu[0], enu[1], enu[2]);
  csv << line;
}

void write_imu_row(cli::OutputFile& csv, const Frame& f) {
  const std::span<const float> a = f.channel("accel").floats();
  const std::span<const float> g = f.channel("gyro").floats();
  char line[256];
  std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", f.start, a[0], a[1], a[2], g[0], g[1],
                g[2]);
  csv << line;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_arg = "out/quickstart";
  double seconds = 3.0;
  uint64_t seed = 1;
  int devices_arg = 0, width = 320, height = 180, hood_width = 160, hood_height = 90;
  bool show_progress = false;
  cli::CommandLine cmd(
      "quickstart",
      "A car with four depth cameras (front and rear at 30 Hz; left and right at 10 Hz with a\n"
      "0.01 s window and 0.05 s lag; 90 degree FOV, 1.5 m above the car), a shaded hood camera\n"
      "(30 Hz, FOV lens hfov 1.408 rad, sun with shadows, ambient and sky, supersample 2,\n"
      "pixel-dependent noise, sRGB), an HDL-32E lidar on the roof (10 Hz), a GPS (10 Hz, 0.1 s\n"
      "lag) and an IMU (100 Hz) drives a 25 m circle around the centre of the reference scene at\n"
      "8 m/s; the world steps at 100 Hz.\n"
      "Writes every depth frame as DIR/<sensor>/<frame:06d>.exr (float range in metres, +inf = no\n"
      "return, EXR channel Y), a PNG preview of every 10th frame (near bright, no return black,\n"
      "200 m scale), every hood camera frame as DIR/hood/<frame:06d>.png (8-bit sRGB), every\n"
      "lidar scan as DIR/lidar/<frame:06d>.pcd, each camera's calibration as\n"
      "DIR/<camera>/camera_info.yaml (ROS camera_calibration YAML), DIR/manifest.csv\n"
      "(sensor,frame,start_s,end_s,available_s,file per frame in delivery order), DIR/plan.txt (schedule and per-device work),\n"
      "DIR/gps.csv (frame,t,latitude_deg,longitude_deg,altitude_m,east_m,north_m,up_m) and\n"
      "DIR/imu.csv (t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z; sensor frame, SI), and prints\n"
      "a summary. Old frame files in DIR/<sensor>/ are removed first. Exit 1 on a runtime error.");
  cmd.option("--out", "DIR", "output directory, created if missing (default out/quickstart)", &out_arg);
  cmd.option("--seconds", "S", "simulated seconds, rounded to 0.01 s steps (default 3)", &seconds,
             cli::Range{kStep, kMaxSeconds});
  cmd.option("--seed", "N", "reference scene and sensor noise seed (default 1)", &seed, cli::kAnySeed);
  cmd.option("--devices", "N", "use the first N OpenCL devices; error if fewer exist (default: all)", &devices_arg,
             cli::Range{0, kMaxDevices});
  const cli::Range<int> side{1, kMaxSide}, hood_side{1, kMaxHoodSide};
  cmd.option("--width", "W", "depth camera image width in pixels (default 320)", &width, side);
  cmd.option("--height", "H", "depth camera image height in pixels (default 180)", &height, side);
  cmd.option("--hood-width", "W", "hood camera image width in pixels (default 160)", &hood_width, hood_side);
  cmd.option("--hood-height", "H", "hood camera image height in pixels (default 90)", &hood_height, hood_side);
  cmd.flag("--progress", "print progress on stderr about once a second (simulated time, frames, wall time)",
           &show_progress);
  cmd.parse(argc, argv);
  const LensConfig hood_lens{.model = LensModel::FovLens, .hfov = kHoodHfov};
  cmd.require("--hood-width / --hood-height", [&] {  // too tall for the FOV lens
    (void)make_lens(hood_lens, static_cast<uint32_t>(hood_width), static_cast<uint32_t>(hood_height));
  });
  const auto steps = static_cast<long long>(std::llround(seconds / kStep));

  return cmd.run([&] {
    const auto t_start = std::chrono::steady_clock::now();
    const fs::path out_dir = cli::output_directory(out_arg);

    DeviceSelector selector;
    selector.max_devices = static_cast<unsigned>(devices_arg);
    DeviceSet devices = DeviceSet::open(selector);
    if (devices_arg > 0 && devices.size() < static_cast<size_t>(devices_arg))
      throw Error(std::to_string(devices_arg) + " devices requested but only " + std::to_string(devices.size()) +
                      " OpenCL device(s) found (several PoCL CPU devices: POCL_DEVICES=\"pthread pthread\")",
                  "--devices");

    Scene scene;
    const ReferenceSceneInfo info = build_reference_scene(scene, seed);

    World world;
    const BicycleParams bicycle{};
    const double start_angle = highest_point_on_circle(info, kCircleRadius);
    const double x0 = kCircleRadius * std::cos(start_angle), y0 = kCircleRadius * std::sin(start_angle);
    Pose start;
    start.position = {x0, y0, info.ground_height(static_cast<float>(x0), static_cast<float>(y0)) + kRideHeight};
    // Heading along the tangent, counter-clockwise (steering left).
    start.orientation = Eigen::AngleAxisd(start_angle + kPi / 2, Eigen::Vector3d::UnitZ());
    const BodyId car = world.add_vehicle(start, bicycle);
    const double steering = std::atan(bicycle.wheelbase / kCircleRadius);
    world.set_vehicle_input(car, kSpeed, steering);

    Recorder recorder(out_dir);  // outlives the manager, whose callbacks use it
    ManagerOptions options{.seed = seed};
    if (show_progress) options.progress = progress_printer(static_cast<double>(steps) * kStep);
    SensorManager manager(scene, world, devices, options);
    std::vector<std::shared_ptr<DepthCamera>> cameras;
    std::map<SensorId, std::string> details;  // what plan.txt says of each sensor beyond its timing
    for (const CameraSpec& spec : kCameras) {
      Pose mount;
      mount.position = {0.0, 0.0, kMountHeight};
      mount.orientation = Eigen::AngleAxisd(spec.yaw, Eigen::Vector3d::UnitZ());
      DepthCameraParams params;
      params.width = static_cast<uint32_t>(width);
      params.height = static_cast<uint32_t>(height);
      params.hfov = kHorizontalFov;
      params.max_range = kMaxRange;
      auto camera = std::make_shared<DepthCamera>(spec.name, Mount{car, mount}, spec.timing, params);
      prepare_sensor_dir(out_dir / spec.name);
      write_camera_info(out_dir / spec.name, camera->camera_info(), spec.name);
      // Frames are written as they are delivered; the access point keeps only the newest.
      camera->output().set_history(1);
      camera->output().on_frame(
          [&recorder, name = std::string(spec.name)](const Frame& frame) { recorder.write(name, frame); });
      details[manager.add_sensor(camera)] = format("depth camera, yaw %g deg", spec.yaw * 180.0 / kPi);
      cameras.push_back(std::move(camera));
    }
    // GPS and IMU after the cameras, so the cameras keep their ids (and noise).
    cli::OutputFile gps_csv(out_dir / "gps.csv");
    gps_csv << "frame,t,latitude_deg,longitude_deg,altitude_m,east_m,north_m,up_m\n";
    cli::OutputFile imu_csv(out_dir / "imu.csv");
    imu_csv << "t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z\n";
    GpsParams gps_params;
    gps_params.noise.noise_stddev = {0.5, 0.5, 1.0};
    Pose gps_mount;
    gps_mount.position = {0.0, 0.0, kGpsHeight};
    auto gps = std::make_shared<Gps>("gps", Mount{car, gps_mount}, kGpsTiming, gps_params);
    ImuParams imu_params;
    imu_params.accel.noise.noise_stddev = Eigen::Vector3d::Constant(0.0075);
    imu_params.accel.noise.random_walk_stddev = Eigen::Vector3d::Constant(0.001);
    imu_params.accel.noise.random_walk_time = 0.1;
    imu_params.accel.range = 16 * 9.80665;
    imu_params.gyro.noise.noise_stddev = Eigen::Vector3d::Constant(0.001);
    Pose imu_mount;
    imu_mount.position = {0.0, 0.0, kImuHeight};
    auto imu = std::make_shared<Imu>("imu", Mount{car, imu_mount}, kImuTiming, imu_params);
    for (const std::shared_ptr<LockstepSensor>& s : {std::shared_ptr<LockstepSensor>(gps), std::shared_ptr<LockstepSensor>(imu)})
      s->output().set_history(1);
    gps->output().on_frame([&gps_csv](const Frame& f) { write_gps_row(gps_csv, f); });
    imu->output().on_frame([&imu_csv](const Frame& f) { write_imu_row(imu_csv, f); });
    for (const auto& s : {std::shared_ptr<Sensor>(gps), std::shared_ptr<Sensor>(imu)})
      details[manager.add_sensor(s)] = format("lockstep (host), %.1f m above the car", s->mount().pose.position.z());
    // An HDL-32E on the roof, 9 sample rays per beam, dual returns, its scan
    // rolling over the whole revolution (window = period).
    LidarParams lidar_params = hdl32e();
    lidar_params.sample_radius = 2;
    lidar_params.return_mode = ReturnMode::Dual;
    Pose roof;
    roof.position = {0.0, 0.0, kLidarHeight};
    auto lidar = std::make_shared<Lidar>("lidar", Mount{car, roof}, kLidarTiming, lidar_params);
    prepare_sensor_dir(out_dir / "lidar");
    lidar->output().set_history(1);
    lidar->output().on_frame([&recorder](const Frame& frame) { recorder.write_cloud("lidar", frame); });
    details[manager.add_sensor(lidar)] =
        format("lidar HDL-32E, %u sample rays per beam, dual returns, %.1f m above the car",
               (2 * lidar_params.sample_radius - 1) * (2 * lidar_params.sample_radius - 1), kLidarHeight);
    // The hood camera, with report Figure 2.3's chain (BoxDownsample comes
    // first, from the supersampling).
    CameraParams hood_params;
    hood_params.width = static_cast<uint32_t>(hood_width);
    hood_params.height = static_cast<uint32_t>(hood_height);
    hood_params.lens = hood_lens;
    hood_params.supersample = kHoodSupersample;
    const Eigen::Vector3d towards_sun(std::cos(kSunElevation) * std::cos(kSunAzimuth),
                                      std::cos(kSunElevation) * std::sin(kSunAzimuth), std::sin(kSunElevation));
    hood_params.lights.push_back(Light::directional(-towards_sun, Eigen::Vector3d::Constant(kSunIrradiance)));
    hood_params.ambient = Eigen::Vector3d::Constant(kAmbient);
    hood_params.max_range = kMaxRange;
    Pose hood_mount;
    hood_mount.position = {kHoodForward, 0.0, kHoodHeight};
    auto hood = std::make_shared<Camera>("hood", Mount{car, hood_mount}, kHoodTiming, hood_params);
    hood->add_filter(std::make_shared<PixelDependentNoise>(kNoiseSigma1, kNoiseSigma2));
    hood->add_filter(std::make_shared<SrgbEncode>());
    hood->add_filter(std::make_shared<ToRgba8>());
    prepare_sensor_dir(out_dir / "hood");
    write_camera_info(out_dir / "hood", hood->camera_info(), "hood");
    hood->output().set_history(1);
    hood->output().on_frame([&recorder](const Frame& frame) { recorder.write_image("hood", frame); });
    details[manager.add_sensor(hood)] =
        format("shaded camera %u x %u px, %s lens hfov %g rad, supersample %u, %.1f m ahead and %.1f m above the car "
               "origin, looking forward",
               hood_params.width, hood_params.height, std::string(lens_model_name(hood_lens.model)).c_str(), kHoodHfov,
               kHoodSupersample, kHoodForward, kHoodHeight);
    const double setup_seconds = seconds_since(t_start);

    const auto t_sim = std::chrono::steady_clock::now();
    manager.update();  // t = 0: the lockstep sensors record the car at rest
    for (long long i = 0; i < steps; ++i) {
      world.step(kStep);
      manager.update();
    }
    manager.flush();
    recorder.close();
    gps_csv.close();
    imu_csv.close();
    const double sim_seconds = seconds_since(t_sim);
    const double simulated = world.time();

    const auto report = manager.report();
    {
      const fs::path plan_path = out_dir / "plan.txt";
      cli::OutputFile plan(plan_path);
      plan << format("quickstart: seed %llu, %lld steps of %.2f s (%.2f s simulated), %d x %d px\n",
                     static_cast<unsigned long long>(seed), steps, kStep, simulated, width, height);
      plan << format("car: start (%.3f, %.3f, %.3f) m, heading %.1f deg, %.1f m/s, steering %.4f rad "
                     "(circle radius %.1f m)\n",
                     start.position.x(), start.position.y(), start.position.z(),
                     std::fmod(start_angle + kPi / 2, 2 * kPi) * 180.0 / kPi, kSpeed, steering, kCircleRadius);
      plan << "\nsensors (id name: rate, window, lag, what and where):\n";
      // Every sensor of the manager, so none can be left out of the list.
      for (SensorId id = 0; id < manager.sensor_count(); ++id) plan << sensor_line(manager.sensor(id), details[id]);
      plan << "\nplan:\n" << manager.plan().describe() << "\nreport:\n";
      for (const auto& r : report)
        plan << r.device << ": " << r.frames_rendered << " frames rendered, " << r.scene_updates
             << " scene updates\n";
      plan.close();
    }

    const double total_seconds = seconds_since(t_start);
    std::printf("quickstart: %.2f s simulated (%lld steps of %.2f s), seed %llu, 4 depth cameras %d x %d px, "
                "hood camera %d x %d px, lidar, GPS, IMU\n",
                simulated, steps, kStep, static_cast<unsigned long long>(seed), width, height, hood_width,
                hood_height);
    for (const auto& c : cameras)
      std::printf("  %-6s %3g Hz: %llu frames\n", c->name().c_str(), c->timing().rate,
                  static_cast<unsigned long long>(c->output().delivered()));
    std::printf("  %-6s %3g Hz: %llu frames (gps.csv)\n", gps->name().c_str(), gps->timing().rate,
                static_cast<unsigned long long>(gps->output().delivered()));
    std::printf("  %-6s %3g Hz: %llu frames (imu.csv)\n", imu->name().c_str(), imu->timing().rate,
                static_cast<unsigned long long>(imu->output().delivered()));
    std::printf("  %-6s %3g Hz: %llu frames (lidar/<frame>.pcd)\n", lidar->name().c_str(), lidar->timing().rate,
                static_cast<unsigned long long>(lidar->output().delivered()));
    std::printf("  %-6s %3g Hz: %llu frames (hood/<frame>.png)\n", hood->name().c_str(), hood->timing().rate,
                static_cast<unsigned long long>(hood->output().delivered()));
    std::printf("devices used: %zu\n", devices.size());
    for (const auto& r : report)
      std::printf("  %s: %llu frames rendered, %llu scene updates\n", r.device.c_str(),
                  static_cast<unsigned long long>(r.frames_rendered),
                  static_cast<unsigned long long>(r.scene_updates));
    std::printf("wall time %.2f s (setup %.2f s, simulation %.2f s); "
                "real-time factor %.2f (simulated / simulation wall time)\n",
                total_seconds, setup_seconds, sim_seconds, sim_seconds > 0 ? simulated / sim_seconds : 0.0);
    std::printf("outputs in %s (manifest.csv, plan.txt, <sensor>/<frame>.exr, hood/<frame>.png, lidar/<frame>.pcd, "
                "gps.csv, imu.csv)\n",
                out_dir.string().c_str());
    return 0;
  });
}
