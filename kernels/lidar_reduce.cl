/* Lidar, stage 2: one work-item per beam. Its samples, sorted by range, are
 * chained into echoes (a gap wider than range_resolution starts a new one);
 * an echo's intensity is the power of its samples, its range their
 * power-weighted mean. The return mode picks up to two echoes; noise is then
 * added to the raw measurements (range, intensity, azimuth, elevation) before
 * they become points (report section 4.2), from the counter-based RNG keyed
 * by (seed, sensor, frame, beam, return). An echo carries the ids of its
 * strongest sample (the nearer of equals): one surface, never a blend.
 * The atmosphere's extinction attenuates every echo by e^(-2 alpha range);
 * the first return may be the atmosphere's instead (fog's soft return, or a
 * rain drop or snowflake: tables from the host, sensors/lidar.hpp), which
 * carries no ids; a particle also shadows the echoes behind it.
 * Outputs per (beam, return): range and intensity (NaN and 0: no return),
 * instance and class ids as floats (-1: no return) and the point's x, y, z
 * (sensor frame at the column's time; NaN: no return). The rest of a
 * published point (intensity, ring, time offset, return index, valid) is
 * the intensity again or follows from the index and the range, so the host
 * adds it after the read-back (Lidar::assemble). 7 floats a return instead
 * of 12 made this kernel about 2x faster on 1.6 M one-sample beams: fewer
 * bytes, and fresh pages - no output buffer now passes glibc's 32 MB mmap
 * ceiling, so the heap reuses its pages (bench/README.md, lidar). */
#include "lidar_types.h"
#include "philox.h"

/* Specialised per lidar (sensors/lidar.cpp builds it with -D): the samples
 * per beam size the private arrays and bound the loops, and the return mode
 * is a constant, so a 1-sample "strongest" beam carries no 121-entry arrays
 * and no branches of the other modes. Unspecialised, both come from params. */
#ifdef SCL_LIDAR_BEAM_SAMPLES
#define SCL_SAMPLES(p) ((uint)SCL_LIDAR_BEAM_SAMPLES)
#else
#define SCL_LIDAR_BEAM_SAMPLES SCL_LIDAR_MAX_SAMPLES
#define SCL_SAMPLES(p) ((p)->samples)
#endif
#ifdef SCL_LIDAR_RETURN_MODE
#define SCL_MODE(p) ((uint)SCL_LIDAR_RETURN_MODE)
#else
#define SCL_MODE(p) ((p)->return_mode)
#endif

typedef struct Echo {
  float range;
  float power;
  float best_power; /* of its strongest sample, */
  uint best;        /* that sample's index in the beam */
} Echo;

/* Indices of the returns the mode reports; -1 where none. */
inline void pick_returns(uint mode, const Echo* e, int n, int* first, int* second) {
  *first = -1;
  *second = -1;
  if (n == 0) return;
  int strongest = 0;
  for (int i = 1; i < n; ++i)
    if (e[i].power > e[strongest].power) strongest = i; /* ties: the nearer echo */
  if (mode == SCL_RETURN_FIRST) *first = 0;
  else if (mode == SCL_RETURN_LAST) *first = n - 1;
  else if (mode == SCL_RETURN_DUAL) {
    *first = strongest;
    if (strongest != n - 1) *second = n - 1; /* Velodyne: strongest and last ... */
    else if (n > 1) {                         /* ... or, when they coincide, the second strongest */
      int next = -1;
      for (int i = 0; i < n; ++i)
        if (i != strongest && (next < 0 || e[i].power > e[next].power)) next = i;
      *second = next;
    }
  } else *first = strongest; /* strongest; mean has a single echo */
}

/* The first detectable precipitation particle before table entry `last`
 * (the first hard target's): the first
 * arrival of the Poisson process whose cumulative count the table holds
 * (inverted by bisection), its diameter from the size distribution's tail.
 * Returns its range (INFINITY: none) and sets its beam fill and intensity. */
