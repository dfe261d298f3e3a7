// The camera studies of report §3.3 (Figures 3.7-3.10): one shaded Camera
// (sensors/camera.hpp) at 30 Hz, 16:9, pinhole with a 90 deg horizontal FOV,
// one directional light with shadow rays (so 2 rays per sample), ambient
// and sky, rendered through the SensorManager by the timed drive of
// bench/drive.hpp (dynamics at 100 Hz, a warm-up of frame 0, then
// --sim-seconds of stepping, updates and the final flush).
//
//   camera-noise       (Fig. 3.7) image sizes 160x90 .. 5120x2880 on the
//                      ColorChecker scene (scene/procedural.hpp), each with
//                      and without PixelDependentNoise(0.0325, 0.00627)
//                      (report eq. 3.5); the camera stands still 1.5 m in
//                      front of the chart.
//   camera-size        (Fig. 3.8) the same sizes on the reference scene, the
//                      camera on the vehicle driving through it, each with
//                      and without the same noise filter (Fig. 3.7's
//                      question on the heavy scene).
//   camera-supersample (Fig. 3.9) 640x360, supersampling s = 1 .. 8 (s^2
//                      samples per pixel), reference scene, on the vehicle.
//   camera-count       (Fig. 3.10) 1, 2, 4 .. 256 cameras of 1280x720 on the
//                      vehicle (yawed 360/N deg apart), reference scene.
//
// The sizes go up to 5120x2880 because the report matched the supersampling
// study's total samples (640x360 at s = 8) with the image-size study.
// --max-pixels caps the image (for camera-supersample the sample image,
// s w x s h), --max-count the camera count, --sim-seconds the simulated
// time; --quick runs 160x90 and 320x180, s = 1 and 2, and 1, 2, 4 cameras of
// 320x180 (the CSV's width/height say so), 0.2 simulated seconds.
//
// Besides wall time, every row carries the device time of the named
// launches of its timed segment (Device::stats(): "camera", "pixel-dependent
// noise", "box downsample"), so a share is visible without the noise of a
// shared machine; cores_busy (process CPU seconds / wall seconds) says how
// many of the cores the run really had. Configurations whose ratio matters
// (noise on/off) are interleaved round by round, alternating their order;
// each row is the best (least wall time) of its rounds.
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/drive.hpp"
#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/opencl.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"

namespace sensorcl::bench {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRate = 30.0;           // Hz, every camera
constexpr double kWarmup = 0.02;         // simulated s before timing: frame 0 (builds, uploads)
constexpr double kSigma1 = 0.0325, kSigma2 = 0.00627;  // report eq. 3.5
constexpr const char* kCameraKernel = "camera";
constexpr const char* kNoiseKernel = "pixel-dependent noise";
constexpr const char* kDownsampleKernel = "box downsample";

struct Size {
  uint32_t w, h;
  uint64_t pixels() const { return uint64_t(w) * h; }
  std::string label() const { return std::to_string(w) + "x" + std::to_string(h); }
};

// 16:9 from 160x90 up to the supersampling study's 5120x2880 samples.
const std::vector<Size>& all_sizes() {
  static const std::vector<Size> sizes{{160, 90},    {320, 180},   {640, 360},   {1280, 720},
                                       {1920, 1080}, {2560, 1440}, {3840, 2160}, {5120, 2880}};
  return sizes;
}

std::vector<Size> study_sizes(const StudyOptions& opt, const char* study) {
  std::vector<Size> out;
  for (const Size& s : all_sizes()) {
    if (opt.quick && s.w > 320) break;
    if (opt.pixels_allowed(s.pixels())) out.push_back(s);
  }
  if (out.empty()) throw Error("no image size within --max-pixels (the smallest is 160x90 = 14400)", study);
  return out;
}

std::string fmt(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

// The shaded camera of every study: a sun from behind, left and above, a
// bluish ambient, the default sky.
CameraParams shaded(Size size, uint32_t supersample = 1) {
  CameraParams p;
  p.width = size.w;
  p.height = size.h;
  p.supersample = supersample;
  p.lens.model = LensModel::Pinhole;
  p.lens.hfov = kPi / 2;
  p.lights.push_back(Light::directional({0.5, -0.4, -1.0}, {2.5, 2.45, 2.3}));
  p.ambient = {0.2, 0.22, 0.26};
  return p;
}

Pose yawed(double yaw, double pitch_down) {
  Pose p;
  p.orientation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(pitch_down, Eigen::Vector3d::UnitY());
  return p;
}

// Peak resident memory: reset before a configuration (Linux clear_refs "5"),
// read after (VmHWM). Bytes; 0 where /proc is not there.
void reset_peak_rss() {
  std::ofstream("/proc/self/clear_refs") << "5";
}
uint64_t peak_rss_bytes() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmHWM:", 0) == 0) return uint64_t(std::stoull(line.substr(6))) * 1024;
  return 0;
}

// CPU seconds of every thread of this process so far (user + system).
double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  const auto s = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
  return s(u.ru_utime) + s(u.ru_stime);
}

