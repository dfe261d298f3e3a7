// custom_sensor: how to add your own sensor and your own filters. Each is one
// class; "registering" it is adding it to a sensor or to the manager.
//
//   * Speedometer - a lockstep sensor (host code, fed every dynamics step):
//     mean speed of its body over the collection window.
//   * SpeedNoise - a host filter: Gaussian noise from the counter-based RNG
//     keyed by (seed, sensor, frame, element), so runs are repeatable.
//   * RangeClamp - a device filter with its own OpenCL kernel, enqueued on
//     the sensor's device queue between the depth camera and the download.
//
// Writes DIR/speed.csv (t_start,t_end,speed_true,speed_noisy) and
// DIR/range_clamped.csv (frame, min and max range after the clamp).
#include <cmath>
#include <filesystem>
#include <iostream>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/philox.h"
#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/depth_camera.hpp"

using namespace sensorcl;

namespace {

class Speedometer : public LockstepSensor {
public:
  using LockstepSensor::LockstepSensor;
  void on_step(double t, const BodyState& body, const WorldView&) override {
    samples_.push_back({t, body.linear_velocity.norm()});
  }
  Frame make_frame(uint64_t k, const FilterContext& ctx) override {
    double sum = 0;
    int n = 0;
    for (const auto& [t, v] : samples_)
      if (t >= ctx.start - 1e-9 && t <= ctx.end + 1e-9) sum += v, ++n;
    // Drop what no later window needs.
    std::erase_if(samples_, [&](const auto& s) { return s.first < frame_start(k + 1) - 1e-9; });
    Frame f;
    f.channels.push_back(Channel("speed", 1, 1, 1, std::vector<float>{float(n ? sum / n : 0.0)}, "m/s"));
    f.channels.push_back(Channel("speed_true", 1, 1, 1, std::vector<float>{float(n ? sum / n : 0.0)}, "m/s"));
    return f;
  }

private:
  std::vector<std::pair<double, double>> samples_;
};

class SpeedNoise : public HostFilter {
public:
  explicit SpeedNoise(float sigma) : sigma_(sigma) {}
  std::string name() const override { return "speed noise"; }
  void apply(Frame& frame, const FilterContext& ctx) override {
    float z0, z1;
    scl_gaussian2(scl_random_u32x4(ctx.stream, ctx.frame, 0, 0), &z0, &z1);
    frame.channel("speed").floats()[0] += sigma_ * z0;
  }

private:
  float sigma_;
};

// The kernel travels with the filter; SensorCL builds it once per device.
const char* kClampSource = R"(
kernel void clamp_range(global float* range, uint count, float limit) {
  const uint i = get_global_id(0);
  if (i < count) range[i] = fmin(range[i], limit);
}
)";

class RangeClamp : public DeviceFilter {
public:
  explicit RangeClamp(float limit) : limit_(limit) {}
  std::string name() const override { return "range clamp"; }
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override {
    Device& dev = *ctx.device;
    if (device_ != &dev) {
      kernel_ = dev.kernel_from_source("clamp_range.cl", kClampSource, "clamp_range");
      device_ = &dev;
    }
    DeviceChannel* range = frame.find("range");
    set_kernel_args(kernel_, 0, range->buffer, static_cast<cl_uint>(range->size()), limit_);
    dev.launch("range clamp", kernel_, cl::NDRange((range->size() + 63) / 64 * 64), cl::NDRange(64));
  }

private:
  float limit_;
  Device* device_ = nullptr;
  cl::Kernel kernel_;
};

}  // namespace

int main(int argc, char** argv) {
  cli::CommandLine cl("custom_sensor", "A custom lockstep sensor, host filter and device filter on a moving vehicle.");
  std::string out = "out/custom_sensor";
  uint64_t seed = 1;
  double seconds = 2.0;
  cl.option("--out", "DIR", "output directory (default out/custom_sensor)", &out);
  cl.option("--seed", "N", "noise seed (default 1)", &seed, cli::kAnySeed);
  cl.option("--seconds", "S", "simulated seconds, 0.01 to 3600 (default 2)", &seconds, cli::Range{0.01, 3600.0});
  cl.parse(argc, argv);
  return cl.run([&] {
    cli::output_directory(out);
    Scene scene;
    const ReferenceSceneInfo info = build_reference_scene(scene, 1);
    World world;
    Pose start;
    start.position = {0, 0, info.ground_height(0, 0) + 0.5};
    const BodyId car = world.add_vehicle(start, BicycleParams{});
    world.set_vehicle_input(car, 6.0, 0.1);
    DeviceSet devices = DeviceSet::open();
    SensorManager manager(scene, world, devices, {.seed = seed});

    auto speedo = std::make_shared<Speedometer>("speedometer", Mount{car, Pose{}}, SensorTiming{.rate = 10, .window = 0.1});
    speedo->add_filter(std::make_shared<SpeedNoise>(0.05f));
    manager.add_sensor(speedo);

    Pose up;
    up.position = {0, 0, 1.5};
    auto cam = std::make_shared<DepthCamera>("front", Mount{car, up}, SensorTiming{.rate = 10},
                                             DepthCameraParams{64, 36, 1.5708, 150});
    cam->add_filter(std::make_shared<RangeClamp>(30.0f));
    manager.add_sensor(cam);

    for (long i = 0, n = std::lround(seconds / 0.01); i < n; ++i) {
      world.step(0.01);
      manager.update();
    }
    manager.flush();

    cli::OutputFile speed(std::filesystem::path(out) / "speed.csv");
    speed << "t_start,t_end,speed_true,speed_noisy\n";
    while (auto f = speedo->output().pop())
      speed << f->start << ',' << f->end << ',' << f->channel("speed_true").at<float>(0, 0) << ','
            << f->channel("speed").at<float>(0, 0) << '\n';
    speed.close();
    cli::OutputFile ranges(std::filesystem::path(out) / "range_clamped.csv");
    ranges << "frame,min_range_m,max_range_m\n";
    size_t frames = 0;
    while (auto f = cam->output().pop()) {
      const std::span<const float> v = f->channel("range").floats();
      ranges << f->sequence << ',' << *std::min_element(v.begin(), v.end()) << ','
             << *std::max_element(v.begin(), v.end()) << '\n';
      ++frames;
    }
    ranges.close();
    std::cout << "custom_sensor: " << frames << " clamped depth frames and " << speedo->output().delivered()
              << " speedometer frames written to " << out << "\n";
    return 0;
  });
}
