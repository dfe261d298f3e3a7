/* Lidar, stage 1: every sample ray of every beam (Goodin et al.'s beam
 * discretisation). Ray r is sample r % S of beam b = r / S, and beam b is
 * column b % columns of channel b / columns, so a packet holds neighbouring
 * samples of neighbouring columns: coherent rays.
 * Writes, per sample, the range of the first surface (+INFINITY: none within
 * [min_range, max_range]) and the power it returns: its share of the beam x
 * lidar reflectance x cos(incidence) [x range falloff], and for a hit the
 * surface's ids (Scene instance index, class_id) for semantic points. The incidence is
 * taken against the surface normal of kernels/surface.h (interpolated vertex
 * normals where the mesh has them, else the face normal) at the column's
 * moment: a moving instance has turned by then. */
#include "raycast.h"
#include "lidar_types.h"
#include "surface.h"

kernel void lidar_samples(LidarDeviceParams params, global const CosSin* columns, global const CosSin* channels,
                          global const LidarSample* table, global float* sample_range, global float* sample_power,
                          global uint* sample_ids, SCL_SCENE_PARAMS) {
  const LidarDeviceParams* p = &params;
  const uint total = p->columns * p->channels * p->samples;
  const uint base = (uint)get_global_id(0) * SCL_PACKET;
  if (base >= total) return;

  float ox[SCL_PACKET], oy[SCL_PACKET], oz[SCL_PACKET], dx[SCL_PACKET], dy[SCL_PACKET], dz[SCL_PACKET];
  float t1[SCL_PACKET], when[SCL_PACKET];
  /* Divide once per packet, then step (sample, column, channel) with carries. */
  uint s = base % p->samples, b = base / p->samples;
  uint c = b % p->columns, ch = b / p->columns;
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint cc = ch < p->channels ? c : p->columns - 1, chh = min(ch, p->channels - 1);
    when[l] = (float)cc / (float)p->columns;
    const PoseAt1 pose = scl_pose_at1(p->pose, when[l]);
    /* Beam axis (column, channel) turned by the sample's offsets, by the
     * angle-sum formulas on precomputed cosines and sines. */
    const LidarSample t = table[s];
    const CosSin a = columns[cc], e = channels[chh];
    const float ca = a.c * t.cos_d_azimuth - a.s * t.sin_d_azimuth, sa = a.s * t.cos_d_azimuth + a.c * t.sin_d_azimuth;
    const float ce = e.c * t.cos_d_elevation - e.s * t.sin_d_elevation, se = e.s * t.cos_d_elevation + e.c * t.sin_d_elevation;
    dx[l] = ce * ca, dy[l] = ce * sa, dz[l] = se;
    scl_rotate1(pose.qx, pose.qy, pose.qz, pose.qw, &dx[l], &dy[l], &dz[l]);
    ox[l] = pose.px, oy[l] = pose.py, oz[l] = pose.pz;
    t1[l] = base + (uint)l < total ? p->max_range : -INFINITY;
    if (++s == p->samples) {
      s = 0;
      if (++c == p->columns) c = 0, ++ch;
    }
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
  scl_trace_at(&scene, &ray, &h, 0, 1, SCL_LOADN(when));

  float t[SCL_PACKET], bu[SCL_PACKET], bv[SCL_PACKET];
  int tri[SCL_PACKET], slot[SCL_PACKET];
  SCL_STOREN(h.t, t);
  SCL_STOREN(h.u, bu);
  SCL_STOREN(h.v, bv);
  SCL_STOREN(h.tri, tri);
  SCL_STOREN(h.slot, slot);
  for (int l = 0; l < SCL_PACKET && base + (uint)l < total; ++l) {
    const uint r = base + (uint)l;
    /* A surface inside the dead zone (closer than min_range) blocks the beam
     * without a return, as in a real sensor. */
    if (tri[l] < 0 || t[l] < p->min_range) {
      sample_range[r] = INFINITY;
      sample_power[r] = 0.0f;
      continue;
    }
    float n[3];
    scl_surface_normal(&scene, tri[l], slot[l], bu[l], bv[l], dx[l], dy[l], dz[l], 1, when[l], n);
    const float cosine = fabs(n[0] * dx[l] + n[1] * dy[l] + n[2] * dz[l]);
    float power = table[r % p->samples].power * scl_material(&scene, tri[l]).lidar_reflectance * cosine;
    if (p->falloff_range > 0.0f) power *= fmin(1.0f, (p->falloff_range / t[l]) * (p->falloff_range / t[l]));
    sample_range[r] = t[l];
    sample_power[r] = power;
    sample_ids[(size_t)r * SCL_LIDAR_SAMPLE_IDS + 0] = scene.instances[slot[l]].instance;
    sample_ids[(size_t)r * SCL_LIDAR_SAMPLE_IDS + 1] = scene.shading[slot[l]].class_id;
  }
}