double kernel_seconds(const std::map<std::string, KernelStat>& s, const char* name) {
  const auto it = s.find(name);
  return it == s.end() ? 0.0 : it->second.seconds;
}

// One timed drive: the DriveResult and the device time of each named launch
// during its timed segment (stats are taken at the first timed step, when
// the warm-up has been flushed and nothing is in flight, and after run()).
struct Timed {
  DriveResult drive;
  std::map<std::string, double> kernels;
  double kernel(const char* name) const {
    const auto it = kernels.find(name);
    return it == kernels.end() ? 0.0 : it->second;
  }
  double all_kernels() const {
    double t = 0;
    for (const auto& [name, s] : kernels) t += s;
    return t;
  }
  uint64_t peak_rss = 0;
  double cpu_seconds = 0;  // of this process during the timed segment
  // CPU seconds per wall second: how many cores the process really had (the
  // machine is shared; wall times move with it, CPU time much less).
  double cores_busy() const {
    return drive.measurement.wall_seconds > 0 ? cpu_seconds / drive.measurement.wall_seconds : 0.0;
  }
};

Timed timed_run(Drive& drive, Device& dev, const DriveSpec& spec) {
  std::map<std::string, KernelStat> before;
  bool taken = false;
  double cpu0 = 0;
  drive.on_step([&](double t) {
    if (!taken && t > spec.warmup_seconds + 0.5 * spec.dt) {
      before = dev.stats();
      cpu0 = process_cpu_seconds();
      taken = true;
    }
  });
  Timed out;
  reset_peak_rss();
  out.drive = drive.run();
  out.cpu_seconds = process_cpu_seconds() - cpu0;
  out.peak_rss = peak_rss_bytes();
  const auto after = dev.stats();
  for (const auto& [name, s] : after) out.kernels[name] = s.seconds - kernel_seconds(before, name.c_str());
  return out;
}

DriveSpec drive_spec(const StudyOptions& opt, double speed, const Pose& start) {
  DriveSpec spec;
  spec.sim_seconds = opt.sim(10.0, 0.2);
  spec.warmup_seconds = kWarmup;
  spec.speed = speed;
  spec.start = start;
  spec.seed = opt.seed;
  return spec;
}

// The reference scene, and the drive of the studies through it.
struct Reference {
  Scene scene;
  ReferenceSceneInfo info;
  explicit Reference(uint64_t seed) { info = build_reference_scene(scene, seed); }
  size_t triangles() const { return info.terrain_triangles + info.tree_triangles; }
  // The studies' drive here: 10 m/s from a start that keeps it on the terrain.
  DriveSpec drive(const StudyOptions& opt) const {
    DriveSpec spec = drive_spec(opt, 10.0, Pose{});
    spec.start = reference_start(info, spec.warmup_seconds + spec.sim_seconds);
    return spec;
  }
};

// Log-log slope of y against x between two rows (1 = linear).
double slope(double x0, double y0, double x1, double y1) { return std::log(y1 / y0) / std::log(x1 / x0); }

void print_ratio(std::string& md, const std::string& line, const std::string& note) {
  std::cout << line << "\n";
  md += "    " + line + (note.empty() ? "" : "    (" + note + ")") + "\n";
}

