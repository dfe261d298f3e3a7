// The shaded camera (sensors/camera.hpp): parameter checks and the launch
// of kernels/camera.cl.
#include "sensorcl/sensors/camera.hpp"

#include <cmath>
#include <iterator>
#include <memory>

#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/scene/pose_window.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/kernels/camera_types.h"
#include "sensorcl/sensors/camera_filters.hpp"

namespace sensorcl {
namespace {

constexpr uint32_t kMaxSide = 32768;

static_assert(kCameraColor == SCL_CAMERA_OUT_COLOR && kCameraDepth == SCL_CAMERA_OUT_DEPTH &&
              kCameraNormal == SCL_CAMERA_OUT_NORMAL && kCameraInstance == SCL_CAMERA_OUT_INSTANCE &&
              kCameraClass == SCL_CAMERA_OUT_CLASS && kCameraAllChannels == SCL_CAMERA_OUT_ALL);

bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

// Samples up to which a camera keeps its lens directions in a table on the
// device (12 bytes each: 100 MB here); larger grids evaluate the lens per sample.
constexpr uint64_t kMaxLensTableSamples = uint64_t(1) << 23;

struct Camera::DeviceState {
  Device* device = nullptr;
  cl::Kernel kernel;
  cl::Buffer lens_table;  // null: the lens is evaluated per sample
  void prepare(Device& dev, const CameraKernelParams& k, uint32_t outputs);
};

Camera::~Camera() = default;

Camera::Camera(std::string name, Mount mount, SensorTiming timing, CameraParams params)
    : RayTracedSensor(std::move(name), mount, timing), params_(std::move(params)) {
  check();
  lens_ = make_lens(params_.lens, params_.width, params_.height);
  intrinsics_ = sensorcl::intrinsics(params_.lens, params_.width, params_.height);
  if (params_.supersample > 1 && (params_.channels & kCameraColor))
    add_filter(std::make_shared<BoxDownsample>(params_.supersample, "color"));
}

void Camera::check() const {
  const std::string where = "camera '" + name() + "'";
  const CameraParams& p = params_;
  if (p.width == 0 || p.height == 0 || p.width > kMaxSide || p.height > kMaxSide)
    throw Error("image size must be 1 .. 32768 px each way", where);
  if (p.supersample == 0 || p.supersample > kCameraMaxSupersample)
    throw Error("supersampling factor must be 1 .. 16", where);
  if (uint64_t(p.width) * p.supersample > kMaxSide || uint64_t(p.height) * p.supersample > kMaxSide)
    throw Error("supersampled image must be at most 32768 px each way", where);
  if (p.lights.size() > kCameraMaxLights) throw Error("at most 4 lights", where);
  for (const Light& l : p.lights) {
    if (!finite3(l.vector) || !finite3(l.rgb) || (l.rgb.array() < 0).any())
      throw Error("light vectors must be finite and light colours finite and >= 0", where);
    if (l.type == Light::Type::Directional && !(l.vector.norm() > 0))
      throw Error("a directional light needs a non-zero direction", where);
  }
  if (!finite3(p.ambient) || (p.ambient.array() < 0).any()) throw Error("ambient must be finite, >= 0", where);
  if (!finite3(p.sky)) throw Error("sky colour must be finite", where);
  if (!(p.max_range > 0) || !std::isfinite(p.max_range)) throw Error("max range must be finite and > 0 m", where);
  if (!(p.shadow_eps >= 0) || !std::isfinite(p.shadow_eps)) throw Error("shadow epsilon must be >= 0", where);
  if (p.channels == 0 || (p.channels & ~kCameraAllChannels))
    throw Error("channels must be a non-empty set of CameraChannel bits, got " + std::to_string(p.channels), where);
}

void Camera::validate() const {
  RayTracedSensor::validate();
  check();
  (void)make_lens(params_.lens, params_.width, params_.height);
}

uint64_t Camera::rays_per_frame() const {
  const uint64_t s2 = uint64_t(params_.supersample) * params_.supersample;
  const uint64_t lights = (params_.channels & kCameraColor) ? params_.lights.size() : 0;
  return uint64_t(params_.width) * params_.height * s2 * (1 + lights);
}

Eigen::Vector2d Camera::project(const Eigen::Vector3d& point_in_sensor) const {
  return sensorcl::project(intrinsics_, point_in_sensor);
}

// The kernels on `dev`, and the lens table: filled once, by the device, ahead
// of the first frame in the same in-order queue.
void Camera::DeviceState::prepare(Device& dev, const CameraKernelParams& k, uint32_t outputs) {
  // The factor and the output set as constants: the kernel's divisions by
  // the factor fold, and it writes only those channels (kernels/camera.cl).
  const std::string options = "-DSCL_PACKET=" + std::to_string(dev.packet_width()) +
                              " -DSCL_CAMERA_SUPERSAMPLE=" + std::to_string(k.supersample) +
                              " -DSCL_CAMERA_OUTPUTS=" + std::to_string(outputs);
  kernel = dev.kernel("camera.cl", "camera", options);
  lens_table = cl::Buffer();
  const uint64_t samples = uint64_t(k.width) * k.supersample * k.height * k.supersample;
  if (samples <= kMaxLensTableSamples) {
    lens_table = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, samples * 3 * sizeof(float));
    cl::Kernel fill = dev.kernel("camera.cl", "camera_lens_table", options);
    set_kernel_args(fill, 0, k, lens_table);
    dev.launch("camera lens table", fill, cl::NDRange(size_t(samples)));
  }
  device = &dev;
}

void Camera::generate(DeviceFrame& out, const RenderContext& ctx) {
  Device& dev = *ctx.device;
  if (!device_) device_ = std::make_unique<DeviceState>();
  CameraKernelParams k{};
  write_pose_matrix(ctx.pose_start, k.sensor_to_world);
  k.lens = lens_;
  k.light_count = static_cast<uint32_t>(params_.lights.size());
  for (size_t i = 0; i < params_.lights.size(); ++i) {
    const Light& l = params_.lights[i];
    CameraLight& d = k.lights[i];
    const Eigen::Vector3d v = l.type == Light::Type::Directional ? l.vector.normalized() : l.vector;
    for (int c = 0; c < 3; ++c) {
      d.v[c] = static_cast<float>(v[c]);
      d.rgb[c] = static_cast<float>(l.rgb[c]);
    }
    d.type = l.type == Light::Type::Point ? SCL_LIGHT_POINT : SCL_LIGHT_DIRECTIONAL;
  }
  for (int c = 0; c < 3; ++c) {
    k.ambient[c] = static_cast<float>(params_.ambient[c]);
    k.sky[c] = static_cast<float>(params_.sky[c]);
  }
  k.max_range = static_cast<float>(params_.max_range);
  k.fog_extinction = static_cast<float>(ctx.atmosphere.fog_extinction());
  for (int c = 0; c < 3; ++c) k.fog_rgb[c] = ctx.atmosphere.fog_color[c];
  k.width = params_.width;
  k.height = params_.height;
  k.supersample = params_.supersample;
  k.shadow_eps = static_cast<float>(params_.shadow_eps);
  // Over an exposure: the poses of its ends and the keying of sample times.
  k.timed = ctx.end > ctx.start ? 1u : 0u;
  if (k.timed) k.pose = pose_window(ctx.pose_start, ctx.pose_end);
  k.stream_lo = uint32_t(ctx.stream), k.stream_hi = uint32_t(ctx.stream >> 32);
  k.frame_lo = uint32_t(ctx.frame), k.frame_hi = uint32_t(ctx.frame >> 32);

  const uint32_t s = params_.supersample, sw = params_.width * s, sh = params_.height * s;
  if (device_->device != &dev) device_->prepare(dev, k, params_.channels);
  cl::Kernel& kernel = device_->kernel;
  // Output channels in kernel-argument order (1 .. 5); those not in
  // params_.channels get a null buffer argument and stay out of the frame.
  const uint32_t w = params_.width, h = params_.height;
  const char* const* names = kCameraChannelNames;
  const DeviceChannel channels[] = {{names[0], sw, sh, 3, {}, ElementType::Float32, "1"},
                                    {names[1], w, h, 1, {}, ElementType::Float32, "m"},
                                    {names[2], w, h, 3, {}, ElementType::Float32, "1"},
                                    {names[3], w, h, 1, {}, ElementType::UInt32, "1"},
                                    {names[4], w, h, 1, {}, ElementType::UInt32, "1"}};
  static_assert(std::size(kCameraChannelNames) == std::size(channels));
  kernel.setArg(0, k);
  for (cl_uint i = 0; i < std::size(channels); ++i) {
    if (!(params_.channels & (1u << i))) {
      kernel.setArg(1 + i, sizeof(cl_mem), nullptr);
      continue;
    }
    DeviceChannel c = channels[i];
    c.buffer = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, c.size() * sizeof(float));
    kernel.setArg(1 + i, c.buffer);
    out.channels.push_back(std::move(c));
  }
  if (device_->lens_table()) kernel.setArg(6, device_->lens_table);
  else kernel.setArg(6, sizeof(cl_mem), nullptr);
  ctx.scene->set_args(kernel, 7);
  const PacketTile tile = packet_tile(dev.packet_width());
  const size_t tiles = size_t((sw + tile.w - 1) / tile.w) * ((sh + tile.h - 1) / tile.h);
  dev.launch("camera", kernel, packet_global_range(tiles, dev.packet_width()),
             packet_local_range(dev.packet_width()));
}

}  // namespace sensorcl
