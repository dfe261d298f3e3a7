// Study `camera-budget` (issue 17): how close the shaded camera comes to its
// ray budget. The camera's frame time against the time Embree's 16-wide
// packets take for the same primary and shadow rays, rounds interleaved in
// one run, so the ratio holds on a noisy machine.
//
// The camera is the reference rig's (bench/rigs.hpp sunlit_camera: FOV lens
// 80.7 deg, a sun, ambient and sky), 1280x720 (--quick: 320x180), standing 2 m
// above the reference scene's ground at its centre, looking along +x.
//   SensorCL  the camera's kernel seconds per frame (Device::stats, kernel
//             "camera": primary rays, shading, shadow rays, outputs) through a
//             SensorManager, one frame at 30 Hz after another;
//   Embree    on every hardware thread, the scene flattened (its fastest
//             form): the same lens and pose's primary rays in 4x4 tiles
//             (rtcIntersect16), then from every hit that faces the sun a
//             shadow ray towards it (rtcOccluded16), from the hit point moved
//             shadow_eps (1 + t) along the normal facing the ray, as the
//             kernel does. Only traversal: no shading, no outputs.
// Prints `ratio camera-budget <SensorCL / Embree>` (target <= 1.25) with all
// five channels (the default), `ratio camera-budget-color` for a camera that
// writes only "color" (CameraParams::channels), and the hit fractions of both
// engines (a check that they trace the same scene).
#include <chrono>
#include <cmath>
#include <iostream>

#include "bench/drive.hpp"
#include "bench/embree_peer.hpp"
#include "bench/report.hpp"
#include "bench/rigs.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/lens.h"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/lens.hpp"