std::string setup_line(const StudyOptions& opt, Device& dev, double sim) {
  return "Device: " + dev.info().name + ", packet width " + std::to_string(dev.packet_width()) + "; " +
         fmt(sim, 3) + " simulated s per configuration after a warm-up frame" +
         (opt.quick ? "; **quick run**" : "") + (opt.sim_seconds > 0 ? " (--sim-seconds)" : "") + ".";
}

// Renders one frame of `camera` (on a fresh drive of `scene`) and writes its
// colour, sRGB-encoded, to `path`: what the study's camera sees.
void save_view(const Scene& scene, DeviceSet& devices, DriveSpec spec, const Pose& mount, const CameraParams& params,
               bool noise, const std::filesystem::path& path) {
  spec.sim_seconds = 1.0 / kRate;
  Drive drive(scene, devices, spec);
  auto cam = std::make_shared<Camera>("view", Mount{drive.vehicle(), mount}, SensorTiming{.rate = kRate}, params);
  if (noise) cam->add_filter(std::make_shared<PixelDependentNoise>(kSigma1, kSigma2));
  drive.add(cam);
  drive.run();
  const auto frame = cam->output().newest();
  const Channel* c = frame ? frame->find("color") : nullptr;
  if (!c) throw Error("no frame to save", path.string());
  const std::span<const float> color = c->floats();
  std::vector<uint8_t> rgb(color.size());
  for (size_t i = 0; i < rgb.size(); ++i) {
    const double v = std::clamp(double(color[i]), 0.0, 1.0);
    const double e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
    rgb[i] = uint8_t(std::lround(255 * e));
  }
  write_png(path, rgb, c->width, c->height, 3);
}

}  // namespace

// ---- camera-noise (Figure 3.7) ------------------------------------------------

// Each size with and without PixelDependentNoise(kSigma1, kSigma2), noise
// on/off interleaved with alternating order, `rounds` rounds; the camera at
// `mount` on the drive's vehicle. best[i][noise]: the least-wall round.
std::vector<std::array<Timed, 2>> noise_pairs(const char* study, const Scene& scene, DeviceSet& devices,
                                             const DriveSpec& spec, const std::vector<Size>& sizes,
                                             const Pose& mount, int rounds) {
  Device& dev = devices[0];
  std::vector<std::array<Timed, 2>> best(sizes.size());
  std::vector<std::array<bool, 2>> have(sizes.size(), {false, false});
  Progress progress(study, sizes.size() * 2 * rounds);
  for (int round = 0; round < rounds; ++round)
    for (size_t i = 0; i < sizes.size(); ++i)
      for (int k = 0; k < 2; ++k) {
        const bool noise = (k + round + int(i)) % 2 == 1;  // alternate which goes first
        progress.step(sizes[i].label() + (noise ? " noise" : " clean") + " round " + std::to_string(round + 1));
        Drive drive(scene, devices, spec);
        auto cam = std::make_shared<Camera>("camera", Mount{drive.vehicle(), mount}, SensorTiming{.rate = kRate},
                                            shaded(sizes[i]));
        if (noise) cam->add_filter(std::make_shared<PixelDependentNoise>(kSigma1, kSigma2));
        drive.add(cam);
        Timed t = timed_run(drive, dev, spec);
        if (!have[i][noise] || t.drive.measurement.wall_seconds < best[i][noise].drive.measurement.wall_seconds)
          best[i][noise] = t, have[i][noise] = true;
      }
  return best;
}

