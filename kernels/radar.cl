/* Radar (sensors/radar.hpp states the model): two stages.
 *
 * radar_rays - every ray of the azimuth x elevation grid, traced at the
 * middle of the coherent processing interval (the window). A hit at range R
 * with incidence theta on a material of radar reflectivity rho and exponent
 * n contributes
 *   sigma_i = rho R^2 dOmega cos^n(theta)     (m^2; dOmega = d_az d_el cos el)
 *   P_i     = sigma_i G(az, el)^2 / R^4       (two-way antenna gain)
 *             x e^(-2 gamma R)                  (rain, ITU-R P.838-3)
 * and its radial velocity v_r = (v_point - v_sensor) . u, u the ray's unit
 * direction: positive receding. A moving instance's point velocity is the
 * window's mean, from its motion record; static surfaces have none.
 *
 * radar_detect - one work-item per azimuth bin. Its rays' returns fall into
 * range x Doppler cells (floor(R / dR), folded v_r in bins of dv); a cell
 * is a detection when its SNR (summed power over the noise floor) clears
 * the threshold and no neighbouring cell (range and Doppler +-1, Doppler
 * wrapping) is stronger. The strongest max_detections of a bin are
 * reported, in cell order, with power-weighted range, angles and velocity,
 * the RCS the radar infers (P R^4 / G^2) and the ids of the strongest ray;
 * then noise from the counter-based RNG keyed by (seed, sensor, frame, bin,
 * slot). */
#include "raycast.h"
#include "radar_types.h"
#include "surface.h"
#include "philox.h"

inline float scl_radar_azimuth(const RadarDeviceParams* p, uint a) {
  const uint rays = p->azimuth_bins * p->rays_per_bin;
  return -0.5f * p->hfov + p->hfov * ((float)a + 0.5f) / (float)rays;
}

inline float scl_radar_elevation(const RadarDeviceParams* p, uint e) {
  return -0.5f * p->vfov + p->vfov * ((float)e + 0.5f) / (float)p->elevation_rays;
}

/* v folded into [-v_max, v_max), as the chirp sequence's phase sees it. */
inline float scl_radar_fold(const RadarDeviceParams* p, float v) {
  const float span = 2.0f * p->max_velocity;
  return v - span * floor((v + p->max_velocity) / span);
}

inline float scl_radar_gain(const RadarDeviceParams* p, float az, float el) {
  return exp(-p->gain_k_azimuth * az * az - p->gain_k_elevation * el * el);
}

/* Mean velocity over the window of the point x (world, at the window's
 * middle) of the instance in `slot`: zero for a static one. */
inline void scl_point_velocity(const SceneView* s, int slot, float window, const float* x, float* v) {
  v[0] = v[1] = v[2] = 0.0f;
  global const DeviceInstance* inst = s->instances + slot;
  if (inst->motion == SCL_NO_HIT || !(window > 0.0f)) return;
  const PoseWindow m = s->motions[inst->motion];
  const PoseAt1 mid = scl_pose_at1(m, 0.5f), a = scl_pose_at1(m, 0.0f), b = scl_pose_at1(m, 1.0f);
  float ox = x[0] - mid.px, oy = x[1] - mid.py, oz = x[2] - mid.pz;
  scl_rotate1(-mid.qx, -mid.qy, -mid.qz, mid.qw, &ox, &oy, &oz);
  float ax = ox, ay = oy, az = oz, bx = ox, by = oy, bz = oz;
  scl_rotate1(a.qx, a.qy, a.qz, a.qw, &ax, &ay, &az);
  scl_rotate1(b.qx, b.qy, b.qz, b.qw, &bx, &by, &bz);
  v[0] = ((bx + b.px) - (ax + a.px)) / window;
  v[1] = ((by + b.py) - (ay + a.py)) / window;
  v[2] = ((bz + b.pz) - (az + a.pz)) / window;
}

/* cos^n(theta): whole exponents (the common ones) by multiplication. */
inline float scl_radar_lobe(float cosine, float n) {
  if (!(cosine > 0.0f)) return 0.0f;
  return n == floor(n) && n <= 16.0f ? pown(cosine, (int)n) : pow(cosine, n);
}

/* azimuth_trig / elevation_trig: per azimuth ray and per elevation ray the
 * cosine and sine of its angle and its one-way antenna gain squared (the
 * two-way gain G^2 is their product): the host's, in double, so no
 * transcendental function runs per ray. */
