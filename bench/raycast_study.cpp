// Study `raycast`: SensorCL's ray caster against Embree 3 on the same rays of
// the reference scene. A 1280x720 pinhole camera (primary rays, 4x4 tiles)
// and a 3800x48 spinning lidar (HDL-32E-like elevations -30.67..+10.67 deg,
// 16 neighbouring columns per packet),
// both 2 m above the ground at the scene centre. Embree runs on all cores
// through rtcIntersect1 and through rtcIntersect16 on the same 16-ray tiles.
// Also: BVH build time of the scene and top-level rebuild for 1000 moving
// instances. Writes raycast.csv/.png/.md through StudyReport.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/opencl.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/scene/procedural.hpp"

#include "bench/embree_peer.hpp"

namespace sensorcl::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr float kPi = 3.14159265358979f;

Ray ray_from(const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  return Ray{{o.x(), o.y(), o.z()}, 0.0f, {d.x(), d.y(), d.z()}, INFINITY};
}

// Rays of tiles tw x th in row-major tile order, so 16 consecutive rays form
// one coherent tile (what a packet traces together).
template <class DirFn>
std::vector<Ray> tiled_rays(int w, int h, int tw, int th, const Eigen::Vector3f& origin, DirFn dir) {
  std::vector<Ray> rays;
  rays.reserve(size_t(w) * h);
  for (int ty = 0; ty < h; ty += th)
    for (int tx = 0; tx < w; tx += tw)
      for (int y = ty; y < std::min(ty + th, h); ++y)
        for (int x = tx; x < std::min(tx + tw, w); ++x) rays.push_back(ray_from(origin, dir(x, y)));
  return rays;
}

std::vector<Ray> camera_rays(const Eigen::Vector3f& origin, int w, int h) {
  const float hfov = 90.0f * kPi / 180.0f;
  const float fx = 0.5f * w / std::tan(0.5f * hfov);
  return tiled_rays(w, h, 4, 4, origin, [&](int x, int y) {
    // Looking along +x, image x to the right (-y world), image y down (-z).
    const float px = (x + 0.5f - 0.5f * w) / fx, py = (y + 0.5f - 0.5f * h) / fx;
    return Eigen::Vector3f(1.0f, -px, -py).normalized();
  });
}

std::vector<Ray> lidar_rays(const Eigen::Vector3f& origin, int columns, int channels) {
  const float lo = -30.67f * kPi / 180.0f, hi = 10.67f * kPi / 180.0f;
  // 16 neighbouring columns of one channel per packet: with interleaved
  // rounds this measured ahead of 8x2 (ratio 2.18 against 2.10) and 4x4 (1.81).
  return tiled_rays(columns, channels, 16, 1, origin, [&](int c, int ch) {
    const float az = 2.0f * kPi * c / columns;
    const float el = hi - (hi - lo) * ch / (channels - 1);
    return Eigen::Vector3f(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  });
}

struct Measure {
  std::string set, engine, family;  // family: sensorcl, embree, embree-instanced
  int packet_width = 1;
  size_t rays = 0;
  double seconds = 0;
  double mrays() const { return rays / seconds * 1e-6; }
};

// Fraction of rays where two engines agree on hit/miss and, for hits, on t.
double agreement(const std::vector<Hit>& ours, const std::vector<float>& theirs) {
  size_t same = 0;
  for (size_t i = 0; i < ours.size(); ++i) {
    const bool a = ours[i].triangle != SCL_NO_HIT, b = std::isfinite(theirs[i]);
    if (a == b && (!a || std::abs(ours[i].t - theirs[i]) <= 1e-4f * std::max(1.0f, theirs[i]))) ++same;
  }
  return ours.empty() ? 1.0 : double(same) / ours.size();
}

double top_level_rebuild_ms(const Scene& reference, int instances) {
  Scene scene;
  const MeshId tree = scene.add_mesh(reference.mesh(reference.instance(1).mesh), "tree");
  for (int i = 0; i < instances; ++i)
    scene.add_instance(tree, Eigen::Affine3f(Eigen::Translation3f(float(i % 40) * 5, float(i / 40) * 5, 0)));
  scene.top_level();
  const int reps = 20;
  const auto t0 = Clock::now();
  for (int r = 0; r < reps; ++r) {
    for (int i = 0; i < instances; ++i)
      scene.set_transform(i, Eigen::Affine3f(Eigen::Translation3f(float(i % 40) * 5 + 0.1f * r, float(i / 40) * 5, 0)));
    scene.top_level();
  }
  return seconds_since(t0) / reps * 1e3;
}

}  // namespace

