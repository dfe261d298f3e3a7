// The radar's host side: derived FMCW figures, parameter checks, and the two
// kernel launches (kernels/radar.cl) that are the model.
#include "sensorcl/sensors/radar.hpp"

#include <cmath>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/kernels/radar_types.h"
#include "sensorcl/scene/atmosphere.hpp"
#include "sensorcl/scene/pose_window.hpp"

namespace sensorcl {

namespace {

constexpr double kSpeedOfLight = 299792458.0;
constexpr const char* kDetectionUnits = "m,m,m,m,rad,rad,m/s,dBsm,dB,1";
constexpr const char* kReturnUnits = "m,rad,rad,m/s,m2,1";

// A window of 0 is the chirp sequence: a radar measures Doppler over it.
SensorTiming with_processing_interval(SensorTiming t, const RadarParams& p) {
  if (t.window == 0) t.window = p.chirps * p.chirp_time;
  return t;
}

// k of the one-way gain exp(-k x^2), one half at x = width / 2, in
// azimuth and elevation (a width of 0 is the field of view).
struct GainExponents {
  double azimuth, elevation;
};
GainExponents gain_exponents(const RadarParams& p) {
  const auto k = [](double width) { return 4.0 * std::log(2.0) / (width * width); };
  return {k(p.beamwidth_azimuth > 0 ? p.beamwidth_azimuth : p.hfov),
          k(p.beamwidth_elevation > 0 ? p.beamwidth_elevation : p.vfov)};
}

}  // namespace

double RadarParams::wavelength() const { return kSpeedOfLight / frequency; }
double RadarParams::range_resolution() const { return kSpeedOfLight / (2.0 * bandwidth); }
double RadarParams::max_velocity() const { return wavelength() / (4.0 * chirp_time); }
double RadarParams::velocity_resolution() const { return wavelength() / (2.0 * chirps * chirp_time); }
uint32_t RadarParams::azimuth_bins() const {
  // Clamped before the cast (a file may ask for a resolution of 1e-300 deg,
  // which validate() then refuses by its ray count); NaN gives 1.
  const double bins = std::round(hfov / azimuth_resolution);
  return bins >= 1 ? uint32_t(std::min(bins, 4294967295.0)) : 1u;
}

std::vector<RadarDetection> radar_detections(const Frame& frame) {
  const std::string where = "radar_detections (frame " + std::to_string(frame.sequence) + ")";
  const Channel* d = frame.find("detections");
  if (!d) throw Error("the frame has no 'detections' channel: not a radar frame", where);
  if (d->components != SCL_RADAR_DETECTION_FLOATS || !d->holds<float>() || d->height != 1)
    throw Error("the 'detections' channel is not " + std::to_string(SCL_RADAR_DETECTION_FLOATS) + " floats per element",
                where);
  const Channel* instance = frame.find("instance");
  const Channel* class_id = frame.find("class");
  for (const Channel* c : {instance, class_id})
    if (c && (c->type() != ElementType::UInt32 || c->size() != d->width))
      throw Error("the '" + c->name + "' channel is not one uint32 per detection", where);
  std::vector<RadarDetection> out;
  for (uint32_t i = 0; i < d->width; ++i) {
    const float* v = &d->floats()[size_t(i) * SCL_RADAR_DETECTION_FLOATS];
    if (v[SCL_RADAR_DET_VALID] != 1.0f) continue;
    out.push_back({v[SCL_RADAR_DET_X], v[SCL_RADAR_DET_Y], v[SCL_RADAR_DET_Z], v[SCL_RADAR_DET_RANGE],
                   v[SCL_RADAR_DET_AZIMUTH], v[SCL_RADAR_DET_ELEVATION], v[SCL_RADAR_DET_VELOCITY],
                   v[SCL_RADAR_DET_RCS], v[SCL_RADAR_DET_SNR], instance ? instance->values<uint32_t>()[i] : kNoId,
                   class_id ? class_id->values<uint32_t>()[i] : kNoId, i});
  }
  return out;
}

struct Radar::DeviceState {
  DeviceState(Device& dev, const Radar& radar);
  Device* device = nullptr;
  cl::Kernel rays_kernel, detect_kernel;
  cl::Buffer azimuth_trig, elevation_trig;  // cos, sin of each ray's angles
  cl::Buffer returns;  // per ray, reused every frame (the queue runs in order)
  cl::Buffer no_raw;   // a stand-in for the raw channel when it is off
};

Radar::DeviceState::DeviceState(Device& dev, const Radar& radar) : device(&dev) {
  rays_kernel = dev.kernel("radar.cl", "radar_rays", "-DSCL_PACKET=" + std::to_string(dev.packet_width()));
  detect_kernel = dev.kernel("radar.cl", "radar_detect");
  returns = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, radar.rays_per_frame() * sizeof(RadarRayReturn));
  // The kernel's angles (kernels/radar_types.h): cosine, sine and the
  // one-way gain squared, exp(-2 k angle^2), in double.
  const RadarParams& p = radar.params_;
  const uint32_t columns = p.azimuth_bins() * p.rays_per_bin;
  const auto [k_az, k_el] = gain_exponents(p);
  std::vector<float> az, el;
  for (uint32_t a = 0; a < columns; ++a) {
    const double angle = -0.5 * p.hfov + p.hfov * (a + 0.5) / columns;
    az.insert(az.end(), {float(std::cos(angle)), float(std::sin(angle)), float(std::exp(-2 * k_az * angle * angle))});
  }
  for (uint32_t e = 0; e < p.elevation_rays; ++e) {
    const double angle = -0.5 * p.vfov + p.vfov * (e + 0.5) / p.elevation_rays;
    el.insert(el.end(), {float(std::cos(angle)), float(std::sin(angle)), float(std::exp(-2 * k_el * angle * angle))});
  }
  const auto table = [&](std::vector<float>& v) {
    return cl::Buffer(dev.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(float), v.data());
  };
  azimuth_trig = table(az);
  elevation_trig = table(el);
  no_raw = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, sizeof(float));
}

