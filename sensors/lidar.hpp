#pragma once
/* Lidar - a spinning multi-beam lidar with beam divergence, multiple returns,
 * intensity, noise on the raw measurements and a rolling scan (report §4).
 *
 * | parameter           | unit | default      | meaning                                          |
 * |---------------------|------|--------------|--------------------------------------------------|
 * | columns             | -    | 1800         | horizontal samples (beams per channel) per scan   |
 * | channels            | -    | 16           | vertical channels (rings)                         |
 * | hfov                | rad  | 2 pi         | horizontal field of view, (0, 2 pi], centred on +x |
 * | scan_direction      | -    | clockwise    | seen from above: azimuth falls (clockwise) or rises with column |
 * | vfov_min, vfov_max  | rad  | -15°, +15°   | uniform channel elevations, when no table         |
 * | elevations          | rad  | (empty)      | explicit per-channel elevations (size channels)   |
 * | min_range/max_range | m    | 0.5 / 100    | returns outside are dropped                       |
 * | beam_shape          | -    | rectangular  | sample grid kept whole, or cut to an ellipse      |
 * | sample_radius r     | -    | 1            | (2r - 1)^2 sample rays per beam                    |
 * | h/v_divergence      | rad  | 3e-3 / 3e-3  | full divergence angles of the beam                |
 * | beam_sigma          | -    | 0            | Gaussian power profile, sigma in half-divergences; 0: uniform |
 * | return_mode         | -    | strongest    | strongest, first, last, mean, dual                |
 * | range_resolution    | m    | 0.1          | samples closer in range form one echo             |
 * | noise               | m, -, rad | 0       | Gaussian sigma of range, intensity, azimuth, elevation |
 * | intensity_threshold | -    | 0            | weaker echoes give no return                      |
 * | falloff_range       | m    | 0 (off)      | intensity x min(1, (falloff_range / range)^2)     |
 * | pulse_width         | s    | 20e-9        | half-power pulse width tau_H (fog's soft return)  |
 * | fog_threshold       | -    | 0.01         | fog and precipitation returns weaker than this are noise |
 * | beam_diameter       | m    | 0.01         | the beam's width at the lens (precipitation)      |
 *
 * Weather (the scene's Atmosphere, scene/atmosphere.hpp): every echo's
 * intensity is multiplied by e^(-2 alpha range), alpha the fog's and rain's
 * extinction. In fog, the beam also sees the soft return of its backscatter
 * (Hahner et al., ICCV 2021, eq. 7): for a pulse sin^2(pi t / 2 tau_H) over
 * [0, 2 tau_H] the received power at range R is, relative to the hard
 * return of a perfect perpendicular reflector at R (intensity 1),
 *   I_soft(R) = pi R^2 beta int_0^min(R, c tau_H) sin^2(pi u / (c tau_H)) xi(R - u)
 *               e^(-2 alpha (R - u)) / (R - u)^2 du
 * with xi the optics' overlap (0 below 0.9 m, 1 beyond 1 m, linear between).
 * lidar_fog_table() holds its maximum over R before each hard-target range;
 * when that clears fog_threshold and the mode puts it first (below), the
 * return is the fog's: at its range, with its intensity and no instance or
 * class id.
 *
 * Rain and snow: the beam of cross-section A(r) = pi/4 (b + theta_h r)
 * (b + theta_v r) (b the beam_diameter, theta the divergences) meets the
 * Atmosphere's particles, N(D) = n0 e^(-lambda D). One of diameter D at
 * range r fills f = min(1, pi D^2 / 4A) of the beam and returns
 *   I_p = rho f xi(r) F(r) e^(-2 alpha r)
 * (rho the particle's reflectivity, xi the overlap, F the falloff). It is
 * detectable when I_p >= fog_threshold, that is D >= D_min(r). Detectable
 * particles lie along the beam as a Poisson process of rate
 *   nu(r) = A(r) (n0 / lambda) e^(-lambda D_min(r))   per metre,
 * so a beam whose first hard target is at R meets one before R with
 * probability 1 - e^(-C(R)), C(R) the integral of nu up to R
 * (lidar_precipitation_table()). The kernel draws the first such particle
 * from the counter-based RNG (element: the beam, draw 2): its range by
 * inverting C, its diameter D_min + an exponential of scale 1 / lambda (the
 * distribution's tail). A beam expecting fewer than 2^-24 particles (the
 * uniform's resolution) draws none. Then
 * - it is a false return, with no ids, competing like the fog's soft return
 *   (the stronger of the two is the beam's atmospheric return);
 * - it shadows what lies behind it: surface echoes beyond it keep 1 - f of
 *   their power, and drop out when that falls below intensity_threshold;
 * - an atmospheric return takes the first reported return's place when the
 *   mode puts it there: always for first, when stronger for strongest, mean
 *   and dual, only when the beam has no echo for last.
 * Rain's drops (rho 0.05, at most a few mm) rarely clear the threshold;
 * snowflakes (rho 0.8, up to a centimetre and more) do, within metres.
 *
 * Intensity is the share of the beam's power an echo returns: sample share x
 * lidar reflectance x cos(incidence), summed over the echo's samples (1: the
 * whole beam back from a perpendicular perfect reflector). Dual mode reports
 * the strongest and the last echo (the second strongest when they coincide).
 *
 * Geometry (docs/conventions.md states it in full, tests/test_conventions.cpp
 * checks it): sensor axes x forward, y left, z up. Column i points at azimuth
 *   a_i = s (-hfov/2 + hfov (i + 0.5) / columns),  s = +1 anticlockwise, -1 clockwise
 * about z from +x (a full turn: column 0 just beside straight back, the scan
 * passing forward at its middle); channel (ring) j at channel_elevations()[j].
 *
 * Scan direction: the default is Clockwise, for LidarParams{} as for the
 * presets, because the common spinning lidars (Velodyne, Ouster) turn
 * clockwise seen from above, so a hand-built lidar orders its columns like
 * the sensors it stands for. Anticlockwise is SensorCL's order before 0.2.
 *
 * Timing: with a collection window w, column i fires at start + w i / columns
 * with the sensor pose and every moving instance interpolated there (6-DoF:
 * positions lerped, rotations nlerped): ranges and the incidence angle of
 * intensity are those of that moment. The incidence is measured against the
 * surface normal of kernels/surface.h: the mesh's vertex normals
 * interpolated with the hit's barycentrics where it has them (OBJ vn, PLY
 * nx/ny/nz, procedural shapes), else the face normal.
 *
 * Outputs, each (columns x channels x returns), element (column i, channel j,
 * return k) at index (j columns + i) returns + k:
 *   "range"      float32, m; NaN: no return
 *   "intensity"  float32, relative ("1"); 0: no return
 *   "instance"   uint32: Scene instance index of the surface the return came
 *                from (as the camera's "instance"); kNoId: no return
 *   "class"      uint32: that instance's Scene::instance(i).class_id; kNoId: no return
 *   "points"     a list of columns * channels * returns elements of 8 floats,
 *                same order: x, y, z in the sensor frame at the column's
 *                time, intensity, ring, time offset, return index, valid
 *                (float32, unit "m,m,m,1,1,s,1,1"). On the device, where
 *                a DeviceFilter sees the frame, it is "xyz", the first 3
 *                floats: assemble() adds the other 5 after the read-back.
 * An echo's ids are those of its strongest sample ray (the nearer of equals).
 * lidar_points() extracts the valid points; Frame::pose_at (engine/frame.hpp)
 * puts them in the world.
 */
