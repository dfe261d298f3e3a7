// The lidar's host side: presets, parameter checks, the beam's sample-ray
// table, the column and channel angle tables, and the two kernel launches
// (kernels/lidar_beams.cl, kernels/lidar_reduce.cl) that are the model.
#include "sensorcl/sensors/lidar.hpp"

#include <algorithm>
#include <cmath>

#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/scene/pose_window.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/kernels/lidar_types.h"
#include "sensorcl/scene/atmosphere.hpp"

namespace sensorcl {

// Kernels and the buffers that stay for the lidar's life on one device.
struct Lidar::DeviceState {
  DeviceState(Device& dev, const Lidar& lidar);
  Device* device = nullptr;
  cl::Kernel samples_kernel, reduce_kernel;
  cl::Buffer elevations, column_angles, channel_angles, table;
  // Per sample ray, reused every frame (the device queue runs in order).
  cl::Buffer sample_range, sample_power, sample_ids;
  cl::Buffer fog;  // lidar_fog_table() of the current fog (one entry when clear)
  cl::Buffer precipitation;  // lidar_precipitation_table() of the current rain or snow (likewise)
  uint32_t fog_entries = 0, precip_entries = 0;
};

namespace {

constexpr double kDeg = M_PI / 180.0;
// Channel::unit of "points", one per component (x, y, z, intensity, ring,
// time offset, return index, valid).
constexpr const char* kLidarPointUnits = "m,m,m,1,1,s,1,1";

uint32_t mode_code(ReturnMode m) {
  switch (m) {
    case ReturnMode::First: return SCL_RETURN_FIRST;
    case ReturnMode::Last: return SCL_RETURN_LAST;
    case ReturnMode::Mean: return SCL_RETURN_MEAN;
    case ReturnMode::Dual: return SCL_RETURN_DUAL;
    case ReturnMode::Strongest: break;
  }
  return SCL_RETURN_STRONGEST;
}

// Column c's azimuth (header of sensors/lidar.hpp, docs/conventions.md); the
// kernels' angle-noise path computes the same in float.
double column_azimuth(const LidarParams& p, uint32_t c) {
  const double sign = p.scan_direction == ScanDirection::Clockwise ? -1.0 : 1.0;
  return sign * (-0.5 * p.hfov + p.hfov * (c + 0.5) / p.columns);
}

// The frame's channel `name` of `count` values of `type`, or null when the
// frame has none; another type or size throws.
const Channel* checked_channel(const Frame& frame, const char* name, ElementType type, size_t count,
                               const std::string& where) {
  const Channel* c = frame.find(name);
  if (!c) return nullptr;
  if (c->type() != type)
    throw Error(std::string("the '") + name + "' channel is " + element_type_name(c->type()) + ", not " +
                    element_type_name(type),
                where);
  if (c->size() != count) {
    const std::string values = type == ElementType::Float32 ? "floats" : element_type_name(type) + std::string(" values");
    throw Error(std::string("the '") + name + "' channel is not " + std::to_string(count) + " " + values + " (it has " +
                    std::to_string(c->size()) + ")",
                where);
  }
  return c;
}

// A uint32 channel of `count` ids beside "points", or null when the frame has none.
const Channel* id_channel(const Frame& frame, const char* name, size_t count, const std::string& where) {
  return checked_channel(frame, name, ElementType::UInt32, count, where);
}

uint32_t id_at(const Channel* c, size_t i) { return c ? c->values<uint32_t>()[i] : kNoLidarId; }

}  // namespace

LidarParams hdl32e() {
  LidarParams p;
  p.channels = 32;
  p.columns = 2250;  // 0.16 deg at 10 Hz
  p.scan_direction = ScanDirection::Clockwise;  // as the sensor spins, whatever LidarParams' default
  p.vfov_min = -30.67 * kDeg;
  p.vfov_max = 10.67 * kDeg;
  for (int i = 0; i < 32; ++i) p.elevations.push_back((-30.67 + 1.33 * i) * kDeg);
  p.min_range = 1.0;
  p.max_range = 100.0;
  p.h_divergence = p.v_divergence = 3e-3;
  p.noise.range = 0.02;
  return p;
}

LidarParams vlp16() {
  LidarParams p;
  p.channels = 16;
  p.columns = 1800;  // 0.2 deg at 10 Hz
  p.scan_direction = ScanDirection::Clockwise;
  p.vfov_min = -15.0 * kDeg;
  p.vfov_max = 15.0 * kDeg;
  for (int i = 0; i < 16; ++i) p.elevations.push_back((-15.0 + 2.0 * i) * kDeg);
  p.min_range = 0.5;
  p.max_range = 100.0;
  p.h_divergence = 3e-3;
  p.v_divergence = 1.5e-3;
  p.noise.range = 0.03;
  return p;
}

// Grid of the fog table: fine enough for a soft return a few metres out.
constexpr double kFogStep = 0.05;

std::vector<LidarFogPeak> lidar_fog_table(const LidarParams& p, const Atmosphere& atmosphere, double step) {
  std::vector<LidarFogPeak> table;
  if (!atmosphere.has_fog() || !(step > 0)) return table;
  const double alpha = atmosphere.lidar_extinction(), beta = atmosphere.fog_backscatter();
  const double pulse = 299792458.0 * p.pulse_width;  // c tau_H, m
  const auto overlap = [](double r) { return std::clamp((r - 0.9) / 0.1, 0.0, 1.0); };
  // I_soft(R): the integral by the midpoint rule, 256 points over the pulse.
  const auto soft = [&](double range) {
    const double span = std::min(range, pulse);
    const int n = 256;
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      const double u = (i + 0.5) * span / n, at = range - u;
      const double s = std::sin(M_PI * u / pulse);
      sum += s * s * overlap(at) * std::exp(-2 * alpha * at) / (at * at);
    }
    double intensity = M_PI * range * range * beta * sum * span / n;
    if (p.falloff_range > 0) intensity *= std::min(1.0, std::pow(p.falloff_range / range, 2));
    return intensity;
  };
  const size_t entries = size_t(std::ceil(p.max_range / step)) + 1;
  LidarFogPeak best{0.0f, 0.0f};
  for (size_t i = 0; i < entries; ++i) {
    const double range = i * step;
    if (range > 0) {
      const double s = soft(range);
      if (s > best.intensity) best = {float(s), float(range)};
    }
    table.push_back(best);
  }
  return table;
}