namespace sensorcl::bench {
namespace {

using Clock = std::chrono::steady_clock;

#ifdef SENSORCL_HAVE_EMBREE
struct EmbreeFrame {
  double seconds = 0;
  size_t primary = 0, shadow = 0, hits = 0;
};

// The camera's primary rays in 4x4 tiles (row-major tiles, row-major inside).
std::vector<Ray> primary_rays(const CameraParams& p, const Pose& pose) {
  const LensParams lens = make_lens(p.lens, p.width, p.height);
  const Eigen::Matrix3f r = pose.orientation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f o = pose.position.cast<float>();
  std::vector<Ray> rays;
  for (uint32_t ty = 0; ty < p.height; ty += 4)
    for (uint32_t tx = 0; tx < p.width; tx += 4)
      for (uint32_t y = ty; y < std::min(ty + 4, p.height); ++y)
        for (uint32_t x = tx; x < std::min(tx + 4, p.width); ++x) {
          const LensDir d = scl_lens_direction(&lens, float(x) + 0.5f, float(y) + 0.5f);
          const Eigen::Vector3f w = r * Eigen::Vector3f(d.x, d.y, d.z);
          rays.push_back(Ray{{o.x(), o.y(), o.z()}, 0.0f, {w.x(), w.y(), w.z()}, float(p.max_range)});
        }
  return rays;
}

// One frame's traversal in Embree: primary packets, then shadow packets.
EmbreeFrame embree_frame(const EmbreeScene& es, const std::vector<Ray>& rays, const Eigen::Vector3f& to_sun,
                         float shadow_eps) {
  std::vector<Ray> shadows(rays.size());
  std::vector<char> lit(rays.size(), 0);
  const auto t0 = Clock::now();
  for_each_packet16(es, rays, [&](size_t i, const RTCRayHit16& rh, int l) {
    if (rh.hit.geomID[l] == RTC_INVALID_GEOMETRY_ID) return;
    const Ray& r = rays[i];
    const Eigen::Vector3f dir(r.dir[0], r.dir[1], r.dir[2]);
    Eigen::Vector3f n(rh.hit.Ng_x[l], rh.hit.Ng_y[l], rh.hit.Ng_z[l]);
    n.normalize();
    if (n.dot(dir) > 0) n = -n;
    if (!(n.dot(to_sun) > 0)) {
      lit[i] = 2;  // a hit that faces away: no shadow ray
      return;
    }
    const float t = rh.ray.tfar[l];
    const Eigen::Vector3f o = Eigen::Vector3f(r.org[0], r.org[1], r.org[2]) + dir * t + n * (shadow_eps * (1 + t));
    shadows[i] = Ray{{o.x(), o.y(), o.z()}, 0.0f, {to_sun.x(), to_sun.y(), to_sun.z()}, 1e30f};
    lit[i] = 1;
  });
  parallel_chunks(rays.size(), 1024, [&](size_t b, size_t e) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (size_t p = b; p < e; p += 16) {
      alignas(64) RTCRay16 ray;
      alignas(64) int valid[16];
      bool any = false;
      for (int l = 0; l < 16; ++l) {
        const size_t i = std::min(p + l, e - 1);
        valid[l] = p + l < e && lit[i] == 1 ? -1 : 0;
        any |= valid[l] != 0;
        put_lane(ray, l, shadows[i]);
      }
      if (any) rtcOccluded16(valid, es.top, &ctx, &ray);
    }
  });
  EmbreeFrame f;
  f.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  f.primary = rays.size();
  for (char c : lit) f.shadow += c == 1, f.hits += c != 0;
  return f;
}
#endif

// SensorCL's camera kernel seconds per frame over `frames` frames, and the
// fraction of pixels of the last frame that hit something (NaN without depth).
std::pair<double, double> sensorcl_frames(const Scene& scene, DeviceSet& devices, const CameraParams& p,
                                          const Pose& pose, int frames) {
  World world;
  const BodyId body = world.add_kinematic(pose, ConstantVelocity{});
  auto camera = std::make_shared<Camera>("camera", Mount{body, Pose{}}, SensorTiming{.rate = 30}, p);
  camera->output().set_history(1);
  SensorManager manager(scene, world, devices, {.seed = 1});
  manager.add_sensor(camera);
  manager.update();  // frame 0: kernel builds, uploads, the lens table
  manager.flush();
  const auto before = kernel_stats(devices);
  for (int i = 0; i < frames; ++i) {
    world.step(1.0 / 30);
    manager.update();
  }
  manager.flush();
  const auto after = kernel_stats(devices);
  const auto seconds = [](const std::map<std::string, KernelStat>& s) {
    auto it = s.find("camera");
    return it == s.end() ? 0.0 : it->second.seconds;
  };
  double hit = NAN;
  if (auto f = camera->output().newest(); f && f->find("depth")) {
    const auto depth = f->channel("depth").floats();
    hit = 0;
    for (float d : depth) hit += std::isfinite(d) ? 1 : 0;
    hit /= double(depth.size());
  }
  return {(seconds(after) - seconds(before)) / frames, hit};
}

}  // namespace