inline float precipitation_particle(const LidarDeviceParams* p, global const LidarPrecipEntry* table, uint last,
                                    SclU32x4 u, float* fill, float* intensity) {
  const float arrival = -log(scl_u32_to_unit_float(u.v[0])); /* unit-rate exponential, > 0 */
  if (!(arrival < table[last].count)) return INFINITY;
  uint lo = 1, hi = last; /* the first entry past the arrival; entry 0 counts 0 */
  while (lo < hi) {
    const uint mid = (lo + hi) / 2;
    if (table[mid].count > arrival) hi = mid;
    else lo = mid + 1;
  }
  const float c0 = table[lo - 1].count, c1 = table[lo].count;
  const LidarPrecipEntry q = table[lo];
  const float diameter = q.min_diameter - log(scl_u32_to_unit_float(u.v[1])) / p->precip_lambda; /* mm */
  *fill = fmin(1.0f, 0.25e-6f * M_PI_F * diameter * diameter / q.beam_area);
  *intensity = q.full_intensity * *fill;
  return p->fog_step * ((float)(lo - 1) + (arrival - c0) / (c1 - c0));
}

/* Whether the atmosphere's return takes the first reported return's place. */
inline int atmosphere_replaces(uint mode, float atmosphere_power, int has_echo, float echo_power) {
  if (mode == SCL_RETURN_FIRST) return 1; /* it is always nearer than the target */
  if (mode == SCL_RETURN_LAST) return !has_echo;
  return atmosphere_power > echo_power;
}