// Sums the rate nu(r) (sensors/lidar.hpp) by the midpoint rule, 8 points per
// step; the entries hold C at i step and D_min, A and the full intensity there.
std::vector<LidarPrecipEntry> lidar_precipitation_table(const LidarParams& p, const Atmosphere& atmosphere,
                                                        double step) {
  std::vector<LidarPrecipEntry> table;
  const Atmosphere::Particles particles = atmosphere.particles();
  if (!(particles.n0 > 0) || !(step > 0)) return table;
  const double alpha = atmosphere.lidar_extinction(), threshold = std::max(p.fog_threshold, 1e-9);
  const auto area = [&](double r) {
    return M_PI / 4 * (p.beam_diameter + p.h_divergence * r) * (p.beam_diameter + p.v_divergence * r);
  };
  const auto full = [&](double r) {
    double i = particles.reflectivity * std::clamp((r - 0.9) / 0.1, 0.0, 1.0) * std::exp(-2 * alpha * r);
    if (p.falloff_range > 0 && r > 0) i *= std::min(1.0, std::pow(p.falloff_range / r, 2));
    return i;
  };
  // D_min in mm: pi D^2 / 4 = A threshold / full (no particle can when full < threshold).
  const auto min_diameter = [&](double r) {
    const double f = full(r);
    return f >= threshold ? 1e3 * std::sqrt(4 * area(r) * threshold / (M_PI * f)) : INFINITY;
  };
  const auto rate = [&](double r) {
    return area(r) * particles.n0 / particles.lambda * std::exp(-particles.lambda * min_diameter(r));
  };
  const size_t entries = size_t(std::ceil(p.max_range / step)) + 1;
  double count = 0;
  for (size_t i = 0; i < entries; ++i) {
    const double r = i * step;
    if (i > 0)
      for (int k = 0; k < 8; ++k) count += rate(r - step + (k + 0.5) * step / 8) * step / 8;
    const double d = min_diameter(r);
    table.push_back({float(count), float(std::isfinite(d) ? d : 1e30), float(area(r)), float(full(r))});
  }
  return table;
}

