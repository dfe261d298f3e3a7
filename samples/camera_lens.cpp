// camera_lens: the report's Figure 3.3 set-up. An ELP 2 MP camera (1920 x
// 1080, 2.1 mm lens, horizontal FOV 1.408 rad, so omega = 0.704 in eq. 3.2)
// rendered twice from the same pose over a scene of straight lines (a white
// wall at 3 m behind a grid of thin dark bars, 0.25 m apart):
//   pinhole.png   the pinhole lens: the bars stay straight
//   fov_lens.png  the FOV lens of eq. 3.2: barrel distortion bends them
// Both through the device filters SrgbEncode + ToRgba8 and write_png.
// Exit 1 on a runtime error, 2 on a usage error.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

Scene grid_scene() {
  Scene scene;
  Mesh wall = make_box({0.05f, 8.0f, 5.0f});
  wall.materials[0].albedo = {0.9f, 0.9f, 0.85f};
  scene.add_instance(scene.add_mesh(wall, "wall"), Eigen::Affine3f(Eigen::Translation3f(3.05f, 0, 0)));
  Mesh vbar = make_box({0.02f, 0.02f, 5.0f});
  vbar.materials[0].albedo = {0.05f, 0.05f, 0.08f};
  Mesh hbar = make_box({0.02f, 8.0f, 0.02f});
  hbar.materials[0].albedo = {0.05f, 0.05f, 0.08f};
  const MeshId v = scene.add_mesh(vbar, "vertical bar"), h = scene.add_mesh(hbar, "horizontal bar");
  for (int i = -24; i <= 24; ++i)
    scene.add_instance(v, Eigen::Affine3f(Eigen::Translation3f(2.9f, 0.25f * float(i), 0)));
  for (int i = -14; i <= 14; ++i)
    scene.add_instance(h, Eigen::Affine3f(Eigen::Translation3f(2.85f, 0, 0.25f * float(i))));
  return scene;
}

}  // namespace

int main(int argc, char** argv) {
  cli::CommandLine cmd("camera_lens",
                       "Report Figure 3.3: an ELP 2 MP camera (1920x1080, hFOV 1.408 rad, omega 0.704) with the "
                       "pinhole and the FOV lens (eq. 3.2) over a grid of straight bars; writes pinhole.png and "
                       "fov_lens.png.");
  std::string out_arg = "out/camera_lens";
  uint32_t width = 1920, height = 1080, supersample = 1;
  double hfov = 1.408;
  cmd.option("--out", "DIR", "output directory, created if missing (default out/camera_lens)", &out_arg);
  const cli::Range<uint32_t> side{1, 8192};
  cmd.option("--width", "W", "image width (default 1920)", &width, side);
  cmd.option("--height", "H", "image height (default 1080)", &height, side);
  cmd.option("--hfov", "RAD", "horizontal FOV, 0.01 to 3.1 (default 1.408)", &hfov, cli::Range{0.01, 3.1});
  cmd.option("--supersample", "S", "samples per pixel each way (default 1)", &supersample, cli::Range<uint32_t>{1, 8});
  cmd.parse(argc, argv);
  if (out_arg.empty()) cmd.fail("--out needs a directory");
  // Both lenses must fit the image (the FOV lens cannot map a too tall image).
  cmd.require("--width / --height / --hfov", [&] {
    for (LensModel model : {LensModel::Pinhole, LensModel::FovLens})
      (void)make_lens({.model = model, .hfov = hfov}, width, height);
  });
  return cmd.run([&] {
    const fs::path out = cli::output_directory(out_arg);
    const Scene scene = grid_scene();
    World world;
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
    DeviceSet devices = DeviceSet::open();
    SensorManager manager(scene, world, devices);
    const struct {
      const char* file;
      LensModel model;
    } lenses[] = {{"pinhole.png", LensModel::Pinhole}, {"fov_lens.png", LensModel::FovLens}};
    std::shared_ptr<Camera> cams[2];
    for (int i = 0; i < 2; ++i) {
      CameraParams p;
      p.width = width;
      p.height = height;
      p.supersample = supersample;
      p.lens = {.model = lenses[i].model, .hfov = hfov};
      p.ambient = {0.3, 0.3, 0.3};
      p.lights.push_back(Light::directional({1.0, -0.3, -0.4}, {0.8, 0.8, 0.8}));
      cams[i] = std::make_shared<Camera>(lenses[i].file, Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
      cams[i]->add_filter(std::make_shared<SrgbEncode>());
      cams[i]->add_filter(std::make_shared<ToRgba8>());
      manager.add_sensor(cams[i]);
    }
    world.step(0.01);
    manager.update();
    manager.flush();
    for (int i = 0; i < 2; ++i) {
      auto f = cams[i]->output().pop();
      if (!f) throw Error("no frame rendered", lenses[i].file);
      const Channel* rgba = f->find("rgba8");
      if (!rgba) throw Error("no rgba8 channel", lenses[i].file);
      write_png(out / lenses[i].file, *rgba);
      const Intrinsics& k = cams[i]->intrinsics();
      std::printf("%s: %s lens, %ux%u, hfov %.4f rad, fx %.2f px, omega %.4f, s %.5f\n", lenses[i].file,
                  std::string(lens_model_name(k.model)).c_str(), k.width, k.height, k.hfov, k.fx(), k.omega,
                  k.fov_s);
    }
    std::printf("outputs in %s (pinhole.png, fov_lens.png)\n", out.string().c_str());
    return 0;
  });
}