kernel void lidar_reduce(LidarDeviceParams params, global const LidarFogPeak* fog,
                         global const LidarPrecipEntry* precipitation, global const float* elevations,
                         global const CosSin* columns,
                         global const CosSin* channels, global const float* sample_range,
                         global const float* sample_power, global const uint* sample_ids, global float* out_range,
                         global float* out_intensity, global float* out_instance, global float* out_class,
                         global float* out_xyz) {
  const LidarDeviceParams* p = &params;
  const uint beam = (uint)get_global_id(0);
  if (beam >= p->columns * p->channels) return;
  const uint c = beam % p->columns, ch = beam / p->columns;
  const uint mode = SCL_MODE(p), samples = SCL_SAMPLES(p);
  const uint returns = mode == SCL_RETURN_DUAL ? 2 : 1;

  /* Samples that hit, sorted by range (insertion sort: at most 121). */
  float r[SCL_LIDAR_BEAM_SAMPLES], w[SCL_LIDAR_BEAM_SAMPLES];
  uint idx[SCL_LIDAR_BEAM_SAMPLES];
  int n = 0;
  for (uint s = 0; s < samples; ++s) {
    const float range = sample_range[beam * samples + s];
    if (!(range < INFINITY)) continue;
    const float power = sample_power[beam * samples + s];
    int i = n++;
    for (; i > 0 && r[i - 1] > range; --i) {
      r[i] = r[i - 1];
      w[i] = w[i - 1];
      idx[i] = idx[i - 1];
    }
    r[i] = range;
    w[i] = power;
    idx[i] = s;
  }
  Echo echoes[SCL_LIDAR_BEAM_SAMPLES];
  int ne = 0;
  float weighted = 0.0f;
  for (int i = 0; i < n; ++i) {
    /* Not one && expression: with the mode a constant, clang warns of a constant operand. */
    int joins = 0;
    if (ne > 0) joins = mode == SCL_RETURN_MEAN || r[i] - r[i - 1] <= p->range_resolution;
    if (!joins) {
      if (ne > 0) echoes[ne - 1].range = echoes[ne - 1].power > 0.0f ? weighted / echoes[ne - 1].power : r[i - 1];
      echoes[ne].power = 0.0f;
      echoes[ne].best_power = w[i];
      echoes[ne].best = idx[i];
      weighted = 0.0f;
      ++ne;
    }
    if (w[i] > echoes[ne - 1].best_power) echoes[ne - 1].best_power = w[i], echoes[ne - 1].best = idx[i];
    echoes[ne - 1].power += w[i];
    weighted += w[i] * r[i];
  }
  if (ne > 0) echoes[ne - 1].range = echoes[ne - 1].power > 0.0f ? weighted / echoes[ne - 1].power : r[n - 1];
  /* Two-way extinction of the atmosphere (fog, rain, snow) on every echo. */
  if (p->extinction > 0.0f)
    for (int i = 0; i < ne; ++i) echoes[i].power *= exp(-2.0f * p->extinction * echoes[i].range);
  const SclKey key = scl_philox_key(((ulong)p->stream_hi << 32) | p->stream_lo);
  const ulong frame = ((ulong)p->frame_hi << 32) | p->frame_lo;

  /* The atmosphere's candidate return before the first hard target: the
   * stronger of the fog's soft return and a precipitation particle, which
   * also shadows the echoes behind it. */
  const float target = n > 0 ? r[0] : p->max_range;
  float atmosphere_range = NAN, atmosphere_power = 0.0f;
  if (p->fog_entries > 0) {
    const LidarFogPeak f = fog[min(p->fog_entries - 1, (uint)(target / p->fog_step))];
    if (f.intensity >= p->fog_threshold) atmosphere_range = f.range, atmosphere_power = f.intensity;
  }
  /* A beam expecting fewer than 2^-24 particles (the uniform's resolution)
   * draws none: light rain's drops then cost nothing. */
  const uint precip_last = p->precip_entries > 0 ? min(p->precip_entries - 1, (uint)(target / p->fog_step)) : 0u;
  if (p->precip_entries > 0 && precipitation[precip_last].count >= 0x1.0p-24f) {
    float fill = 0.0f, intensity = 0.0f;
    const float at = precipitation_particle(p, precipitation, precip_last,
                                            scl_philox4x32_10(scl_philox_counter(frame, beam, 2u), key), &fill,
                                            &intensity);
    if (at < INFINITY) {
      for (int i = 0; i < ne; ++i)
        if (echoes[i].range > at) echoes[i].power *= 1.0f - fill;
      if (intensity > atmosphere_power) atmosphere_range = at, atmosphere_power = intensity;
    }
  }

  int pick[2];
  pick_returns(mode, echoes, ne, &pick[0], &pick[1]);
  const int noisy = p->sigma_range > 0.0f || p->sigma_intensity > 0.0f || p->sigma_azimuth > 0.0f ||
                    p->sigma_elevation > 0.0f;
  const float az_sign = p->clockwise ? -1.0f : 1.0f; /* as the host's column table (sensors/lidar.cpp) */
  const float az0 = az_sign * (-0.5f * p->hfov + p->hfov * ((float)c + 0.5f) / (float)p->columns);
  /* Without angle noise the beam's direction is its table entry (the host's
   * cos / sin of az0 and of the channel's elevation): four scalar trig calls
   * per beam were most of the reduction of a one-sample beam. */
  const int angle_noise = p->sigma_azimuth > 0.0f || p->sigma_elevation > 0.0f;
  for (uint k = 0; k < returns; ++k) {
    const uint o = beam * returns + k;
    global float* pt = out_xyz + (size_t)o * SCL_LIDAR_DEVICE_POINT_FLOATS;
    const int e = pick[k];
    float echo_range = e >= 0 ? echoes[e].range : NAN, echo_power = e >= 0 ? echoes[e].power : 0.0f;
    /* The atmosphere's return (fog after Hahner et al. 2021, or a particle)
     * has no surface, hence no ids. */
    int from_atmosphere = 0;
    if (k == 0 && atmosphere_power > 0.0f &&
        atmosphere_replaces(mode, atmosphere_power, e >= 0, echo_power))
      from_atmosphere = 1, echo_range = atmosphere_range, echo_power = atmosphere_power;
    int valid = (e >= 0 || from_atmosphere) && echo_power >= p->intensity_threshold;
    /* The draw costs more than the rest of the reduction: only with noise on. */
    float z[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    if (noisy) scl_gaussian4(scl_philox4x32_10(scl_philox_counter(frame, beam, k), key), z);
    const float range = valid ? echo_range + p->sigma_range * z[0] : NAN;
    const float intensity = valid ? fmax(0.0f, echo_power + p->sigma_intensity * z[1]) : 0.0f;
    valid = valid && range >= p->min_range && range <= p->max_range;
    float ca = columns[c].c, sa = columns[c].s, ce = channels[ch].c, se = channels[ch].s;
    if (angle_noise) {
      const float az = az0 + p->sigma_azimuth * z[2];
      const float el = elevations[ch] + p->sigma_elevation * z[3];
      ca = cos(az), sa = sin(az), ce = cos(el), se = sin(el);
    }
    out_range[o] = valid ? range : NAN;
    out_intensity[o] = valid ? intensity : 0.0f;
    const int surface = valid && !from_atmosphere;
    const global uint* ids = sample_ids + ((size_t)beam * samples + (surface ? echoes[e].best : 0)) * SCL_LIDAR_SAMPLE_IDS;
    out_instance[o] = surface ? (float)ids[0] : -1.0f;
    out_class[o] = surface ? (float)ids[1] : -1.0f;
    pt[0] = valid ? range * ce * ca : NAN;
    pt[1] = valid ? range * ce * sa : NAN;
    pt[2] = valid ? range * se : NAN;
  }
}
