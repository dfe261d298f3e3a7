// Study `lidar`: rendering cost of the spinning lidar (sensors/lidar.cpp) on
// the reference scene, 2 m above the ground at the centre. HDL-32E-like
// elevations -30.67..+10.67 deg but 48 uniform channels, 360 deg, 3 mrad
// divergence, strongest return, no noise.
//  - rays/s of a 3800x48 lidar at 1, 9 and 25 samples per beam (r = 1, 2, 3);
//  - the report's comparison (Figure 4.6): 3800x48 beams x 9 samples against
//    11400x144 beams x 1 sample, the same total rays;
//  - the cost of the reduction ("lidar reduce") against the sample tracing
//    ("lidar samples"), per-kernel device time from Device::stats().
// What is timed: Lidar::generate (both kernels and the frame's output
// buffers) followed by a queue finish, called directly with the
// RenderContext the manager would pass. Read-back and host-side frame
// delivery are the manager's, not the frame's rendering, and are left out.
// Configurations are interleaved round by round; the best round of each is
// kept.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "bench/study.hpp"
#include "engine/device_scene.hpp"
#include "engine/device_set.hpp"
#include "engine/kernel_sources.hpp"
#include "engine/raycaster.hpp"
#include "kernels/lidar_types.h"
#include "scene/procedural.hpp"
#include "sensors/lidar.hpp"

namespace sensorcl::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr double kDeg = M_PI / 180.0;
constexpr const char* kSamplesKernel = "lidar samples";
constexpr const char* kReduceKernel = "lidar reduce";

struct Config {
  std::string name;
  uint32_t columns, channels, radius;
};

struct Result {
  Config config;
  std::shared_ptr<Lidar> lidar;
  uint64_t rays = 0;  // per frame
  int frames = 0;     // per round
  double wall = 1e30, samples_s = 0, reduce_s = 0;  // best round
  double min_samples_s = 1e30, min_reduce_s = 1e30;  // per frame, best over rounds
  double rays_per_s() const { return double(rays) * frames / wall; }
  double reduce_share() const { return reduce_s / (samples_s + reduce_s); }
};

LidarParams lidar_params(const Config& c) {
  LidarParams p;
  p.columns = c.columns;
  p.channels = c.channels;
  p.hfov = 2 * M_PI;
  p.vfov_min = -30.67 * kDeg;
  p.vfov_max = 10.67 * kDeg;
  p.elevations.clear();
  p.min_range = 1.0;
  p.max_range = 100.0;
  p.sample_radius = c.radius;
  p.h_divergence = p.v_divergence = 3e-3;
  p.return_mode = ReturnMode::Strongest;
  p.noise = {};
  return p;
}

KernelStat stat_of(const std::map<std::string, KernelStat>& s, const char* name) {
  auto it = s.find(name);
  return it == s.end() ? KernelStat{} : it->second;
}

std::string fmt(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}


// ---- Diagnostics: where a frame's time goes. The shipped kernels are
// rebuilt from their embedded source with one textual change each (nothing
// under kernels/ is modified) and run on the same inputs as the lidar: the
// study's own copy of Lidar::generate's launch, same params, same shapes.

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("lidar study: kernel text changed, '" + from + "' not found");
  return text.replace(at, from.size(), to);
}

// Best device time (s) of `reps` launches.
template <class Fn>
double best_device_s(int reps, Fn launch) {
  double best = 1e30;
  for (int i = 0; i < reps; ++i) {
    cl::Event e = launch();
    e.wait();
    best = std::min(best, double(e.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                                 e.getProfilingInfo<CL_PROFILING_COMMAND_START>()) * 1e-9);
  }
  return best;
}

struct Diagnosis {
  std::string config;
  size_t rays = 0, beams = 0;
  double samples = 0, samples_no_trace = 0, samples_native_trig = 0, raycaster = 0;  // s
  double reduce = 0, reduce_sized = 0, reduce_no_rng = 0, reduce_auto = 0;
};