int run_camera_noise(const StudyOptions& opt) {
  const std::vector<Size> sizes = study_sizes(opt, "camera-noise");
  Scene scene;
  const ColorCheckerSceneInfo chart = build_colorchecker_scene(scene, 1.5f, 0.25f);
  DeviceSet devices = open_one_device(opt);
  Device& dev = devices[0];
  const DriveSpec spec = drive_spec(opt, 0.0, Pose{});
  const int rounds = opt.quick ? 2 : 3;

  const auto rows = noise_pairs("camera-noise", scene, devices, spec, sizes, Pose{}, rounds);

  StudyReport report("camera-noise", {"width", "height", "pixels", "noise", "frames", "camera_kernel_seconds",
                                      "noise_kernel_seconds", "noise_share", "wall_overhead", "cores_busy"});
  std::string ratios;
  for (size_t i = 0; i < sizes.size(); ++i)
    for (int noise = 0; noise < 2; ++noise) {
      const Timed& t = rows[i][noise];
      const double cam_s = t.kernel(kCameraKernel), noise_s = t.kernel(kNoiseKernel);
      const double share = noise ? noise_s / (cam_s + noise_s) : 0.0;
      const double overhead =
          t.drive.measurement.wall_seconds / rows[i][0].drive.measurement.wall_seconds - 1.0;
      report.add({cell(uint64_t(sizes[i].w)), cell(uint64_t(sizes[i].h)), cell(sizes[i].pixels()),
                  noise ? "on" : "off", cell(t.drive.frames), cell(cam_s), cell(noise_s), cell(share),
                  noise ? cell(overhead) : "", cell(t.cores_busy())},
                 t.drive.measurement);
      if (noise) {
        print_ratio(ratios, "ratio camera-noise-share-" + sizes[i].label() + " " + fmt(share, 4),
                    sizes[i].pixels() >= 1280 * 720 ? "noise kernel / (camera + noise kernels); target <= 0.03" : "");
        print_ratio(ratios, "ratio camera-noise-wall-overhead-" + sizes[i].label() + " " + fmt(overhead, 4),
                    "best wall with noise / without - 1");
      }
    }
  report.write_csv(opt.out);
  report.plot(opt.out, {"pixels", "wall_per_sim_second", "noise", true, true,
                        "camera-noise: one 30 Hz camera on the ColorChecker scene, with and without noise (Fig. 3.7)",
                        "pixels per image", "wall seconds per simulated second"});
  const std::string intro =
      "One 30 Hz 16:9 shaded camera (pinhole, 90 deg, one directional light with shadow rays, ambient, sky) "
      "1.5 m in front of a ColorChecker Classic (24 patches, " + fmt(chart.chart_width, 2) + " m x " +
      fmt(chart.chart_height, 2) + " m, BabelColor sRGB values linearised) above a grey ground, with and without "
      "PixelDependentNoise(0.0325, 0.00627) (eq. 3.5). " + setup_line(opt, dev, spec.sim_seconds) + " " +
      std::to_string(rounds) + " rounds, noise on/off interleaved with alternating order, best round each.\n\n"
      "noise_share = device time of the noise kernel / (camera kernel + noise kernel) in the timed segment: "
      "the filter's share of the frame's device work, free of the machine's noise. wall_overhead = best wall "
      "with noise / best wall without - 1 (noisy on a shared machine).";
  save_view(scene, devices, spec, Pose{}, shaded({640, 360}), true, opt.out / "camera-noise-view.png");
  report.write_markdown(opt.out, intro,
                        "Ratios:\n\n" + ratios + "\nThe scene, 640x360 with noise: `camera-noise-view.png`.");
  return 0;
}

// ---- camera-size (Figure 3.8) -------------------------------------------------

