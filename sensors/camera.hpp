#pragma once
/* Camera - a shaded RGB camera with lens models, supersampling, shadows and
 * depth / normal / instance / class outputs from the same ray launch (report §3).
 *
 * | parameter   | unit        | default        | meaning                                              |
 * |-------------|-------------|----------------|------------------------------------------------------|
 * | width       | px          | 640            | output image width, 1 .. 32768                       |
 * | height      | px          | 360            | output image height, 1 .. 32768                      |
 * | lens        | LensConfig  | pinhole, pi/2  | lens model, hfov or calibration (sensors/lens.hpp)   |
 * | supersample | -           | 1              | s: s x s samples per pixel, 1 .. 16; s w, s h <= 32768 |
 * | lights      | CameraLight | none           | up to 4 directional / point lights                   |
 * | ambient     | linear RGB  | (0, 0, 0)      | irradiance that reaches every surface unshadowed     |
 * | sky         | linear RGB  | (0.5,0.7,1.0)  | radiance of rays that hit nothing within max_range   |
 * | max_range   | m           | 1000           | farther surfaces are misses (> 0)                    |
 * | shadow_eps  | -           | 1e-4           | shadow-ray origin offset along the normal, times (1 + t) m |
 * | channels    | CameraChannel bits | all five | the channels written (below); any non-empty set |
 *
 * Lights (world frame):
 *   Light::directional(direction, irradiance)  direction = where the light
 *       travels (e.g. (0, 0, -1) straight down), irradiance E (RGB) on a
 *       surface facing it.
 *   Light::point(position, intensity)  irradiance I / d^2 at distance d.
 *
 * Radiometric convention (linear float, no 1/pi): a surface point with
 * material albedo a and unit normal n reads
 *     L = a * ( sum_i E_i * max(0, n . l_i) * visible_i + ambient )
 * where l_i is the unit vector towards light i and visible_i is 1 unless the
 * light's shadow ray (any-hit, origin offset along n by shadow_eps * (1 + t))
 * meets geometry. So a plane of albedo a under a directional light E at
 * incidence angle theta reads exactly a * cos(theta) * E (+ a * ambient), and
 * a shadowed point reads a * ambient. Misses read `sky`.
 *
 * Normal n (kernels/surface.h; also the `normal` output): where the mesh has
 * vertex normals (Mesh::normals: OBJ vn, PLY nx/ny/nz, every procedural
 * shape), they are interpolated with the hit's barycentrics and normalised;
 * otherwise the face normal. Either is turned to the side of the face normal
 * that faces the ray, in world space at the sample's moment (a moving
 * instance's rotation at that time of the exposure).
 *
 * Albedo (kernels/surface.h): the triangle's Material::albedo, times the
 * mesh's per-vertex colour (Mesh::colors, linear RGB) interpolated with the
 * hit's barycentrics when the mesh has colours, times the material's texture
 * (Material::texture, linear RGB; OBJ/MTL map_Kd, decoded from sRGB at load)
 * at the interpolated per-corner texture coordinates (Mesh::texcoords;
 * (0, 0) without them), filtered bilinearly between texel centres with wrap
 * (repeat) addressing, v = 0 at the image's bottom row.
 *
 * Field of view: lens.hfov is the horizontal FOV edge to edge: the rays
 * through the left edge of column 0 and the right edge of column w - 1 on
 * the principal point's row sum to hfov off the axis, for every lens
 * (sensors/lens.hpp, "What hfov means"); a calibration sets fx, fy, cx, cy
 * instead. camera_info() gives K, D, R, P as OpenCV and ROS read them.
 *
 * Geometry: the sensor frame is x forward, y left, z up; the rays of output
 * pixel point (px, py) (continuous, centres at +0.5) are
 * scl_lens_direction(make_lens(lens, width, height), px, py) (kernels/lens.h),
 * at the frame-start pose when SensorTiming::window == 0 (instantaneous
 * global shutter; output then as without motion blur). With supersample s
 * the kernel traces the sample image of (s w) x (s h) rays at the points
 * ((su + 0.5) / s, (sv + 0.5) / s) and the constructor appends
 * BoxDownsample(s) on "color" as the FIRST filter, so "color" comes out
 * w x h (the mean of each pixel's s x s samples).
 *
 * Exposure (motion blur): SensorTiming::window > 0 is the exposure time. The
 * samples of each pixel then spread over [frame start, frame start + window]:
 * sub-sample (i, j) = (sv mod s, su mod s) fires in stratum
 * k = s ((i + j) mod s) + j of the pixel's s^2, rotated per pixel by r
 * (Philox, keyed (seed, sensor, frame, pixel), draw 0xC3 << 24):
 * fraction f = frac((k + 1/2) / s^2 + r) of the window. Every sample's time is
 * uniform over the exposure, so "color" is the unbiased box-filtered time
 * average; each sub-row and sub-column spans the whole exposure. The sample
 * sees the sensor at the pose interpolated at f between the window's end
 * poses (position lerp, rotation nlerp), instances attached to moving bodies
 * at their pose of that moment (the motion top level, samples_window()),
 * and its shadow rays are cast at the same moment. With s = 1 every pixel
 * has one random moment (noisy blur): use s >= 2 for smooth blur. Frames
 * are deterministic for a given seed. depth / normal / instance / class come
 * from the middle sample at its moment.
 *
 * Output channels (all width x height, row-major, v down; type, unit):
 *   "color"    3 comps, float32, "1": linear RGB radiance (above)
 *   "depth"    1 comp, float32, "m": distance along the ray; +inf for a miss
 *   "normal"   3 comps, float32, "1": unit world-frame normal facing the camera; 0 for a miss
 *   "instance" 1 comp, uint32, "1": Scene instance index; kNoId for a miss
 *   "class"    1 comp, uint32, "1": that instance's Scene::instance(i).class_id
 *              (exact up to 2^24: the kernel writes floats); kNoId for a miss
 * Only the channels in `channels` are made: the frame lacks the others, and
 * the kernel neither writes them nor computes what only they need (without
 * "color": no shadow rays, no albedo; without "color" and "normal": no
 * normals). The channels written are the same values either way.
 * depth / normal / instance / class are NOT averaged: they come from one
 * sample per pixel (the same one for all four), sub-sample (s/2, s/2), i.e.
 * the point (u + (s/2 + 0.5)/s, v + (s/2 + 0.5)/s): the pixel centre for odd
 * s, 1/(2s) px right and down of it for even s.
 *
 *   CameraParams p;
 *   p.lens = {.model = LensModel::FovLens, .hfov = 1.408};
 *   p.supersample = 2;
 *   p.lights.push_back(Light::directional({0.3, 0.2, -1}, {3, 3, 3}));
 *   // 30 Hz with a 5 ms exposure (motion blur)
 *   auto cam = std::make_shared<Camera>("front", Mount{car, pose}, SensorTiming{.rate = 30, .window = 0.005}, p);
 *
 * Work estimate (rays_per_frame): (s w) (s h) primary rays plus one shadow
 * ray each per light (with "color" among the channels), an upper bound
 * (misses and unlit lanes cast none);
 * exposure, colours and textures add none.
 *
 * Bad parameters (sizes, supersample 0 or too large, a lens make_lens
 * rejects, more than 4 lights, non-finite values, max_range <= 0, channels
 * empty or with unknown bits) throw
 * sensorcl::Error from the constructor and validate().
 */
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/sensors/camera_info.hpp"
#include "sensorcl/sensors/lens.hpp"