Diagnosis diagnose(Device& dev, const DeviceScene& ds, const Config& c, const Pose& pose, int reps) {
  const LidarParams lp = lidar_params(c);
  const Lidar lidar("diag", Mount{}, SensorTiming{}, lp);
  const auto elev_d = lidar.channel_elevations();
  std::vector<float> elev(elev_d.begin(), elev_d.end());
  // The beam's sample grid, as Lidar::build_sample_table (rectangular, uniform).
  const int n = 2 * int(c.radius) - 1;
  std::vector<LidarSample> table;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = (i + 0.5) / n * 2.0 - 1.0, v = (j + 0.5) / n * 2.0 - 1.0;
      table.push_back({float(0.5 * u * lp.h_divergence), float(0.5 * v * lp.v_divergence), float(1.0 / (n * n)), 0});
    }
  const uint32_t S = uint32_t(table.size());
  const size_t beams = size_t(c.columns) * c.channels, samples = beams * S;
  LidarDeviceParams d{};
  for (int k = 0; k < 3; ++k) d.position_start[k] = d.position_end[k] = float(pose.position[k]);
  d.rotation_start[3] = d.rotation_end[3] = 1.0f;
  d.columns = c.columns, d.channels = c.channels, d.samples = S, d.return_mode = SCL_RETURN_STRONGEST;
  d.hfov = float(lp.hfov), d.min_range = float(lp.min_range), d.max_range = float(lp.max_range);
  d.range_resolution = float(lp.range_resolution);

  auto& ctx = dev.context();
  cl::Buffer elev_b(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, elev.size() * sizeof(float), elev.data());
  cl::Buffer table_b(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, table.size() * sizeof(LidarSample), table.data());
  cl::Buffer range_b(ctx, CL_MEM_READ_WRITE, samples * sizeof(float)), power_b(ctx, CL_MEM_READ_WRITE, samples * sizeof(float));
  cl::Buffer out_r(ctx, CL_MEM_READ_WRITE, beams * sizeof(float)), out_i(ctx, CL_MEM_READ_WRITE, beams * sizeof(float));
  cl::Buffer out_p(ctx, CL_MEM_READ_WRITE, beams * SCL_LIDAR_POINT_FLOATS * sizeof(float));

  const int pw = dev.packet_width();
  const std::string packet = "-DSCL_PACKET=" + std::to_string(pw);
  const std::string beams_src = kernel_source("lidar_beams.cl"), reduce_src = kernel_source("lidar_reduce.cl");
  auto samples_kernel = [&](const std::string& src) {
    cl::Kernel k = dev.kernel_from_source("lidar_beams_diag.cl", src, "lidar_samples", packet);
    k.setArg(0, sizeof(d), &d);
    k.setArg(1, elev_b);
    k.setArg(2, table_b);
    k.setArg(3, range_b);
    k.setArg(4, power_b);
    ds.set_args(k, 5);
    return k;
  };
  auto reduce_kernel = [&](const std::string& src) {
    cl::Kernel k = dev.kernel_from_source("lidar_reduce_diag.cl", src, "lidar_reduce");
    k.setArg(0, sizeof(d), &d);
    k.setArg(1, elev_b);
    k.setArg(2, range_b);
    k.setArg(3, power_b);
    k.setArg(4, out_r);
    k.setArg(5, out_i);
    k.setArg(6, out_p);
    return k;
  };
  const cl::NDRange sg = packet_global_range((samples + pw - 1) / pw, pw), sl = packet_local_range(pw);
  auto run = [&](const cl::Kernel& k, cl::NDRange g, cl::NDRange l) {
    return best_device_s(reps, [&] { return dev.launch("lidar diagnostics", k, g, l); });
  };

  Diagnosis r;
  r.config = c.name, r.rays = samples, r.beams = beams;
  cl::Kernel no_trace = samples_kernel(replaced(beams_src, "scl_trace(&scene, &ray, &h, 0);", ""));
  r.samples_no_trace = run(no_trace, sg, sl);
  cl::Kernel native = samples_kernel(replaced(beams_src, "const float d[3] = {cos(el) * cos(az), cos(el) * sin(az), sin(el)};",
                                             "const float d[3] = {native_cos(el) * native_cos(az), native_cos(el) * native_sin(az), native_sin(el)};"));
  r.samples_native_trig = run(native, sg, sl);
  cl::Kernel shipped = samples_kernel(beams_src);  // last: leaves the real samples for the reduce
  r.samples = run(shipped, sg, sl);

  // The bare ray caster on the same rays in the same order (host-built, as the kernel builds them).
  {
    std::vector<Ray> rays(samples);
    for (size_t i = 0; i < samples; ++i) {
      const size_t b = i / S, s = i % S, col = b % c.columns, ch = b / c.columns;
      const float az = float(-0.5 * lp.hfov + lp.hfov * (col + 0.5) / c.columns) + table[s].d_azimuth;
      const float el = elev[ch] + table[s].d_elevation;
      rays[i] = Ray{{d.position_start[0], d.position_start[1], d.position_start[2]}, 0.0f,
                    {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)}, d.max_range};
    }
    RayCaster caster(dev);
    cl::Buffer rb(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, samples * sizeof(Ray), rays.data());
    cl::Buffer hb(ctx, CL_MEM_WRITE_ONLY, samples * sizeof(Hit));
    caster.cast(ds, rb, uint32_t(samples), hb).wait();
    r.raycaster = best_device_s(reps, [&] { return caster.cast(ds, rb, uint32_t(samples), hb); });
  }

  const cl::NDRange rg = packet_global_range(beams, 1), rl = packet_local_range(1);
  r.reduce = run(reduce_kernel(reduce_src), rg, rl);
  const std::string sized = replaced(reduce_src, "#define SCL_LIDAR_MAX_SAMPLES 121",
                                     "#define SCL_LIDAR_MAX_SAMPLES " + std::to_string(S));
  r.reduce_sized = run(reduce_kernel(sized), rg, rl);
  r.reduce_no_rng = run(reduce_kernel(replaced(reduce_src, "scl_gaussian4(scl_philox4x32_10(scl_philox_counter(frame, beam, k), key), z);",
                                                "z[0] = z[1] = z[2] = z[3] = 0.0f;")),
                        rg, rl);
  r.reduce_auto = run(reduce_kernel(reduce_src), cl::NDRange(beams), cl::NullRange);
  return r;
}

}  // namespace

