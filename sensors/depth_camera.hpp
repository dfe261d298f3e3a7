#pragma once
/* DepthCamera - a pinhole range camera.
 *
 * | parameter | unit | default | meaning                                   |
 * |-----------|------|---------|-------------------------------------------|
 * | width     | px   | 640     | image width                               |
 * | height    | px   | 360     | image height                              |
 * | hfov      | rad  | pi/2    | horizontal field of view, (0, pi)         |
 * | max_range | m    | 200     | farther surfaces read +infinity           |
 *
 * Output channel "range": width x height float32 (unit "m"), row-major, v down, the
 * distance in metres from the sensor origin to the first surface along each
 * pixel's ray. The sensor frame is x forward, y left, z up; pixel (u, v) sees
 * direction (1, -(u + 0.5 - cx) / f, -(v + 0.5 - cy) / f) with
 * f = (width / 2) / tan(hfov / 2), cx = width / 2, cy = height / 2. The scene
 * is sampled at the frame's start (an instantaneous global shutter).
 *
 *   auto cam = std::make_shared<DepthCamera>("front", Mount{car, pose},
 *                                            SensorTiming{.rate = 30}, DepthCameraParams{});
 */
#include <Eigen/Core>

#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/sensors/lens.hpp"

namespace sensorcl {

struct DepthCameraParams {
  uint32_t width = 640;
  uint32_t height = 360;
  double hfov = 1.5707963267948966;
  double max_range = 200.0;
};

class DepthCamera : public RayTracedSensor {
public:
  DepthCamera(std::string name, Mount mount, SensorTiming timing, DepthCameraParams params);

  void validate() const override;
  uint64_t rays_per_frame() const override { return uint64_t(params_.width) * params_.height; }
  void generate(DeviceFrame& out, const RenderContext& ctx) override;

  const DepthCameraParams& params() const { return params_; }
  double focal_length() const;  // pixels
  Intrinsics intrinsics() const;  // K (optical convention) and the lens, as for every camera
  // Pixel coordinates (u, v) of a point given in the sensor frame (x forward).
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_sensor) const;

private:
  DepthCameraParams params_;
  Device* device_ = nullptr;  // the one device this sensor renders on
  cl::Kernel kernel_;
};

}  // namespace sensorcl