int run_camera_size(const StudyOptions& opt) {
  const std::vector<Size> sizes = study_sizes(opt, "camera-size");
  const Reference ref(opt.seed);
  DeviceSet devices = open_one_device(opt);
  Device& dev = devices[0];
  DriveSpec spec = ref.drive(opt);
  const int rounds = opt.quick ? 1 : 2;

  // Figure 3.7's question (noise on/off) on the heavy scene.
  const auto best = noise_pairs("camera-size", ref.scene, devices, spec, sizes, yawed(0, 5 * kPi / 180), rounds);

  StudyReport report("camera-size", {"width", "height", "pixels", "noise", "frames", "camera_kernel_seconds",
                                     "noise_kernel_seconds", "noise_share", "kernel_share", "cores_busy"});
  std::string ratios;
  for (size_t i = 0; i < sizes.size(); ++i)
    for (int noise = 0; noise < 2; ++noise) {
      const Timed& t = best[i][noise];
      const double cam_s = t.kernel(kCameraKernel), noise_s = t.kernel(kNoiseKernel);
      const double share = noise ? noise_s / (cam_s + noise_s) : 0.0;
      report.add({cell(uint64_t(sizes[i].w)), cell(uint64_t(sizes[i].h)), cell(sizes[i].pixels()),
                  noise ? "on" : "off", cell(t.drive.frames), cell(cam_s), cell(noise_s), cell(share),
                  cell(cam_s / t.drive.measurement.wall_seconds), cell(t.cores_busy())},
                 t.drive.measurement);
      if (noise)
        print_ratio(ratios, "ratio camera-size-noise-share-" + sizes[i].label() + " " + fmt(share, 4),
                    sizes[i].pixels() >= 1280 * 720 ? "noise kernel / (camera + noise kernels); target <= 0.03" : "");
    }
  std::string findings =
      "Log-log slope of wall per simulated second against pixels, without noise (1 = linear in rays):\n\n";
  for (size_t i = 1; i < sizes.size(); ++i)
    findings += "- " + sizes[i - 1].label() + " -> " + sizes[i].label() + ": " +
                fmt(slope(double(sizes[i - 1].pixels()), best[i - 1][0].drive.measurement.wall_per_sim_second(),
                          double(sizes[i].pixels()), best[i][0].drive.measurement.wall_per_sim_second()),
                    2) +
                "\n";
  findings += "\nNoise filter share of the frame's device work on this scene:\n\n" + ratios;
  save_view(ref.scene, devices, spec, yawed(0, 5 * kPi / 180), shaded({640, 360}), false,
            opt.out / "camera-size-view.png");
  findings += "\nThe view, 640x360: `camera-size-view.png`.\n";
  report.write_csv(opt.out);
  report.plot(opt.out, {"pixels", "wall_per_sim_second", "noise", true, true,
                        "camera-size: one 30 Hz camera on the reference scene, with and without noise (Fig. 3.8)",
                        "pixels per image", "wall seconds per simulated second"});
  report.write_markdown(
      opt.out,
      "One 30 Hz 16:9 shaded camera (pinhole, 90 deg, pitched 5 deg down, one directional light with shadow "
      "rays) on a vehicle driving at 10 m/s through the reference scene (" + std::to_string(ref.triangles()) +
          " triangles, " + std::to_string(ref.info.instance_count) + " instances), with and without "
          "PixelDependentNoise(0.0325, 0.00627). " + setup_line(opt, dev, spec.sim_seconds) + " Best of " +
          std::to_string(rounds) +
          " rounds, noise on/off interleaved. noise_share = device time of the noise kernel / (camera + noise "
          "kernels); kernel_share = device time of the camera kernel / wall time: the rest is frame read-back, "
          "delivery and the manager.",
      findings);
  return 0;
}

// ---- camera-chain (issue 17) ----------------------------------------------------

namespace {
// SrgbEncode behind a filter the noise cannot fuse with: the two-pass chain.
class UnfusedSrgb final : public DeviceFilter {
public:
  std::string name() const override { return inner_->name(); }
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override { inner_->enqueue(frame, ctx); }

private:
  std::shared_ptr<SrgbEncode> inner_ = std::make_shared<SrgbEncode>();
};
}  // namespace