int run_lidar(const StudyOptions& opt) {
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  Pose pose;
  pose.position = Eigen::Vector3d(0.0, 0.0, double(info.ground_height(0.0f, 0.0f)) + 2.0);

  DeviceSelector sel;
  sel.kind = parse_device_kind(opt.device_kind);
  sel.max_devices = 1;
  DeviceSet devices = DeviceSet::open(sel);
  Device& dev = devices[0];
  DeviceScene ds(dev);
  ds.sync(scene);

  // --quick: a third of the columns (same ratio of rays between configurations).
  const uint32_t cols = opt.quick ? 1266 : 3800, wide = 3 * cols;
  const int rounds = opt.quick ? 2 : 5, frames = opt.quick ? 1 : 3;
  std::vector<Result> results;
  for (const Config& c : {Config{"samples1", cols, 48, 1}, Config{"samples9", cols, 48, 2},
                          Config{"samples25", cols, 48, 3}, Config{"beams9", wide, 144, 1}}) {
    Result r;
    r.config = c;
    r.lidar = std::make_shared<Lidar>(c.name, Mount{0, Pose{}}, SensorTiming{.rate = 5.0, .window = 0.0}, lidar_params(c));
    r.lidar->validate();
    r.rays = r.lidar->rays_per_frame();
    r.frames = frames;
    results.push_back(std::move(r));
  }

  uint64_t frame = 0;
  auto render = [&](Result& r) {
    RenderContext ctx;
    ctx.device = &dev;
    ctx.sensor = 0;
    ctx.frame = frame;
    ctx.seed = opt.seed;
    ctx.start = ctx.end = double(frame) / 5.0;  // 5 Hz, window 0
    ++frame;
    ctx.scene = &ds;
    ctx.pose_start = ctx.pose_end = pose;
    DeviceFrame out;
    r.lidar->generate(out, ctx);
    dev.queue().finish();
  };

  for (auto& r : results) render(r);  // warm-up: kernel builds, sample buffers
  for (int round = 0; round < rounds; ++round)
    for (auto& r : results) {
      const auto before = dev.stats();
      const auto t0 = Clock::now();
      for (int f = 0; f < r.frames; ++f) render(r);
      const double wall = seconds_since(t0);
      const auto after = dev.stats();
      const double s = stat_of(after, kSamplesKernel).seconds - stat_of(before, kSamplesKernel).seconds;
      const double d = stat_of(after, kReduceKernel).seconds - stat_of(before, kReduceKernel).seconds;
      r.min_samples_s = std::min(r.min_samples_s, s / r.frames);
      r.min_reduce_s = std::min(r.min_reduce_s, d / r.frames);
      if (wall < r.wall) r.wall = wall, r.samples_s = s, r.reduce_s = d;
    }

  const Result& s9 = results[1];
  const Result& b9 = results[3];
  const double ratio = s9.wall / s9.frames / (b9.wall / b9.frames);
  const double trace_ratio = s9.min_samples_s / b9.min_samples_s;
  const double reduce_ratio = s9.min_reduce_s / b9.min_reduce_s;

  std::ofstream csv(opt.out / "lidar.csv");
  csv << "config,columns,channels,samples_per_beam,rays_per_frame,frames,wall_s,rays_per_s,samples_kernel_s,"
         "reduce_kernel_s\n";
  for (const auto& r : results)
    csv << r.config.name << ',' << r.config.columns << ',' << r.config.channels << ',' << r.lidar->samples_per_beam()
        << ',' << r.rays << ',' << r.frames << ',' << r.wall << ',' << r.rays_per_s() << ',' << r.samples_s << ','
        << r.reduce_s << '\n';

  std::ofstream md(opt.out / "lidar.md");
  md << "# lidar\n\nReference scene (" << info.terrain_triangles + info.tree_triangles << " triangles, "
     << info.instance_count << " instances), lidar 2 m above the ground at the centre; device: " << dev.info().name
     << "; packet width " << dev.packet_width() << (opt.quick ? "; quick run" : "") << ".\n\n"
     << "Timed: `Lidar::generate` (both kernels, output buffers) + queue finish, " << frames << " frame(s) per round, "
     << rounds << " rounds interleaved, best round each; window 0, 5 Hz frame times."
     << "\n\n| config | beams | samples/beam | rays/frame | ms/frame | Mrays/s | samples kernel ms | reduce kernel ms "
        "| reduce share |\n|---|---|---|---|---|---|---|---|---|\n";
  std::cout << std::fixed << std::setprecision(2);
  for (const auto& r : results) {
    const double ms = r.wall / r.frames * 1e3;
    std::cout << "lidar " << r.config.name << ' ' << r.config.columns << 'x' << r.config.channels << " x "
              << r.lidar->samples_per_beam() << ": " << ms << " ms/frame, " << r.rays_per_s() * 1e-6
              << " Mrays/s, samples kernel " << r.samples_s / r.frames * 1e3 << " ms, reduce kernel "
              << r.reduce_s / r.frames * 1e3 << " ms (share " << fmt(100 * r.reduce_share(), 1) << " %)\n";
    md << "| " << r.config.name << " | " << r.config.columns << "×" << r.config.channels << " | "
       << r.lidar->samples_per_beam() << " | " << r.rays << " | " << fmt(ms, 2) << " | "
       << fmt(r.rays_per_s() * 1e-6, 2) << " | " << fmt(r.samples_s / r.frames * 1e3, 2) << " | "
       << fmt(r.reduce_s / r.frames * 1e3, 2) << " | " << fmt(100 * r.reduce_share(), 1) << " % |\n";
  }
  const std::string ratio_line = "ratio lidar-samples9-vs-beams9 " + fmt(ratio, 3);
  std::cout << ratio_line << "\n"
            << "samples9/beams9 kernel time: samples kernel " << fmt(trace_ratio, 3) << ", reduce kernel "
            << fmt(reduce_ratio, 3) << "\n";
  md << "\n    " << ratio_line << "          (target <= 1.1)\n\n"
     << "Per kernel, samples9 / beams9 (best frame each): samples kernel " << fmt(trace_ratio, 3)
     << ", reduce kernel " << fmt(reduce_ratio, 3) << ".\n";

  // Where the time goes (device time per frame, best of a few launches).
  const int diag_reps = opt.quick ? 1 : 3;
  md << "\n## Where the time goes\n\nDevice time per frame, ms (best of " << diag_reps
     << "): the shipped samples kernel, the same without `scl_trace` (per-lane setup, stores), the same with `native_cos/sin` for the "
        "sample direction, the bare `RayCaster` on the same rays in the same order; the shipped reduce kernel, the same with its private "
        "arrays sized to the beam's samples instead of 121, the shipped one without the Philox/Box-Muller noise draw (all sigmas are 0 here), "
        "and the shipped reduce with PoCL's own work-group size.\n\n"
        "| config | samples | samples, no trace | samples, native trig | RayCaster | reduce | reduce, arrays sized | "
        "reduce, no RNG | reduce, auto local |\n|---|---|---|---|---|---|---|---|---|\n";
  for (int i : {0, 1, 3}) {
    const Diagnosis g = diagnose(dev, ds, results[i].config, pose, diag_reps);
    auto ms = [](double s) { return fmt(s * 1e3, 2); };
    std::cout << "diag " << g.config << ": samples " << ms(g.samples) << " ms (no trace " << ms(g.samples_no_trace)
              << ", native trig " << ms(g.samples_native_trig) << ", RayCaster " << ms(g.raycaster) << ", " << fmt(g.rays / g.raycaster * 1e-6, 1)
              << " Mrays/s), reduce " << ms(g.reduce) << " ms (arrays sized " << ms(g.reduce_sized)
              << ", no RNG " << ms(g.reduce_no_rng) << ", auto local " << ms(g.reduce_auto) << ")\n";
    md << "| " << g.config << " | " << ms(g.samples) << " | " << ms(g.samples_no_trace) << " | " << ms(g.samples_native_trig) << " | " << ms(g.raycaster)
       << " | " << ms(g.reduce) << " | " << ms(g.reduce_sized) << " | " << ms(g.reduce_no_rng) << " | "
       << ms(g.reduce_auto) << " |\n";
  }
  return 0;
}

}  // namespace sensorcl::bench