kernel void radar_rays(RadarDeviceParams params, global const float* azimuth_trig, global const float* elevation_trig,
                       global RadarRayReturn* returns, global float* raw, SCL_SCENE_PARAMS) {
  const RadarDeviceParams* p = &params;
  const uint columns = p->azimuth_bins * p->rays_per_bin;
  const uint total = columns * p->elevation_rays;
  const uint base = (uint)get_global_id(0) * SCL_PACKET;
  if (base >= total) return;
  const PoseAt1 pose = scl_pose_at1(p->pose, 0.5f);

  float ox[SCL_PACKET], oy[SCL_PACKET], oz[SCL_PACKET], dx[SCL_PACKET], dy[SCL_PACKET], dz[SCL_PACKET];
  float t1[SCL_PACKET], az[SCL_PACKET], el[SCL_PACKET];
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint r = min(base + (uint)l, total - 1), a = r % columns, e = r / columns;
    az[l] = scl_radar_azimuth(p, a);
    el[l] = scl_radar_elevation(p, e);
    const float ce = elevation_trig[3 * e];
    dx[l] = ce * azimuth_trig[3 * a], dy[l] = ce * azimuth_trig[3 * a + 1], dz[l] = elevation_trig[3 * e + 1];
    scl_rotate1(pose.qx, pose.qy, pose.qz, pose.qw, &dx[l], &dy[l], &dz[l]);
    ox[l] = pose.px, oy[l] = pose.py, oz[l] = pose.pz;
    t1[l] = base + (uint)l < total ? p->max_range : -INFINITY;
  }
  RayPacket ray;
  ray.ox = SCL_LOADN(ox);
  ray.oy = SCL_LOADN(oy);
  ray.oz = SCL_LOADN(oz);
  ray.dx = SCL_LOADN(dx);
  ray.dy = SCL_LOADN(dy);
  ray.dz = SCL_LOADN(dz);
  ray.tmin = (realN)(0.0f);
  HitPacket h = scl_no_hit(SCL_LOADN(t1));
  const SceneView scene = SCL_SCENE_VIEW();
  scl_trace_at(&scene, &ray, &h, 0, 1, (realN)(0.5f));

  float t[SCL_PACKET], bu[SCL_PACKET], bv[SCL_PACKET];
  int tri[SCL_PACKET], slot[SCL_PACKET];
  SCL_STOREN(h.t, t);
  SCL_STOREN(h.u, bu);
  SCL_STOREN(h.v, bv);
  SCL_STOREN(h.tri, tri);
  SCL_STOREN(h.slot, slot);
  for (int l = 0; l < SCL_PACKET && base + (uint)l < total; ++l) {
    const uint r = base + (uint)l;
    RadarRayReturn out;
    out.range = INFINITY;
    out.radial_velocity = out.rcs = out.power = 0.0f;
    out.instance = out.class_id = SCL_NO_HIT;
    /* A surface inside min_range blocks the ray without a return. */
    if (tri[l] >= 0 && t[l] >= p->min_range) {
      float n[3];
      scl_surface_normal(&scene, tri[l], slot[l], bu[l], bv[l], dx[l], dy[l], dz[l], 1, 0.5f, n);
      const float cosine = fabs(n[0] * dx[l] + n[1] * dy[l] + n[2] * dz[l]);
      const DeviceMaterial m = scl_material(&scene, tri[l]);
      const float lobe = scl_radar_lobe(cosine, m.radar_exponent);
      const uint a = r % columns, e = r / columns;
      const float area = t[l] * t[l] * p->ray_solid_angle * elevation_trig[3 * e]; /* R^2 dOmega */
      const float gain2 = azimuth_trig[3 * a + 2] * elevation_trig[3 * e + 2];
      const float x[3] = {ox[l] + t[l] * dx[l], oy[l] + t[l] * dy[l], oz[l] + t[l] * dz[l]};
      float v[3];
      scl_point_velocity(&scene, slot[l], p->window, x, v);
      out.range = t[l];
      out.rcs = m.radar_reflectivity * area * lobe;
      out.power = m.radar_reflectivity * p->ray_solid_angle * elevation_trig[3 * e] * lobe * gain2 / (t[l] * t[l]);
      if (p->rain_attenuation > 0.0f) out.power *= exp(-2.0f * p->rain_attenuation * t[l]);
      out.radial_velocity = (v[0] - p->sensor_velocity[0]) * dx[l] + (v[1] - p->sensor_velocity[1]) * dy[l] +
                            (v[2] - p->sensor_velocity[2]) * dz[l];
      out.instance = scene.instances[slot[l]].instance;
      out.class_id = scene.shading[slot[l]].class_id;
    }
    returns[r] = out;
    if (p->raw_returns) {
      global float* o = raw + (size_t)r * SCL_RADAR_RETURN_FLOATS;
      const int hit = out.range < INFINITY;
      o[0] = hit ? out.range : NAN;
      o[1] = az[l];
      o[2] = el[l];
      o[3] = hit ? out.radial_velocity : NAN;
      o[4] = out.rcs;
      o[5] = hit ? (float)out.instance : -1.0f;
    }
  }
}