Radar::Radar(std::string name, Mount mount, SensorTiming timing, RadarParams params)
    : RayTracedSensor(std::move(name), mount, with_processing_interval(timing, params)), params_(std::move(params)) {}

Radar::~Radar() = default;

uint64_t Radar::rays_per_frame() const {
  return uint64_t(params_.azimuth_bins()) * params_.rays_per_bin * params_.elevation_rays;
}

void Radar::validate() const {
  RayTracedSensor::validate();
  const RadarParams& p = params_;
  const std::string where = "radar '" + name() + "'";
  if (!(p.frequency > 0) || !(p.bandwidth > 0) || !(p.chirp_time > 0) || p.chirps < 2)
    throw Error("frequency, bandwidth and chirp time must be > 0 and chirps >= 2", where);
  if (!(p.hfov > 0 && p.hfov <= 2 * M_PI + 1e-9)) throw Error("horizontal FOV must be in (0, 360] degrees", where);
  if (!(p.vfov > 0 && p.vfov <= M_PI)) throw Error("vertical FOV must be in (0, 180] degrees", where);
  if (!(p.azimuth_resolution > 0 && p.azimuth_resolution <= p.hfov))
    throw Error("azimuth resolution must be in (0, hfov]", where);
  if (p.rays_per_bin == 0 || p.elevation_rays == 0) throw Error("rays per bin and elevation rays must be >= 1", where);
  if (uint64_t(p.rays_per_bin) * p.elevation_rays > SCL_RADAR_MAX_BIN_RAYS)
    throw Error("rays_per_bin x elevation_rays is " + std::to_string(p.rays_per_bin * p.elevation_rays) +
                    ", more than the " + std::to_string(SCL_RADAR_MAX_BIN_RAYS) + " rays a bin may hold",
                where);
  if (!(p.min_range >= 0) || !(p.max_range > p.min_range)) throw Error("need 0 <= min range < max range", where);
  if (!(p.beamwidth_azimuth >= 0) || !(p.beamwidth_elevation >= 0)) throw Error("beam widths must be >= 0", where);
  if (!(p.reference_range > 0) || !std::isfinite(p.reference_rcs_dbsm) || !std::isfinite(p.snr_threshold_db))
    throw Error("the reference target needs a range > 0 and finite RCS and threshold", where);
  if (p.max_detections == 0 || p.max_detections > SCL_RADAR_MAX_DETECTIONS)
    throw Error("max detections must be 1.." + std::to_string(SCL_RADAR_MAX_DETECTIONS) + " per bin", where);
  const auto& n = p.noise;
  if (!(n.range >= 0 && n.azimuth >= 0 && n.elevation >= 0 && n.velocity >= 0 && n.rcs_db >= 0))
    throw Error("noise standard deviations must be >= 0", where);
  if (!(timing().window > 0)) throw Error("the window (coherent processing interval) must be > 0", where);
  if ((p.max_range / p.range_resolution() + 1) * p.chirps >= 4294967295.0)
    throw Error("range bins x chirps (range x Doppler cells) exceed the kernels' 32-bit cell index", where);
  if (rays_per_frame() > (uint64_t(1) << 31) - 1) throw Error("too many rays per frame for the kernels", where);
}