#include <cstdint>
#include <memory>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/sensor.hpp"

namespace sensorcl {

struct LidarSample;  // kernels/lidar_types.h

enum class ReturnMode { Strongest, First, Last, Mean, Dual };
enum class BeamShape { Rectangular, Elliptical };
// Seen from above (from +z): the way the columns turn as the scan proceeds.
enum class ScanDirection { Clockwise, Anticlockwise };

struct SENSORCL_API LidarNoise {
  double range = 0;      // m
  double intensity = 0;  // relative
  double azimuth = 0;    // rad
  double elevation = 0;  // rad
};

struct SENSORCL_API LidarParams {
  uint32_t columns = 1800;
  uint32_t channels = 16;
  double hfov = 6.283185307179586;
  ScanDirection scan_direction = ScanDirection::Clockwise;  // see the top of the file for why
  double vfov_min = -0.2617993877991494;
  double vfov_max = 0.2617993877991494;
  std::vector<double> elevations;
  double min_range = 0.5;
  double max_range = 100.0;
  BeamShape beam_shape = BeamShape::Rectangular;
  uint32_t sample_radius = 1;
  double h_divergence = 3e-3;
  double v_divergence = 3e-3;
  double beam_sigma = 0.0;
  ReturnMode return_mode = ReturnMode::Strongest;
  double range_resolution = 0.1;
  LidarNoise noise;
  double intensity_threshold = 0.0;
  double falloff_range = 0.0;
  double pulse_width = 20e-9;
  double fog_threshold = 0.01;
  double beam_diameter = 0.01;
};

// Published figures: Velodyne HDL-32E (32 channels -30.67..+10.67 deg, 10 Hz,
// 0.16 deg steps, 3 mrad divergence: a 15 cm spot at 50 m, +-2 cm) and VLP-16
// (16 channels -15..+15 deg, 10 Hz, 0.2 deg, 3 x 1.5 mrad, +-3 cm).
SENSORCL_API LidarParams hdl32e();
SENSORCL_API LidarParams vlp16();
constexpr double kVelodyneRate = 10.0;

// The id of a point whose source surface is unknown (a file without ids).
constexpr uint32_t kNoLidarId = kNoId;  // engine/frame.hpp

struct SENSORCL_API LidarPoint {
  float x, y, z, intensity;
  uint32_t ring;
  float time;  // s after the frame's start
  uint32_t return_index;
  uint32_t instance = kNoLidarId;  // Scene instance index of the surface hit
  uint32_t class_id = kNoLidarId;  // that instance's class_id
};
// Throws sensorcl::Error for a frame that is not a lidar frame (no 'points'
// channel of 8 floats per point, or "instance" / "class" channels of another
// size): an empty result means no valid return. A frame without "instance"
// and "class" channels gives kNoLidarId ids.
SENSORCL_API std::vector<LidarPoint> lidar_points(const Frame& frame);

struct LidarFogPeak;  // kernels/lidar_types.h
struct Atmosphere;    // scene/atmosphere.hpp
// Entry i: the strongest soft return in `atmosphere`'s fog of a beam whose
// first hard target lies at range i * step (apparent intensity, range; the
// header's I_soft), i up to max_range / step. Empty without fog.
SENSORCL_API std::vector<LidarFogPeak> lidar_fog_table(const LidarParams& params, const Atmosphere& atmosphere,
                                                       double step);
struct LidarPrecipEntry;  // kernels/lidar_types.h
// Entry i: the precipitation a beam meets before range i * step (the
// header's C, D_min, A and rho xi F e^(-2 alpha r)), i up to max_range /
// step. Empty without rain or snow.
SENSORCL_API std::vector<LidarPrecipEntry> lidar_precipitation_table(const LidarParams& params,
                                                                     const Atmosphere& atmosphere, double step);

class SENSORCL_API Lidar : public RayTracedSensor {
public:
  Lidar(std::string name, Mount mount, SensorTiming timing, LidarParams params);
  ~Lidar() override;