std::vector<LidarPoint> lidar_points(const Frame& frame) {
  std::vector<LidarPoint> out;
  const Channel* pts = frame.find("points");
  const std::string where = "lidar_points (frame " + std::to_string(frame.sequence) + ")";
  if (!pts) throw Error("the frame has no 'points' channel: not a lidar frame", where);
  if (pts->components != SCL_LIDAR_POINT_FLOATS || !pts->holds<float>() ||
      pts->size() != size_t(pts->width) * pts->height * pts->components)
    throw Error("the 'points' channel is not " + std::to_string(SCL_LIDAR_POINT_FLOATS) + " floats per point", where);
  const Channel* instance = id_channel(frame, "instance", pts->width, where);
  const Channel* class_id = id_channel(frame, "class", pts->width, where);
  for (uint32_t i = 0; i < pts->width; ++i) {
    const float* v = &pts->floats()[size_t(i) * SCL_LIDAR_POINT_FLOATS];
    if (v[7] != 1.0f) continue;
    out.push_back({v[0], v[1], v[2], v[3], uint32_t(v[4]), v[5], uint32_t(v[6]), id_at(instance, i), id_at(class_id, i)});
  }
  return out;
}

Lidar::Lidar(std::string name, Mount mount, SensorTiming timing, LidarParams params)
    : RayTracedSensor(std::move(name), mount, timing), params_(std::move(params)) {
  build_sample_table();
}

Lidar::~Lidar() = default;

uint32_t Lidar::samples_per_beam() const { return static_cast<uint32_t>(table_.size()); }

// The beam's sample rays on a (2r - 1)^2 grid of cell centres over the
// divergence, optionally cut to an ellipse; power uniform or Gaussian,
// normalised to 1 per beam.
void Lidar::build_sample_table() {
  table_.clear();
  if (params_.sample_radius == 0 || params_.sample_radius > 6) return;
  const int n = 2 * int(params_.sample_radius) - 1;
  double total = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = (i + 0.5) / n * 2.0 - 1.0, v = (j + 0.5) / n * 2.0 - 1.0;
      if (params_.beam_shape == BeamShape::Elliptical && u * u + v * v > 1.0 + 1e-12) continue;
      const double s = params_.beam_sigma;
      const double power = s > 0 ? std::exp(-(u * u + v * v) / (2 * s * s)) : 1.0;
      const double daz = 0.5 * u * params_.h_divergence, del = 0.5 * v * params_.v_divergence;
      table_.push_back(LidarSample{float(std::cos(daz)), float(std::sin(daz)), float(std::cos(del)),
                                   float(std::sin(del)), float(power), {0, 0, 0}});
      total += power;
    }
  for (auto& t : table_) t.power = float(t.power / total);
}

std::vector<double> Lidar::channel_elevations() const {
  if (!params_.elevations.empty()) return params_.elevations;
  std::vector<double> e(params_.channels);
  for (uint32_t i = 0; i < params_.channels; ++i)
    e[i] = params_.channels == 1 ? 0.5 * (params_.vfov_min + params_.vfov_max)
                                 : params_.vfov_min + (params_.vfov_max - params_.vfov_min) * i / (params_.channels - 1);
  return e;
}