int run_camera_chain(const StudyOptions& opt) {
  const Size size = opt.quick ? Size{320, 180} : Size{1280, 720};
  const Reference ref(opt.seed);
  DeviceSet devices = open_one_device(opt);
  Device& dev = devices[0];
  DriveSpec spec = ref.drive(opt);
  const int rounds = opt.quick ? 1 : 3;
  const Pose mount = yawed(0, 5 * kPi / 180);
  // best[fused]: the round with the least device time in the chain's kernels.
  std::array<Timed, 2> best;
  std::array<double, 2> best_chain{INFINITY, INFINITY};
  Progress progress("camera-chain", size_t(rounds) * 2);
  for (int round = 0; round < rounds; ++round)
    for (int k = 0; k < 2; ++k) {
      const int fused = (k + round) % 2;  // alternate which goes first
      progress.step(std::string(fused ? "fused" : "passes") + " round " + std::to_string(round + 1));
      Drive drive(ref.scene, devices, spec);
      auto cam = std::make_shared<Camera>("camera", Mount{drive.vehicle(), mount}, SensorTiming{.rate = kRate},
                                          shaded(size));
      cam->add_filter(std::make_shared<PixelDependentNoise>(kSigma1, kSigma2));
      if (fused) cam->add_filter(std::make_shared<SrgbEncode>());
      else cam->add_filter(std::make_shared<UnfusedSrgb>());
      cam->add_filter(std::make_shared<ToRgba8>());
      if (cam->device_filters().size() != size_t(fused ? 1 : 2))
        throw Error("the chain has " + std::to_string(cam->device_filters().size()) + " device filters", "camera-chain");
      drive.add(cam);
      Timed t = timed_run(drive, dev, spec);
      const double chain = t.all_kernels() - t.kernel(kCameraKernel);
      if (chain < best_chain[fused]) best[fused] = t, best_chain[fused] = chain;
    }
  StudyReport report("camera-chain", {"chain", "fused", "width", "height", "frames", "camera_kernel_seconds",
                                      "chain_kernel_seconds", "chain_ms_per_frame", "chain_share", "cores_busy"});
  std::string ratios;
  for (int fused = 0; fused < 2; ++fused) {
    const Timed& t = best[fused];
    const double cam_s = t.kernel(kCameraKernel), chain_s = best_chain[fused];
    const double share = chain_s / (cam_s + chain_s);
    report.add({fused ? "fused" : "two-passes", fused ? "1" : "0", cell(uint64_t(size.w)),
                cell(uint64_t(size.h)), cell(t.drive.frames), cell(cam_s), cell(chain_s),
                cell(1e3 * chain_s / double(std::max<uint64_t>(t.drive.frames, 1))), cell(share), cell(t.cores_busy())},
               t.drive.measurement);
    print_ratio(ratios, std::string("ratio camera-chain-share-").append(fused ? "fused-" : "passes-") + size.label() +
                            " " + fmt(share, 4),
                "chain kernels / (camera + chain kernels)");
  }
  print_ratio(ratios, "ratio camera-chain-fused-vs-passes " + fmt(best_chain[1] / best_chain[0], 3),
              "device time of the chain's kernels, fused / two passes");
  report.write_csv(opt.out);
  report.plot(opt.out, {"fused", "chain_ms_per_frame", "", false, false,
                        "camera-chain: pixel noise and sRGB, two passes (0) and fused (1)", "fused",
                        "chain device ms per frame"});
  report.write_markdown(
      opt.out,
      "One 30 Hz " + size.label() + " shaded camera (as camera-size) on the vehicle in the reference scene, with "
          "the quickstart's chain PixelDependentNoise(0.0325, 0.00627), SrgbEncode, ToRgba8: once as Sensor::"
          "add_filter fuses it (the noise kernel encodes), once with the encoding as its own pass. " +
          setup_line(opt, dev, spec.sim_seconds) + " Best of " + std::to_string(rounds) +
          " interleaved rounds by the chain's device time (every kernel but `camera`).",
      "Ratios:\n\n" + ratios);
  return 0;
}

// ---- camera-supersample (Figure 3.9) ------------------------------------------