int run_camera_budget(const StudyOptions& opt) {
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  DeviceSet devices = open_one_device(opt);
  const Pose pose = reference_start(info, 0.1);
  const int rounds = opt.quick ? 1 : 3, frames = opt.quick ? 3 : 15;
  // The reference rig's size last: its ratio is the one printed.
  const std::vector<std::pair<uint32_t, uint32_t>> sizes =
      opt.quick ? std::vector<std::pair<uint32_t, uint32_t>>{{160, 90}, {320, 180}}
                : std::vector<std::pair<uint32_t, uint32_t>>{{640, 360}, {1280, 720}};
  StudyReport report("camera-budget", {"engine", "width", "height", "ms_per_frame", "primary_rays", "shadow_rays",
                                       "hit_fraction"});
  std::string findings;
#ifdef SENSORCL_HAVE_EMBREE
  const EmbreeScene flat(scene, true);
  findings = "Best frame of each engine over " + std::to_string(rounds) + " interleaved rounds of " +
             std::to_string(frames) + " frames:\n\n";
  Progress progress("camera-budget", size_t(rounds) * sizes.size() * 3);
  for (auto [w, h] : sizes) {
    const CameraParams params = sunlit_camera(w, h);
    CameraParams color_only = params;
    color_only.channels = kCameraColor;
    const std::vector<Ray> rays = primary_rays(params, pose);
    const Eigen::Vector3f to_sun = -params.lights.at(0).vector.normalized().cast<float>();
    double ours = INFINITY, ours_hit = 0, ours_color = INFINITY;
    EmbreeFrame best;
    best.seconds = INFINITY;
    for (int round = 0; round < rounds; ++round) {
      progress.step("sensorcl " + std::to_string(w) + "x" + std::to_string(h));
      const auto [s, hit] = sensorcl_frames(scene, devices, params, pose, frames);
      if (s < ours) ours = s, ours_hit = hit;
      progress.step("sensorcl colour only " + std::to_string(w) + "x" + std::to_string(h));
      ours_color = std::min(ours_color, sensorcl_frames(scene, devices, color_only, pose, frames).first);
      progress.step("embree " + std::to_string(w) + "x" + std::to_string(h));
      for (int i = 0; i < frames; ++i) {
        const EmbreeFrame f = embree_frame(flat, rays, to_sun, float(params.shadow_eps));
        if (f.seconds < best.seconds) best = f;
      }
    }
    const double embree_hit = double(best.hits) / double(best.primary);
    report.add({"sensorcl", cell(uint64_t(w)), cell(uint64_t(h)), cell(ours * 1e3), cell(uint64_t(rays.size())), "",
                cell(ours_hit)},
               Measurement{0, ours, double(rays.size() + best.shadow), 1});
    report.add({"sensorcl-color", cell(uint64_t(w)), cell(uint64_t(h)), cell(ours_color * 1e3),
                cell(uint64_t(rays.size())), "", ""},
               Measurement{0, ours_color, double(rays.size() + best.shadow), 1});
    report.add({"embree16", cell(uint64_t(w)), cell(uint64_t(h)), cell(best.seconds * 1e3),
                cell(uint64_t(best.primary)), cell(uint64_t(best.shadow)), cell(embree_hit)},
               Measurement{0, best.seconds, double(best.primary + best.shadow), 1});
    std::cout << "camera-budget " << w << "x" << h << ": sensorcl " << fixed(ours * 1e3, 2) << " ms per frame (hits "
              << fixed(ours_hit, 4) << "), embree16 " << fixed(best.seconds * 1e3, 2) << " ms for " << best.primary
              << " primary and " << best.shadow << " shadow rays (hits " << fixed(embree_hit, 4) << ")\n";
    const std::string suffix = w == sizes.back().first ? std::string() : "-" + std::to_string(w);
    for (const auto& [what, seconds] : {std::pair{std::string(), ours}, std::pair{std::string("-color"), ours_color}}) {
      const std::string line = std::string("ratio camera-budget").append(what).append(suffix).append(" ") +
                               fixed(seconds / best.seconds, 3);
      std::cout << line << "\n";
      findings += "    " + line + "\n";
    }
  }
#else
  for (auto [w, h] : sizes) {
    const auto [ours, hit] = sensorcl_frames(scene, devices, sunlit_camera(w, h), pose, frames);
    report.add({"sensorcl", cell(uint64_t(w)), cell(uint64_t(h)), cell(ours * 1e3), cell(uint64_t(w) * h), "",
                cell(hit)},
               Measurement{0, ours, double(uint64_t(w) * h), 1});
    std::cout << "camera-budget " << w << "x" << h << ": sensorcl " << fixed(ours * 1e3, 2)
              << " ms per frame; built without Embree: no ratio\n";
  }
  findings = "Built without Embree (libembree-dev): only SensorCL's frame time, no ratio.\n";
#endif
  const std::string intro =
      "The reference rig's shaded camera (FOV lens 80.7 deg, a sun with shadow rays) standing 2 m above the "
      "reference scene, against Embree 3's 16-wide packets tracing the same primary rays and the shadow rays of the "
      "hits that face the sun, on every hardware thread, the scene flattened. SensorCL's time is the camera "
      "kernel's (rays, shading, outputs): `sensorcl` writes all five channels (the default), `sensorcl-color` "
      "only \"color\" (CameraParams::channels); Embree's is traversal only." +
      std::string(opt.quick ? " Quick run." : "");
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "width", .y = "ms_per_frame", .series = "engine",
                                .title = "camera-budget: camera frame against Embree's packets, same rays",
                                .x_label = "image width (px; height 9/16 of it)", .y_label = "ms per frame"});
  report.write_markdown(opt.out, intro, findings);
  return 0;
}

}  // namespace sensorcl::bench