void Lidar::validate() const {
  RayTracedSensor::validate();
  const auto& p = params_;
  const std::string where = "lidar '" + name() + "'";
  if (p.columns == 0 || p.channels == 0) throw Error("columns and channels must be at least 1", where);
  if (p.sample_radius == 0 || p.sample_radius > 6) throw Error("sample radius must be 1..6 ((2r-1)^2 <= 121 rays per beam)", where);
  if (!(p.hfov > 0 && p.hfov <= 2 * M_PI + 1e-9)) throw Error("horizontal FOV must be in (0, 360] degrees", where);
  if (!p.elevations.empty() && p.elevations.size() != p.channels)
    throw Error("elevation table has " + std::to_string(p.elevations.size()) + " entries for " +
                    std::to_string(p.channels) + " channels",
                where);
  for (double e : channel_elevations())
    if (!(std::abs(e) <= M_PI / 2)) throw Error("channel elevations must lie within +-90 degrees", where);
  if (!(p.min_range >= 0) || !(p.max_range > p.min_range)) throw Error("need 0 <= min range < max range", where);
  if (!(p.h_divergence >= 0) || !(p.v_divergence >= 0)) throw Error("divergence angles must be >= 0", where);
  if (!(p.range_resolution >= 0)) throw Error("range resolution must be >= 0", where);
  if (!(p.beam_sigma >= 0)) throw Error("beam sigma must be >= 0", where);
  const auto& n = p.noise;
  if (!(n.range >= 0 && n.intensity >= 0 && n.azimuth >= 0 && n.elevation >= 0))
    throw Error("noise standard deviations must be >= 0", where);
  if (!(p.intensity_threshold >= 0) || !(p.falloff_range >= 0))
    throw Error("intensity threshold and falloff range must be >= 0", where);
  if (!(p.pulse_width > 0) || !(p.fog_threshold >= 0))
    throw Error("pulse width must be > 0 and fog threshold >= 0", where);
  if (!(p.beam_diameter >= 0) || !std::isfinite(p.beam_diameter)) throw Error("beam diameter must be >= 0", where);
  if (table_.empty()) throw Error("the beam shape leaves no sample ray", where);
  check_frame_size(where);
}

// The kernels index sample rays and output floats with 32-bit ints, so a
// frame beyond that is refused here, before any buffer is allocated, rather
// than failing (or wrapping) on the device.
void Lidar::check_frame_size(const std::string& where) const {
  constexpr uint64_t kMaxIndex = (uint64_t(1) << 31) - 1;
  const uint64_t samples = rays_per_frame();
  const uint64_t point_floats = uint64_t(params_.columns) * params_.channels * returns_per_beam() * SCL_LIDAR_POINT_FLOATS;
  if (samples > kMaxIndex || point_floats > kMaxIndex)
    throw Error(std::to_string(samples) + " sample rays per frame (" + std::to_string(params_.columns) + " columns x " +
                    std::to_string(params_.channels) + " channels x " + std::to_string(table_.size()) +
                    " rays per beam) and " + std::to_string(point_floats) +
                    " point values exceed what the kernels can index (2^31 - 1, 8 GiB of floats)",
                where);
}

uint64_t Lidar::rays_per_frame() const { return uint64_t(params_.columns) * params_.channels * table_.size(); }

Lidar::DeviceState::DeviceState(Device& dev, const Lidar& lidar) : device(&dev) {
  const LidarParams& p = lidar.params_;
  const std::string packet = "-DSCL_PACKET=" + std::to_string(dev.packet_width());
  samples_kernel = dev.kernel("lidar_beams.cl", "lidar_samples", packet);
  // The reduction specialised for this lidar's samples per beam and return
  // mode (kernels/lidar_reduce.cl): both are fixed at construction.
  reduce_kernel = dev.kernel("lidar_reduce.cl", "lidar_reduce",
                             "-DSCL_LIDAR_BEAM_SAMPLES=" + std::to_string(lidar.table_.size()) +
                                 " -DSCL_LIDAR_RETURN_MODE=" + std::to_string(mode_code(p.return_mode)));
  std::vector<float> elev;
  std::vector<CosSin> channel_cs, column_cs;
  for (double e : lidar.channel_elevations()) {
    elev.push_back(float(e));
    channel_cs.push_back({float(std::cos(e)), float(std::sin(e))});
  }
  for (uint32_t c = 0; c < p.columns; ++c) {
    const double az = column_azimuth(p, c);
    column_cs.push_back({float(std::cos(az)), float(std::sin(az))});
  }
  auto make = [&](const auto& v) {
    return cl::Buffer(dev.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(v[0]),
                      const_cast<void*>(static_cast<const void*>(v.data())));
  };
  elevations = make(elev);
  channel_angles = make(channel_cs);
  column_angles = make(column_cs);
  table = make(lidar.table_);
  const size_t samples = size_t(p.columns) * p.channels * lidar.table_.size();
  sample_range = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, samples * sizeof(float));
  sample_power = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, samples * sizeof(float));
  sample_ids = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, samples * SCL_LIDAR_SAMPLE_IDS * sizeof(uint32_t));
  fog = cl::Buffer(dev.context(), CL_MEM_READ_ONLY, sizeof(LidarFogPeak));
  precipitation = cl::Buffer(dev.context(), CL_MEM_READ_ONLY, sizeof(LidarPrecipEntry));
}