namespace sensorcl {

struct SENSORCL_API Light {
  enum class Type { Directional, Point };
  Type type = Type::Directional;
  Eigen::Vector3d vector{0, 0, -1};  // direction of travel (directional) or position (point), world
  Eigen::Vector3d rgb{1, 1, 1};      // irradiance (directional) or intensity (point)

  static Light directional(const Eigen::Vector3d& direction, const Eigen::Vector3d& irradiance) {
    return {Type::Directional, direction, irradiance};
  }
  static Light point(const Eigen::Vector3d& position, const Eigen::Vector3d& intensity) {
    return {Type::Point, position, intensity};
  }
};

// The channels a camera writes (CameraParams::channels: a bit set, any
// non-empty one). The kernel is built for the set and writes nothing else,
// so a camera that only needs "color" spends nothing on the other four.
enum CameraChannel : uint32_t {
  kCameraColor = 1u << 0,
  kCameraDepth = 1u << 1,
  kCameraNormal = 1u << 2,
  kCameraInstance = 1u << 3,
  kCameraClass = 1u << 4,
};
constexpr uint32_t kCameraAllChannels = kCameraColor | kCameraDepth | kCameraNormal | kCameraInstance | kCameraClass;
// The channels' names, channel i being bit 1 << i (also the scenario names).
inline constexpr const char* kCameraChannelNames[] = {"color", "depth", "normal", "instance", "class"};

struct SENSORCL_API CameraParams {
  uint32_t width = 640;
  uint32_t height = 360;
  LensConfig lens{};
  uint32_t supersample = 1;
  std::vector<Light> lights;
  Eigen::Vector3d ambient{0, 0, 0};
  Eigen::Vector3d sky{0.5, 0.7, 1.0};
  double max_range = 1000.0;
  double shadow_eps = 1e-4;
  uint32_t channels = kCameraAllChannels;  // CameraChannel bits: the channels written
};

constexpr uint32_t kCameraMaxLights = 4;
constexpr uint32_t kCameraMaxSupersample = 16;

class SENSORCL_API Camera : public RayTracedSensor {
public:
  Camera(std::string name, Mount mount, SensorTiming timing, CameraParams params);
  ~Camera() override;

  void validate() const override;
  uint64_t rays_per_frame() const override;
  void generate(DeviceFrame& out, const RenderContext& ctx) override;
  // With an exposure (timing().window > 0) the samples spread over it.
  bool samples_window() const override { return timing().window > 0; }

  const CameraParams& params() const { return params_; }
  // Of the output image (width x height): K, lens coefficients, omega, s.
  const Intrinsics& intrinsics() const { return intrinsics_; }
  // Pixel point (continuous, centres at +0.5) of a sensor-frame point (lens.hpp project()).
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_sensor) const;
  // K, D, R, P in the OpenCV / ROS convention (sensors/camera_info.hpp).
  CameraInfo camera_info() const { return sensorcl::camera_info(intrinsics_); }

private:
  struct DeviceState;  // the kernel of the device this camera renders on (camera.cpp)
  void check() const;
  CameraParams params_;
  LensParams lens_{};
  Intrinsics intrinsics_;
  std::unique_ptr<DeviceState> device_;
};

}  // namespace sensorcl