/* The cell of a return: range bin x Doppler bin. */
inline uint scl_radar_cell(const RadarDeviceParams* p, RadarRayReturn r) {
  const uint range_bin = (uint)(r.range / p->range_resolution);
  const float v = scl_radar_fold(p, r.radial_velocity);
  const uint doppler_bin = min(p->doppler_bins - 1, (uint)((v + p->max_velocity) / p->velocity_resolution));
  return range_bin * p->doppler_bins + doppler_bin;
}

/* Whether cells a and b touch: range bins and (wrapping) Doppler bins at
 * most one apart. */
inline int scl_radar_neighbours(uint a, uint b, uint doppler_bins) {
  const uint ra = a / doppler_bins, rb = b / doppler_bins;
  const uint da = a % doppler_bins, db = b % doppler_bins;
  const uint dd = da > db ? da - db : db - da;
  return (ra > rb ? ra - rb : rb - ra) <= 1 && (dd <= 1 || dd == doppler_bins - 1);
}

/* Cell i outranks cell j: more power, or as much and the lower cell. */
inline int scl_radar_stronger(float pi, uint ki, float pj, uint kj) { return pi > pj || (pi == pj && ki < kj); }

kernel void radar_detect(RadarDeviceParams params, global const RadarRayReturn* returns, global float* detections,
                         global float* out_instance, global float* out_class) {
  const RadarDeviceParams* p = &params;
  const uint bin = (uint)get_global_id(0);
  if (bin >= p->azimuth_bins) return;
  const uint columns = p->azimuth_bins * p->rays_per_bin;

  /* The bin's returns sorted by cell (insertion sort; equal cells keep ray order). */
  uint key[SCL_RADAR_MAX_BIN_RAYS], ray[SCL_RADAR_MAX_BIN_RAYS];
  int n = 0;
  for (uint e = 0; e < p->elevation_rays; ++e)
    for (uint j = 0; j < p->rays_per_bin; ++j) {
      const uint r = e * columns + bin * p->rays_per_bin + j;
      const RadarRayReturn ret = returns[r];
      if (!(ret.range < INFINITY) || !(ret.power > 0.0f)) continue;
      const uint k = scl_radar_cell(p, ret);
      int i = n++;
      for (; i > 0 && key[i - 1] > k; --i) key[i] = key[i - 1], ray[i] = ray[i - 1];
      key[i] = k, ray[i] = r;
    }
  /* Cells: runs of one key. */
  uint cell_key[SCL_RADAR_MAX_BIN_RAYS], cell_first[SCL_RADAR_MAX_BIN_RAYS + 1];
  float cell_power[SCL_RADAR_MAX_BIN_RAYS];
  int cells = 0;
  for (int i = 0; i < n; ++i) {
    if (i == 0 || key[i] != key[i - 1]) {
      cell_key[cells] = key[i], cell_first[cells] = (uint)i, cell_power[cells] = 0.0f;
      ++cells;
    }
    cell_power[cells - 1] += returns[ray[i]].power;
  }
  cell_first[cells] = (uint)n;

  const float floor_db = p->snr_threshold_db;
  /* Peaks above the threshold; the strongest max_detections of them are
   * kept. Cells are sorted by range bin, so a cell's neighbours lie among
   * the cells of range bins rb - 1 .. rb + 1 around it. */
  int peak[SCL_RADAR_MAX_BIN_RAYS];
  int peaks = 0;
  for (int c = 0; c < cells; ++c) {
    peak[c] = 10.0f * log10(cell_power[c] / p->noise_power) >= floor_db;
    const uint rb = cell_key[c] / p->doppler_bins;
    int lo = c;
    while (lo > 0 && cell_key[lo - 1] / p->doppler_bins + 1 >= rb) --lo;
    for (int o = lo; o < cells && peak[c] && cell_key[o] / p->doppler_bins <= rb + 1; ++o)
      if (o != c && scl_radar_neighbours(cell_key[c], cell_key[o], p->doppler_bins) &&
          scl_radar_stronger(cell_power[o], cell_key[o], cell_power[c], cell_key[c]))
        peak[c] = 0;
    peaks += peak[c];
  }
  const SclKey rng = scl_philox_key(((ulong)p->stream_hi << 32) | p->stream_lo);
  const ulong frame = ((ulong)p->frame_hi << 32) | p->frame_lo;
  const int noisy = p->sigma_range > 0.0f || p->sigma_azimuth > 0.0f || p->sigma_elevation > 0.0f ||
                    p->sigma_velocity > 0.0f || p->sigma_rcs_db > 0.0f;
  uint slot = 0;
  for (int c = 0; c < cells && slot < p->max_detections; ++c) {
    if (!peak[c]) continue;
    uint rank = 0;
    for (int o = 0; peaks > (int)p->max_detections && o < cells; ++o)
      if (peak[o] && o != c && scl_radar_stronger(cell_power[o], cell_key[o], cell_power[c], cell_key[c])) ++rank;
    if (rank >= p->max_detections) continue;
    /* Power-weighted means over the cell's returns. */
    float power = 0.0f, range = 0.0f, velocity = 0.0f, azimuth = 0.0f, elevation = 0.0f, best = -1.0f;
    uint best_ray = ray[cell_first[c]];
    for (uint i = cell_first[c]; i < cell_first[c + 1]; ++i) {
      const RadarRayReturn ret = returns[ray[i]];
      power += ret.power;
      range += ret.power * ret.range;
      velocity += ret.power * scl_radar_fold(p, ret.radial_velocity);
      azimuth += ret.power * scl_radar_azimuth(p, ray[i] % columns);
      elevation += ret.power * scl_radar_elevation(p, ray[i] / columns);
      if (ret.power > best) best = ret.power, best_ray = ray[i];
    }
    range /= power, velocity /= power, azimuth /= power, elevation /= power;
    const float gain = scl_radar_gain(p, azimuth, elevation);
    float rcs_db = 10.0f * log10(power * range * range * range * range / (gain * gain));
    const float snr_db = 10.0f * log10(power / p->noise_power);
    if (noisy) {
      float z[4], w0, w1;
      scl_gaussian4(scl_philox4x32_10(scl_philox_counter(frame, bin, 2 * slot), rng), z);
      scl_gaussian2(scl_philox4x32_10(scl_philox_counter(frame, bin, 2 * slot + 1), rng), &w0, &w1);
      range = fmax(0.0f, range + p->sigma_range * z[0]);
      azimuth += p->sigma_azimuth * z[1];
      elevation += p->sigma_elevation * z[2];
      velocity = scl_radar_fold(p, velocity + p->sigma_velocity * z[3]);
      rcs_db += p->sigma_rcs_db * w0;
    }
    const uint o = bin * p->max_detections + slot;
    global float* d = detections + (size_t)o * SCL_RADAR_DETECTION_FLOATS;
    d[SCL_RADAR_DET_X] = range * cos(elevation) * cos(azimuth);
    d[SCL_RADAR_DET_Y] = range * cos(elevation) * sin(azimuth);
    d[SCL_RADAR_DET_Z] = range * sin(elevation);
    d[SCL_RADAR_DET_RANGE] = range;
    d[SCL_RADAR_DET_AZIMUTH] = azimuth;
    d[SCL_RADAR_DET_ELEVATION] = elevation;
    d[SCL_RADAR_DET_VELOCITY] = velocity;
    d[SCL_RADAR_DET_RCS] = rcs_db;
    d[SCL_RADAR_DET_SNR] = snr_db;
    d[SCL_RADAR_DET_VALID] = 1.0f;
    out_instance[o] = (float)returns[best_ray].instance;
    out_class[o] = (float)returns[best_ray].class_id;
    ++slot;
  }
  for (; slot < p->max_detections; ++slot) {
    const uint o = bin * p->max_detections + slot;
    global float* d = detections + (size_t)o * SCL_RADAR_DETECTION_FLOATS;
    for (int k = 0; k < SCL_RADAR_DETECTION_FLOATS; ++k) d[k] = k == SCL_RADAR_DET_VALID ? 0.0f : NAN;
    out_instance[o] = -1.0f;
    out_class[o] = -1.0f;
  }
}