void Lidar::generate(DeviceFrame& out, const RenderContext& ctx) {
  Device& dev = *ctx.device;
  const auto& p = params_;
  const size_t beams = size_t(p.columns) * p.channels, samples = beams * table_.size();
  if (!device_ || device_->device != &dev) {
    device_ = std::make_unique<DeviceState>(dev, *this);
    fog_visibility_ = fog_rain_ = fog_snow_ = -1;
  }
  DeviceState& st = *device_;
  const Atmosphere& weather = ctx.atmosphere;
  if (weather.fog_visibility != fog_visibility_ || weather.rain_rate != fog_rain_ || weather.snow_rate != fog_snow_) {
    // New weather: its tables (a buffer keeps its one-entry placeholder when clear).
    const auto upload = [&dev](cl::Buffer& buffer, const auto& v) {
      if (!v.empty())
        buffer = cl::Buffer(dev.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * sizeof(v[0]),
                            const_cast<void*>(static_cast<const void*>(v.data())));
      return uint32_t(v.size());
    };
    st.fog_entries = upload(st.fog, lidar_fog_table(p, weather, kFogStep));
    st.precip_entries = upload(st.precipitation, lidar_precipitation_table(p, weather, kFogStep));
    fog_visibility_ = weather.fog_visibility;
    fog_rain_ = weather.rain_rate;
    fog_snow_ = weather.snow_rate;
  }
  LidarDeviceParams d{};
  d.pose = pose_window(ctx.pose_start, ctx.pose_end);
  d.columns = p.columns;
  d.channels = p.channels;
  d.samples = static_cast<uint32_t>(table_.size());
  d.return_mode = mode_code(p.return_mode);
  d.hfov = float(p.hfov);
  d.min_range = float(p.min_range);
  d.max_range = float(p.max_range);
  d.range_resolution = float(p.range_resolution);
  d.sigma_range = float(p.noise.range);
  d.sigma_intensity = float(p.noise.intensity);
  d.sigma_azimuth = float(p.noise.azimuth);
  d.sigma_elevation = float(p.noise.elevation);
  d.intensity_threshold = float(p.intensity_threshold);
  d.falloff_range = float(p.falloff_range);
  d.stream_lo = uint32_t(ctx.stream), d.stream_hi = uint32_t(ctx.stream >> 32);
  d.frame_lo = uint32_t(ctx.frame), d.frame_hi = uint32_t(ctx.frame >> 32);
  d.clockwise = p.scan_direction == ScanDirection::Clockwise ? 1u : 0u;
  d.extinction = float(ctx.atmosphere.lidar_extinction());
  d.fog_step = float(kFogStep);
  d.fog_entries = st.fog_entries;
  d.fog_threshold = float(p.fog_threshold);
  d.precip_entries = st.precip_entries;
  d.precip_lambda = float(weather.particles().lambda);

  cl::Kernel& k1 = st.samples_kernel;
  set_kernel_args(k1, 0, d, st.column_angles, st.channel_angles, st.table, st.sample_range, st.sample_power,
                  st.sample_ids);
  ctx.scene->set_args(k1, 7);
  const int pw = dev.packet_width();
  dev.launch("lidar samples", k1, packet_global_range((samples + pw - 1) / pw, pw), packet_local_range(pw));

  const uint32_t R = returns_per_beam();
  DeviceChannel range{"range", p.columns, p.channels, R, {}, ElementType::Float32, "m"};
  DeviceChannel intensity{"intensity", p.columns, p.channels, R, {}, ElementType::Float32, "1"};
  DeviceChannel xyz{"xyz", uint32_t(beams * R), 1, SCL_LIDAR_DEVICE_POINT_FLOATS, {}, ElementType::Float32, "m,m,m"};
  // Ids: -1 on the device ("no return") arrives as kNoId (engine/frame.hpp).
  DeviceChannel instance{"instance", p.columns, p.channels, R, {}, ElementType::UInt32, "1"};
  DeviceChannel class_id{"class", p.columns, p.channels, R, {}, ElementType::UInt32, "1"};
  for (DeviceChannel* c : {&range, &intensity, &instance, &class_id, &xyz})
    c->buffer = cl::Buffer(dev.context(), CL_MEM_READ_WRITE, c->size() * sizeof(float));
  cl::Kernel& k2 = st.reduce_kernel;
  set_kernel_args(k2, 0, d, st.fog, st.precipitation, st.elevations, st.column_angles, st.channel_angles, st.sample_range, st.sample_power,
                  st.sample_ids, range.buffer, intensity.buffer, instance.buffer, class_id.buffer, xyz.buffer);
  dev.launch("lidar reduce", k2, packet_global_range(beams, 1), packet_local_range(1));
  for (DeviceChannel* c : {&range, &intensity, &instance, &class_id, &xyz}) out.channels.push_back(std::move(*c));
}