int run_raycast(const StudyOptions& opt) {
  const auto t_build = Clock::now();
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  const double build_s = seconds_since(t_build);
  const Eigen::Vector3f origin(0.0f, 0.0f, info.ground_height(0.0f, 0.0f) + 2.0f);

  DeviceSet devices = open_one_device(opt);
  Device& dev = devices[0];
  DeviceScene ds(dev);
  ds.sync(scene);
  RayCaster caster(dev);

  const int cw = opt.quick ? 640 : 1280, chh = opt.quick ? 360 : 720;
  const int lc = opt.quick ? 1900 : 3800, lch = 48;
  const int reps = opt.quick ? 2 : 7;
  const std::pair<std::string, std::vector<Ray>> sets[] = {{"camera", camera_rays(origin, cw, chh)},
                                                           {"lidar", lidar_rays(origin, lc, lch)}};
  std::vector<Measure> results;
  std::vector<std::string> ratio_lines, notes;
#ifdef SENSORCL_HAVE_EMBREE
  const EmbreeScene flat(scene, true), instanced(scene, false);
#endif
  RayCaster packet8(dev, 8), packet1(dev, 1);
  for (const auto& set : sets) {  // no structured binding: clang before 16 cannot capture one in a lambda
    const std::string& name = set.first;
    const std::vector<Ray>& rays = set.second;
    // Every engine traces the same rays; rounds interleave the engines so
    // that a disturbance of the shared machine hits all of them alike, and
    // the best round of each is kept.
    Device& d = caster.device();
    cl::Buffer rb(d.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, rays.size() * sizeof(Ray),
                  const_cast<Ray*>(rays.data()));
    cl::Buffer hb(d.context(), CL_MEM_WRITE_ONLY, rays.size() * sizeof(Hit));
    const auto n = static_cast<uint32_t>(rays.size());
    struct Engine {
      std::string name, family;
      int packet_width;
      std::function<void()> run;
    };
    std::vector<Engine> engines = {
        {"sensorcl", "sensorcl", caster.packet_width(), [&] { caster.cast(ds, rb, n, hb).wait(); }},
        // The same kernel at narrower packets: why the CPU path traces 16 rays together.
        {"sensorcl-packet8", "sensorcl", packet8.packet_width(), [&] { packet8.cast(ds, rb, n, hb).wait(); }},
        {"sensorcl-packet1", "sensorcl", packet1.packet_width(), [&] { packet1.cast(ds, rb, n, hb).wait(); }},
    };
    std::vector<float> t1(rays.size()), t16(rays.size()), t1i(rays.size());
#ifdef SENSORCL_HAVE_EMBREE
    engines.push_back({"embree1", "embree", 1, [&] { embree_single(flat, rays, t1); }});
    engines.push_back({"embree16", "embree", 16, [&] { embree_packet16(flat, rays, t16); }});
    engines.push_back({"embree1-instanced", "embree-instanced", 1, [&] { embree_single(instanced, rays, t1i); }});
    engines.push_back({"embree16-instanced", "embree-instanced", 16, [&] { embree_packet16(instanced, rays, t16); }});
#endif
    std::vector<double> best(engines.size(), 1e30);
    for (auto& e : engines) e.run();  // warm-up
    for (int round = 0; round < reps; ++round)
      for (size_t i = 0; i < engines.size(); ++i) {
        const auto t0 = Clock::now();
        engines[i].run();
        best[i] = std::min(best[i], seconds_since(t0));
      }
    std::vector<Hit> hits(rays.size());
    caster.cast(ds, rb, n, hb).wait();
    d.queue().enqueueReadBuffer(hb, CL_TRUE, 0, hits.size() * sizeof(Hit), hits.data());
    for (size_t i = 0; i < engines.size(); ++i)
      results.push_back({name, engines[i].name, engines[i].family, engines[i].packet_width, rays.size(), best[i]});
    for (size_t i = 3; i < engines.size(); ++i)
      ratio_lines.push_back("ratio " + name + " " + engines[i].name + " " + std::to_string(best[i] / best[0]));
    size_t hit_count = 0;
    for (const Hit& h : hits) hit_count += h.triangle != SCL_NO_HIT;
    notes.push_back(name + ": " + std::to_string(rays.size()) + " rays, " +
                    std::to_string(100.0 * hit_count / rays.size()).substr(0, 5) + "% hit");
#ifdef SENSORCL_HAVE_EMBREE
    notes.push_back(name + ": agreement with Embree (hit/miss and t within 1e-4) " +
                    std::to_string(100.0 * agreement(hits, t1)) + "%, with Embree-instanced " +
                    std::to_string(100.0 * agreement(hits, t1i)) + "%");
#endif
  }
  const double tlas_ms = top_level_rebuild_ms(scene, 1000);

  // Not a simulation: sim_seconds stays empty; wall_seconds is the best
  // round's one pass over the ray set. Embree runs on the CPU's cores, not on
  // an OpenCL device: its rows count that CPU as the one device.
  StudyReport report("raycast", {"ray_set", "engine", "series", "packet_width", "rays", "mrays_per_s", "runs_on"});
  std::cout << std::fixed << std::setprecision(2);
  for (const auto& m : results) {
    const bool ours = m.family == "sensorcl";
    report.add({m.set, m.engine, m.set + "-" + m.family, cell(uint64_t(m.packet_width)), cell(uint64_t(m.rays)),
                cell(m.mrays()), ours ? "opencl-device" : "embree-all-cores"},
               Measurement{.sim_seconds = 0, .wall_seconds = m.seconds, .rays = double(m.rays), .devices = 1});
    std::cout << m.set << ' ' << m.engine << ' ' << m.mrays() << " Mrays/s\n";
  }
  std::ostringstream intro, findings;
  intro << "Reference scene: " << info.terrain_triangles + info.tree_triangles << " triangles, "
        << info.instance_count << " instances; device: " << dev.info().name << "; packet width "
        << caster.packet_width() << (opt.quick ? "; quick run" : "") << ". Camera " << cw << "x" << chh
        << " (4x4 tiles), lidar " << lc << "x" << lch << " (16 columns per packet); best of " << reps
        << " interleaved rounds. Not a simulation: `sim_seconds` is empty, `wall_seconds` is one pass over the "
           "ray set. Embree rows (`runs_on` embree-all-cores) use every core; their `devices` cell counts that "
           "CPU as one.";
  for (const auto& l : ratio_lines) {
    std::cout << l << "\n";
    findings << "    " << l << "\n";
  }
  std::cout << "scene build (meshes + BVHs) " << build_s * 1e3 << " ms\n"
            << "top-level rebuild, 1000 moving instances " << tlas_ms << " ms\n";
  findings << std::fixed << std::setprecision(2) << "\nScene build (meshes + BVHs): " << build_s * 1e3
           << " ms. Top-level rebuild for 1000 moving instances: " << tlas_ms << " ms.\n";
  for (const auto& n : notes) {
    std::cout << n << "\n";
    findings << "\n- " << n;
  }
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "packet_width", .y = "mrays_per_s", .series = "series", .log_x = true,
                                .title = "raycast: Mrays/s against rays traced together (packet width)",
                                .x_label = "packet width (rays traced together)", .y_label = "Mrays/s"});
  report.write_markdown(opt.out, intro.str(), findings.str());
  return 0;
}

}  // namespace sensorcl::bench