int run_camera_supersample(const StudyOptions& opt) {
  const Size size{640, 360};
  std::vector<uint32_t> factors;
  for (uint32_t s = 1; s <= (opt.quick ? 2u : 8u); ++s)
    if (opt.pixels_allowed(size.pixels() * s * s)) factors.push_back(s);
  if (factors.empty()) throw Error("no supersampling factor within --max-pixels (640x360 = 230400)", "camera-supersample");
  const Reference ref(opt.seed);
  DeviceSet devices = open_one_device(opt);
  Device& dev = devices[0];
  DriveSpec spec = ref.drive(opt);
  const int rounds = opt.quick ? 1 : 2;

  std::vector<Timed> best(factors.size());
  std::vector<bool> have(factors.size(), false);
  Progress progress("camera-supersample", factors.size() * rounds);
  for (int round = 0; round < rounds; ++round)
    for (size_t i = 0; i < factors.size(); ++i) {
      progress.step("s=" + std::to_string(factors[i]) + " round " + std::to_string(round + 1));
      Drive drive(ref.scene, devices, spec);
      drive.add(std::make_shared<Camera>("camera", Mount{drive.vehicle(), yawed(0, 5 * kPi / 180)},
                                         SensorTiming{.rate = kRate}, shaded(size, factors[i])));
      Timed t = timed_run(drive, dev, spec);
      if (!have[i] || t.drive.measurement.wall_seconds < best[i].drive.measurement.wall_seconds)
        best[i] = t, have[i] = true;
    }

  StudyReport report("camera-supersample", {"width", "height", "supersample", "samples_per_pixel", "sample_pixels",
                                            "frames", "camera_kernel_seconds", "downsample_kernel_seconds",
                                            "downsample_share", "cores_busy"});
  for (size_t i = 0; i < factors.size(); ++i) {
    const Timed& t = best[i];
    const uint64_t s = factors[i];
    const double cam_s = t.kernel(kCameraKernel), down_s = t.kernel(kDownsampleKernel);
    report.add({cell(uint64_t(size.w)), cell(uint64_t(size.h)), cell(s), cell(s * s), cell(size.pixels() * s * s),
                cell(t.drive.frames), cell(cam_s), cell(down_s), cell(down_s / (cam_s + down_s)), cell(t.cores_busy())},
               t.drive.measurement);
  }
  std::string findings = "Log-log slope of wall per simulated second against samples per pixel (1 = linear):\n\n";
  for (size_t i = 1; i < factors.size(); ++i)
    findings += "- " + std::to_string(factors[i - 1] * factors[i - 1]) + " -> " +
                std::to_string(factors[i] * factors[i]) + " spp: " +
                fmt(slope(double(factors[i - 1] * factors[i - 1]), best[i - 1].drive.measurement.wall_per_sim_second(),
                          double(factors[i] * factors[i]), best[i].drive.measurement.wall_per_sim_second()),
                    2) +
                "\n";
  report.write_csv(opt.out);
  report.plot(opt.out, {"samples_per_pixel", "wall_per_sim_second", "", true, true,
                        "camera-supersample: 640x360 at 30 Hz on the reference scene (Fig. 3.9)",
                        "samples per pixel", "wall seconds per simulated second"});
  report.write_markdown(
      opt.out,
      "One 30 Hz 640x360 shaded camera (as camera-size) on the vehicle in the reference scene, supersampling "
      "s = 1..8: the kernel traces (640 s) x (360 s) samples, BoxDownsample(s) averages them. " +
          setup_line(opt, dev, spec.sim_seconds) + " Best of " + std::to_string(rounds) +
          " rounds. downsample_share = box downsample kernel / (camera + box downsample kernels).",
      findings);
  return 0;
}

// ---- camera-count (Figure 3.10) -----------------------------------------------

