#pragma once
/* DepthCamera - a range camera, pinhole by default, any lens of
 * sensors/lens.hpp (a calibration included) when `lens` is set.
 *
 * | parameter | unit       | default | meaning                                   |
 * |-----------|------------|---------|-------------------------------------------|
 * | width     | px         | 640     | image width                               |
 * | height    | px         | 360     | image height                              |
 * | hfov      | rad        | pi/2    | pinhole horizontal FOV edge to edge, (0, pi); unused with `lens` |
 * | max_range | m          | 200     | farther surfaces read +infinity           |
 * | lens      | LensConfig | none    | set: this lens (model, hfov or calibration) instead of the pinhole |
 *
 * Output channel "range": width x height float32 (unit "m"), row-major, row 0
 * at the top (v down), the distance in metres from the sensor origin to the first
 * surface along each pixel's ray. The sensor frame is x forward, y left, z
 * up; pixel (u, v) sees the lens's ray of its centre (u + 0.5, v + 0.5)
 * (kernels/lens.h). Without `lens` that is the pinhole direction
 * (1, -(u + 0.5 - cx) / f, -(v + 0.5 - cy) / f) with f = (width / 2) /
 * tan(hfov / 2), cx = width / 2, cy = height / 2 (continuous coordinates;
 * camera_info() gives OpenCV's K, whose cx, cy are 0.5 less). The scene is
 * sampled at the frame's start (an instantaneous global shutter).
 *
 *   auto cam = std::make_shared<DepthCamera>("front", Mount{car, pose},
 *                                            SensorTiming{.rate = 30}, DepthCameraParams{});
 */
#include <memory>
#include <optional>

#include <Eigen/Core>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/sensors/camera_info.hpp"
#include "sensorcl/sensors/lens.hpp"

namespace sensorcl {

struct SENSORCL_API DepthCameraParams {
  uint32_t width = 640;
  uint32_t height = 360;
  double hfov = 1.5707963267948966;
  double max_range = 200.0;
  std::optional<LensConfig> lens{};  // set: replaces the pinhole of hfov
};

class SENSORCL_API DepthCamera : public RayTracedSensor {
public:
  DepthCamera(std::string name, Mount mount, SensorTiming timing, DepthCameraParams params);
  ~DepthCamera() override;

  void validate() const override;
  uint64_t rays_per_frame() const override { return uint64_t(params_.width) * params_.height; }
  void generate(DeviceFrame& out, const RenderContext& ctx) override;

  const DepthCameraParams& params() const { return params_; }
  double focal_length() const;  // fx, pixels
  Intrinsics intrinsics() const;  // K (continuous coordinates) and the lens, as for every camera
  // K, D, R, P in the OpenCV / ROS convention (sensors/camera_info.hpp).
  CameraInfo camera_info() const { return sensorcl::camera_info(intrinsics()); }
  // Pixel coordinates (u, v) (continuous) of a point given in the sensor frame (x forward).
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_sensor) const;

private:
  struct DeviceState;  // the kernel of the device this sensor renders on (depth_camera.cpp)
  LensConfig lens_config() const;
  DepthCameraParams params_;
  std::unique_ptr<DeviceState> device_;
};

}  // namespace sensorcl