  void validate() const override;
  uint64_t rays_per_frame() const override;
  bool samples_window() const override { return true; }
  void generate(DeviceFrame& out, const RenderContext& ctx) override;
  // "points" from the device's "xyz" (3 floats a point, SCL_LIDAR_DEVICE_POINT_FLOATS)
  // and "range" and "intensity": the other five floats follow from them and
  // from the point's index. Device filters see "xyz", host filters "points".
  void assemble(Frame& frame, const FilterContext& ctx) const override;

  const LidarParams& params() const { return params_; }
  std::vector<double> channel_elevations() const;
  uint32_t samples_per_beam() const;
  uint32_t returns_per_beam() const { return params_.return_mode == ReturnMode::Dual ? 2 : 1; }

private:
  // Kernels and constant buffers of the device the lidar runs on (defined
  // in lidar.cpp: this header names no OpenCL type).
  struct DeviceState;
  void build_sample_table();
  void check_frame_size(const std::string& where) const;

  LidarParams params_;
  std::vector<LidarSample> table_;  // the beam's sample rays (kernels/lidar_types.h)
  double fog_visibility_ = -1, fog_rain_ = -1, fog_snow_ = -1;  // the weather of the device tables (-1: none yet)
  std::unique_ptr<DeviceState> device_;
};

}  // namespace sensorcl