int run_camera_count(const StudyOptions& opt) {
  // 1280x720 (320x180 under --quick), or the largest size within --max-pixels.
  Size size{0, 0};
  for (const Size& s : all_sizes())
    if (s.w <= (opt.quick ? 320u : 1280u) && opt.pixels_allowed(s.pixels())) size = s;
  if (size.w == 0) throw Error("no image size within --max-pixels (the smallest is 160x90 = 14400)", "camera-count");
  std::vector<uint32_t> counts;
  for (uint32_t n = 1; n <= (opt.quick ? 4u : 256u); n *= 2)
    if (opt.count_allowed(n)) counts.push_back(n);
  const Reference ref(opt.seed);
  DeviceSet devices = open_one_device(opt);
  Device& dev = devices[0];
  DriveSpec spec = ref.drive(opt);

  StudyReport report("camera-count", {"cameras", "run", "width", "height", "frames", "wall_per_camera_sim_second",
                                      "rays_per_second_per_camera", "cpu_seconds", "cpu_per_camera_sim_second",
                                      "cores_busy", "camera_kernel_seconds", "kernel_share", "peak_rss_mb"});
  // The sweep, ascending; then, when it reaches past 8, 8 cameras again for
  // largest / 8 times the simulated seconds ("equal-work": as many frames as
  // the largest count's run, so it lasts as long and meets the same load on
  // a shared machine). The linearity ratio compares the largest count with
  // that run; a best-of-rounds of a short run against one long run would
  // favour the short one.
  struct Config {
    uint32_t cameras;
    double sim;
    const char* run;
  };
  std::vector<Config> configs;
  for (uint32_t n : counts) configs.push_back({n, spec.sim_seconds, "sweep"});
  const bool equal_work = std::find(counts.begin(), counts.end(), 8u) != counts.end() && counts.back() > 8;
  if (equal_work) configs.push_back({8, spec.sim_seconds * counts.back() / 8, "equal-work"});
  std::vector<double> per_camera, cpu_per_camera;
  Progress progress("camera-count", configs.size());
  for (const Config& c : configs) {
    progress.step(std::to_string(c.cameras) + " x " + size.label() + " " + c.run);
    DriveSpec run_spec = spec;
    run_spec.sim_seconds = c.sim;
    Drive drive(ref.scene, devices, run_spec);
    for (uint32_t i = 0; i < c.cameras; ++i) {
      auto cam = std::make_shared<Camera>("camera" + std::to_string(i),
                                          Mount{drive.vehicle(), yawed(2 * kPi * i / c.cameras, 5 * kPi / 180)},
                                          SensorTiming{.rate = kRate}, shaded(size));
      drive.add(cam);
      cam->output().set_retain(false);  // 256 x 29 MB frames would not fit; nothing reads them
    }
    const Timed t = timed_run(drive, dev, run_spec);
    const Measurement& m = t.drive.measurement;
    per_camera.push_back(m.wall_per_sim_second() / c.cameras);
    cpu_per_camera.push_back(t.cpu_seconds / m.sim_seconds / c.cameras);
    report.add({cell(uint64_t(c.cameras)), c.run, cell(uint64_t(size.w)), cell(uint64_t(size.h)), cell(t.drive.frames),
                cell(per_camera.back()), cell(m.rays_per_second() / c.cameras), cell(t.cpu_seconds),
                cell(cpu_per_camera.back()), cell(t.cores_busy()), cell(t.kernel(kCameraKernel)),
                cell(t.kernel(kCameraKernel) / m.wall_seconds), cell(double(t.peak_rss) / 1e6)},
               m);
  }
  std::string ratios;
  if (equal_work) {
    const size_t last = counts.size() - 1, eq = configs.size() - 1;
    const size_t i8 = size_t(std::find(counts.begin(), counts.end(), 8u) - counts.begin());
    const std::string n = std::to_string(counts.back());
    print_ratio(ratios, "ratio camera-count-per-camera-" + n + "-vs-8 " + fmt(per_camera[last] / per_camera[eq], 3),
                "wall per camera at " + n + " / at 8 (equal-work run); target <= 1.1");
    print_ratio(ratios,
                "ratio camera-count-cpu-per-camera-" + n + "-vs-8 " + fmt(cpu_per_camera[last] / cpu_per_camera[eq], 3),
                "process CPU time per camera, the same runs");
    print_ratio(ratios,
                "ratio camera-count-per-camera-" + n + "-vs-8-sweep " + fmt(per_camera[last] / per_camera[i8], 3),
                "against the sweep's short 8-camera run");
  }
  std::string findings = "Log-log slope of wall per simulated second against cameras (1 = linear):\n\n";
  for (size_t i = 1; i < counts.size(); ++i)
    findings += "- " + std::to_string(counts[i - 1]) + " -> " + std::to_string(counts[i]) + ": " +
                fmt(slope(counts[i - 1], per_camera[i - 1] * counts[i - 1], counts[i], per_camera[i] * counts[i]), 2) +
                "\n";
  if (!ratios.empty()) findings = "Ratios:\n\n" + ratios + "\n" + findings;
  report.write_csv(opt.out);
  report.plot(opt.out, {"cameras", "wall_per_sim_second", "run", true, true,
                        "camera-count: " + size.label() + " cameras at 30 Hz on the reference scene (Fig. 3.10)",
                        "cameras", "wall seconds per simulated second"});
  report.write_markdown(
      opt.out,
      "N 30 Hz " + size.label() + " shaded cameras (as camera-size, yawed 360/N deg apart) on the vehicle in the "
      "reference scene, one device. " + setup_line(opt, dev, spec.sim_seconds) +
          " One run per count; run = equal-work: 8 cameras for as many frames as the largest count (the "
          "linearity ratio's reference). cpu_seconds = CPU time of all threads of the "
          "process in the timed segment. The access points retain no frame (AccessPoint::set_retain(false)): frames are "
          "rendered, read back and delivered, then dropped. peak_rss_mb = the process's peak resident memory "
          "during the configuration.",
      findings);
  return 0;
}

}  // namespace sensorcl::bench