void Radar::generate(DeviceFrame& out, const RenderContext& ctx) {
  Device& dev = *ctx.device;
  const RadarParams& p = params_;
  if (!device_ || device_->device != &dev) device_ = std::make_unique<DeviceState>(dev, *this);
  DeviceState& st = *device_;

  RadarDeviceParams d{};
  d.pose = pose_window(ctx.pose_start, ctx.pose_end);
  const double window = ctx.end - ctx.start;
  const Eigen::Vector3d v = (ctx.pose_end.position - ctx.pose_start.position) / window;
  for (int k = 0; k < 3; ++k) d.sensor_velocity[k] = float(v[k]);
  d.azimuth_bins = p.azimuth_bins();
  d.rays_per_bin = p.rays_per_bin;
  d.elevation_rays = p.elevation_rays;
  d.max_detections = p.max_detections;
  d.hfov = float(p.hfov);
  d.vfov = float(p.vfov);
  d.min_range = float(p.min_range);
  d.max_range = float(p.max_range);
  d.range_resolution = float(p.range_resolution());
  d.velocity_resolution = float(p.velocity_resolution());
  d.max_velocity = float(p.max_velocity());
  d.doppler_bins = p.chirps;  // 2 v_max / dv = N
  const GainExponents k = gain_exponents(p);
  d.gain_k_azimuth = float(k.azimuth);
  d.gain_k_elevation = float(k.elevation);
  d.noise_power = float(std::pow(10.0, (p.reference_rcs_dbsm - p.snr_threshold_db) / 10.0) / std::pow(p.reference_range, 4));
  d.snr_threshold_db = float(p.snr_threshold_db);
  d.ray_solid_angle = float(p.hfov / (double(d.azimuth_bins) * p.rays_per_bin) * (p.vfov / p.elevation_rays));
  d.sigma_range = float(p.noise.range);
  d.sigma_azimuth = float(p.noise.azimuth);
  d.sigma_elevation = float(p.noise.elevation);
  d.sigma_velocity = float(p.noise.velocity);
  d.sigma_rcs_db = float(p.noise.rcs_db);
  d.window = float(window);
  d.stream_lo = uint32_t(ctx.stream), d.stream_hi = uint32_t(ctx.stream >> 32);
  d.frame_lo = uint32_t(ctx.frame), d.frame_hi = uint32_t(ctx.frame >> 32);
  d.raw_returns = p.raw_returns ? 1u : 0u;
  // dB/km of power to a power-law exponent per metre: gamma = A ln(10) / 10 / 1000.
  d.rain_attenuation =
      float(rain_attenuation_db_per_km(p.frequency, ctx.atmosphere.rain_rate) * std::log(10.0) / 10.0 / 1000.0);

  const size_t rays = rays_per_frame();
  DeviceChannel raw{"returns", uint32_t(rays), 1, SCL_RADAR_RETURN_FLOATS, {}, ElementType::Float32, kReturnUnits};
  if (p.raw_returns) raw.buffer = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, raw.size() * sizeof(float));
  cl::Kernel& k1 = st.rays_kernel;
  set_kernel_args(k1, 0, d, st.azimuth_trig, st.elevation_trig, st.returns, p.raw_returns ? raw.buffer : st.no_raw);
  ctx.scene->set_args(k1, 5);
  const int pw = dev.packet_width();
  dev.launch("radar rays", k1, packet_global_range((rays + pw - 1) / pw, pw), packet_local_range(pw));

  const uint32_t slots = d.azimuth_bins * p.max_detections;
  DeviceChannel detections{"detections", slots, 1, SCL_RADAR_DETECTION_FLOATS, {}, ElementType::Float32, kDetectionUnits};
  // Ids: -1 on the device ("none") arrives as kNoId (engine/frame.hpp).
  DeviceChannel instance{"instance", slots, 1, 1, {}, ElementType::UInt32, "1"};
  DeviceChannel class_id{"class", slots, 1, 1, {}, ElementType::UInt32, "1"};
  for (DeviceChannel* c : {&detections, &instance, &class_id})
    c->buffer = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, c->size() * sizeof(float));
  cl::Kernel& k2 = st.detect_kernel;
  set_kernel_args(k2, 0, d, st.returns, detections.buffer, instance.buffer, class_id.buffer);
  dev.launch("radar detect", k2, packet_global_range(d.azimuth_bins, 1), packet_local_range(1));
  for (DeviceChannel* c : {&detections, &instance, &class_id}) out.channels.push_back(std::move(*c));
  if (p.raw_returns) out.channels.push_back(std::move(raw));
}

}  // namespace sensorcl
