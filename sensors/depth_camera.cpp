// The range camera (sensors/depth_camera.hpp): checks and the launch of
// kernels/depth_camera.cl.
#include "sensorcl/sensors/depth_camera.hpp"

#include <cmath>

#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/scene/pose_window.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/kernels/sensor_types.h"
#include "sensorcl/sensors/lens.hpp"

namespace sensorcl {

struct DepthCamera::DeviceState {
  LensParams lens{};  // validated once, on the first frame
  Device* device = nullptr;
  cl::Kernel kernel;
};

DepthCamera::DepthCamera(std::string name, Mount mount, SensorTiming timing, DepthCameraParams params)
    : RayTracedSensor(std::move(name), mount, timing), params_(std::move(params)) {}

DepthCamera::~DepthCamera() = default;

LensConfig DepthCamera::lens_config() const {
  return params_.lens ? *params_.lens : LensConfig{LensModel::Pinhole, params_.hfov};
}

void DepthCamera::validate() const {
  RayTracedSensor::validate();
  const std::string where = "depth camera '" + name() + "'";
  if (params_.width == 0 || params_.height == 0) throw Error("image size must be at least 1 x 1", where);
  if (!params_.lens && !(params_.hfov > 0 && params_.hfov < M_PI))
    throw Error("horizontal FOV must be in (0, pi) rad", where);
  if (!(params_.max_range > 0)) throw Error("max range must be > 0 m", where);
  (void)make_lens(lens_config(), params_.width, params_.height);
}

// The lens models own the camera maths (kernels/lens.h, sensors/lens.hpp).
Intrinsics DepthCamera::intrinsics() const {
  return sensorcl::intrinsics(lens_config(), params_.width, params_.height);
}

double DepthCamera::focal_length() const { return intrinsics().fx(); }

Eigen::Vector2d DepthCamera::project(const Eigen::Vector3d& p) const { return sensorcl::project(intrinsics(), p); }

void DepthCamera::generate(DeviceFrame& out, const RenderContext& ctx) {
  Device& dev = *ctx.device;
  if (!device_) {
    device_ = std::make_unique<DeviceState>();
    device_->lens = make_lens(lens_config(), params_.width, params_.height);
  }
  if (device_->device != &dev) {
    device_->kernel =
        dev.kernel("depth_camera.cl", "depth_camera", "-DSCL_PACKET=" + std::to_string(dev.packet_width()));
    device_->device = &dev;
  }
  cl::Kernel& kernel = device_->kernel;
  DepthCameraLaunch p{};
  write_pose_matrix(ctx.pose_start, p.sensor_to_world);
  p.lens = device_->lens;  // the same ray function as the colour camera's (kernels/lens.h)
  p.max_range = static_cast<float>(params_.max_range);

  DeviceChannel range{"range", params_.width, params_.height, 1, {}, ElementType::Float32, "m"};
  range.buffer = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, range.size() * sizeof(float));
  set_kernel_args(kernel, 0, p, range.buffer);
  ctx.scene->set_args(kernel, 2);
  const PacketTile tile = packet_tile(dev.packet_width());
  const size_t tiles = size_t((params_.width + tile.w - 1) / tile.w) * ((params_.height + tile.h - 1) / tile.h);
  dev.launch("depth camera", kernel, packet_global_range(tiles, dev.packet_width()),
             packet_local_range(dev.packet_width()));
  out.channels.push_back(std::move(range));
}

}  // namespace sensorcl
