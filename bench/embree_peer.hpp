#pragma once
// The benchmark peer: the scene in Embree 3 (flattened, or the same two
// levels), and Embree tracing SensorCL's Ray lists on every hardware thread,
// one ray at a time or in 16-wide packets. Studies that compare against
// Embree (raycast, camera-budget) share it. Only with SENSORCL_HAVE_EMBREE.
#ifdef SENSORCL_HAVE_EMBREE
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include <embree3/rtcore.h>

#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/scene/scene.hpp"

namespace sensorcl::bench {

inline RTCScene embree_mesh_scene(RTCDevice device, const Mesh& mesh) {
  RTCScene s = rtcNewScene(device);
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), mesh.positions.size()));
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = mesh.positions[i][k];
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) idx[3 * t + k] = mesh.triangles[t][k];
  rtcCommitGeometry(g);
  rtcAttachGeometry(s, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(s);
  return s;
}

// The scene in Embree, either as the same two levels (a scene per mesh,
// instanced) or flattened into one world-space mesh, Embree's fastest form.
struct EmbreeScene {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<RTCScene> meshes;

  EmbreeScene(const Scene& scene, bool flat) {
    device = rtcNewDevice(nullptr);
    if (flat) {
      top = embree_mesh_scene(device, scene.flatten());
      return;
    }
    for (MeshId m = 0; m < scene.mesh_count(); ++m) meshes.push_back(embree_mesh_scene(device, scene.mesh(m)));
    top = rtcNewScene(device);
    for (InstanceId i = 0; i < scene.instance_count(); ++i) {
      const Instance& inst = scene.instance(i);
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(g, meshes[inst.mesh]);
      const Eigen::Matrix<float, 3, 4> m = inst.object_to_world.matrix().topRows<3>();
      float colmajor[12];
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r) colmajor[c * 3 + r] = m(r, c);
      rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, colmajor);
      rtcCommitGeometry(g);
      rtcAttachGeometryByID(top, g, i);
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(top);
  }
  ~EmbreeScene() {
    rtcReleaseScene(top);
    for (auto s : meshes) rtcReleaseScene(s);
    rtcReleaseDevice(device);
  }
};

// Runs fn(begin, end) over [0, n) in chunks on every hardware thread.
template <class Fn>
inline void parallel_chunks(size_t n, size_t chunk, Fn fn) {
  std::atomic<size_t> next{0};
  std::vector<std::thread> pool;
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  for (unsigned t = 0; t < threads; ++t)
    pool.emplace_back([&] {
      for (size_t b; (b = next.fetch_add(chunk)) < n;) fn(b, std::min(n, b + chunk));
    });
  for (auto& th : pool) th.join();
}

// Lane l of a 16-wide packet: one of our rays, at time 0, every mask bit.
inline void put_lane(RTCRay16& packet, int l, const Ray& r) {
  packet.org_x[l] = r.org[0], packet.org_y[l] = r.org[1], packet.org_z[l] = r.org[2];
  packet.dir_x[l] = r.dir[0], packet.dir_y[l] = r.dir[1], packet.dir_z[l] = r.dir[2];
  packet.tnear[l] = r.tmin, packet.tfar[l] = r.tmax, packet.mask[l] = ~0u;
  packet.time[l] = 0, packet.id[l] = 0, packet.flags[l] = 0;
}

inline void embree_single(const EmbreeScene& es, const std::vector<Ray>& rays, std::vector<float>& t) {
  parallel_chunks(rays.size(), 1024, [&](size_t b, size_t e) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = b; i < e; ++i) {
      RTCRayHit rh{};
      const Ray& r = rays[i];
      rh.ray.org_x = r.org[0], rh.ray.org_y = r.org[1], rh.ray.org_z = r.org[2];
      rh.ray.dir_x = r.dir[0], rh.ray.dir_y = r.dir[1], rh.ray.dir_z = r.dir[2];
      rh.ray.tnear = r.tmin, rh.ray.tfar = r.tmax, rh.ray.mask = ~0u;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(es.top, &ctx, &rh);
      t[i] = rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? INFINITY : rh.ray.tfar;
    }
  });
}

// The closest hits of `rays` in coherent 16-wide packets on every hardware
// thread: after each packet, lane_done(i, hits, l) for each of its rays i
// (lane l of `hits`; geomID RTC_INVALID_GEOMETRY_ID where it missed).
template <class LaneDone>
inline void for_each_packet16(const EmbreeScene& es, const std::vector<Ray>& rays, LaneDone lane_done) {
  parallel_chunks(rays.size(), 1024, [&](size_t b, size_t e) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (size_t p = b; p < e; p += 16) {
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[16];
      for (int l = 0; l < 16; ++l) {
        const size_t i = p + l;
        valid[l] = i < e ? -1 : 0;
        put_lane(rh.ray, l, rays[std::min(i, e - 1)]);
        rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, es.top, &ctx, &rh);
      for (int l = 0; l < 16 && p + l < e; ++l) lane_done(p + l, rh, l);
    }
  });
}

inline void embree_packet16(const EmbreeScene& es, const std::vector<Ray>& rays, std::vector<float>& t) {
  for_each_packet16(es, rays, [&](size_t i, const RTCRayHit16& rh, int l) {
    t[i] = rh.hit.geomID[l] == RTC_INVALID_GEOMETRY_ID ? INFINITY : rh.ray.tfar[l];
  });
}

}  // namespace sensorcl::bench
#endif