void Lidar::assemble(Frame& frame, const FilterContext& ctx) const {
  const uint32_t R = returns_per_beam(), columns = params_.columns;
  const size_t n = size_t(columns) * params_.channels * R;
  const std::string where = "lidar '" + name() + "' frame " + std::to_string(frame.sequence);
  const auto input = [&](const char* channel, size_t values) {
    const Channel* c = checked_channel(frame, channel, ElementType::Float32, values, where);
    if (!c)
      throw Error(std::string("the downloaded frame has no '") + channel + "' channel (a device filter removed it?)",
                  where);
    return c->floats();
  };
  const std::span<const float> xyz = input("xyz", n * SCL_LIDAR_DEVICE_POINT_FLOATS);
  const std::span<const float> range = input("range", n);
  const std::span<const float> intensity = input("intensity", n);
  Channel points("points", ElementType::Float32, uint32_t(n), 1, SCL_LIDAR_POINT_FLOATS, kLidarPointUnits);
  std::span<float> out = points.floats();
  // The column's time offset, in float as the points have always carried it.
  const float window = float(ctx.end - ctx.start);
  size_t o = 0;
  for (uint32_t ch = 0; ch < params_.channels; ++ch)
    for (uint32_t c = 0; c < columns; ++c) {
      const float time = window * float(c) / float(columns);
      for (uint32_t k = 0; k < R; ++k, ++o) {
        float* pt = out.data() + o * SCL_LIDAR_POINT_FLOATS;
        const float* p = xyz.data() + o * SCL_LIDAR_DEVICE_POINT_FLOATS;
        const bool valid = !std::isnan(range[o]);  // the kernel writes NaN exactly where a return is invalid
        pt[0] = p[0], pt[1] = p[1], pt[2] = p[2];
        pt[3] = intensity[o];
        pt[4] = float(ch);
        pt[5] = time;
        pt[6] = float(k);
        pt[7] = valid ? 1.0f : 0.0f;
      }
    }
  std::erase_if(frame.channels, [](const Channel& c) { return c.name == "xyz"; });
  frame.channels.push_back(std::move(points));
}

}  // namespace sensorcl
