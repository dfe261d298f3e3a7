// A complete program on SensorCL's public API (the README's library example):
// a car drives a circle through the reference scene with a roof lidar and a
// hood camera; every frame is read and written to files.
//
//   app [--out DIR] [--seconds S] [--seed N]
//
// DIR/lidar/<frame>.pcd   the lidar's points (binary PCD, sensor frame)
// DIR/camera/<frame>.png  the camera's 8-bit sRGB images, with camera_info.yaml
// DIR/poses.csv           sensor,frame,start,end,x,y,z,qw,qx,qy,qz: each
//                         frame's sensor-to-world pose at its start
// Exit status: 0 done, 1 runtime error, 2 usage error (one line on stderr).
#include <sensorcl/sensorcl.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

using namespace sensorcl;

namespace {

struct Options {
  std::filesystem::path out = "out/app";
  double seconds = 1.0;
  uint64_t seed = 1;
};

[[noreturn]] void usage_error(const std::string& why) {
  std::cerr << "app: " << why << " (see --help)\n";
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help") {
      std::cout << "usage: app [--out DIR] [--seconds S] [--seed N]\n"
                   "A car with a roof lidar and a hood camera drives through SensorCL's reference scene;\n"
                   "writes DIR/lidar/<frame>.pcd, DIR/camera/<frame>.png (+ camera_info.yaml), DIR/poses.csv.\n";
      std::exit(0);
    }
    if (i + 1 >= argc) usage_error(arg == "--out" || arg == "--seconds" || arg == "--seed"
                                       ? arg + " needs a value" : "unknown option " + arg);
    const std::string value = argv[++i];
    char* end = nullptr;
    if (arg == "--out") {
      o.out = value;
    } else if (arg == "--seconds") {
      o.seconds = std::strtod(value.c_str(), &end);
      if (*end || !(o.seconds > 0 && o.seconds <= 60)) usage_error("--seconds must be in (0, 60]");
    } else if (arg == "--seed") {
      o.seed = std::strtoull(value.c_str(), &end, 10);
      if (*end || value.empty() || value[0] == '-') usage_error("--seed must be a non-negative integer");
    } else {
      usage_error("unknown option " + arg);
    }
  }
  return o;
}

std::string frame_name(uint64_t k, const char* extension) {
  char name[32];
  std::snprintf(name, sizeof name, "%06llu.%s", static_cast<unsigned long long>(k), extension);
  return name;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse(argc, argv);
  try {
    // README begin (the README's library example is this block: tests/test_readme.cpp)
    Scene scene;
    build_reference_scene(scene, options.seed);  // 200 m of terrain and trees

    World world;
    Pose start;
    start.position = {25.0, 0.0, 2.0};
    start.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());  // heading north
    const BicycleParams bicycle{};
    const BodyId car = world.add_vehicle(start, bicycle);
    world.set_vehicle_input(car, 8.0, std::atan(bicycle.wheelbase / 25.0));  // 8 m/s on a 25 m circle

    DeviceSet devices = DeviceSet::open();
    SensorManager manager(scene, world, devices, {.seed = options.seed});

    Pose roof;
    roof.position = {0.0, 0.0, 1.9};
    auto lidar = std::make_shared<Lidar>("lidar", Mount{car, roof},
                                         SensorTiming{.rate = kVelodyneRate, .window = 1.0 / kVelodyneRate}, vlp16());
    Pose hood;
    hood.position = {2.5, 0.0, 0.7};
    CameraParams camera_params;
    camera_params.width = 320;
    camera_params.height = 180;
    camera_params.lens = {.model = LensModel::Pinhole, .hfov = M_PI / 2};
    auto camera = std::make_shared<Camera>("camera", Mount{car, hood}, SensorTiming{.rate = 10}, camera_params);
    const auto out = options.out;
    std::filesystem::create_directories(out / "lidar");
    std::filesystem::create_directories(out / "camera");
    camera->add_filter(std::make_shared<SrgbEncode>());
    camera->add_filter(std::make_shared<ToRgba8>());  // "rgba8": uint8 RGBA
    camera->add_filter(std::make_shared<WriteImages>(out / "camera", camera->camera_info(), "camera"));
    manager.add_sensor(lidar);
    manager.add_sensor(camera);
    std::ofstream poses(out / "poses.csv");
    poses << "sensor,frame,start,end,x,y,z,qw,qx,qy,qz\n";
    poses.precision(9);
    auto log_pose = [&poses](const Frame& f) {
      const Pose& p = f.pose_start;
      poses << f.sensor_name << ',' << f.sequence << ',' << f.start << ',' << f.end << ',' << p.position.x() << ','
            << p.position.y() << ',' << p.position.z() << ',' << p.orientation.w() << ',' << p.orientation.x() << ','
            << p.orientation.y() << ',' << p.orientation.z() << '\n';
    };
    lidar->output().on_frame([&](const Frame& f) {
      write_pcd(out / "lidar" / frame_name(f.sequence, "pcd"), lidar_points(f), /*binary=*/true);
      log_pose(f);
    });
    camera->output().on_frame(log_pose);  // the images are written by WriteImages
    lidar->output().set_retain(false);  // read in the callbacks only
    camera->output().set_retain(false);

    manager.update();  // t = 0
    const double step = 0.01;
    for (int i = 0; i < static_cast<int>(std::lround(options.seconds / step)); ++i) {
      world.step(step);
      manager.update();  // rendering runs on the device workers meanwhile
    }
    manager.flush();
    std::printf("%llu lidar scans, %llu camera images in %s\n",
                static_cast<unsigned long long>(lidar->output().delivered()),
                static_cast<unsigned long long>(camera->output().delivered()), out.string().c_str());
    // README end
    return 0;
  } catch (const Error& e) {
    std::cerr << "app: " << e.what() << '\n';
    return 1;
  }
}
