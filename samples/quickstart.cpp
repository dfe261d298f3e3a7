// quickstart: a depth image of the reference scene from a pinhole camera.
//
//   quickstart [--out DIR] [--seed N] [--width W] [--height H] [--write-ply]
//
// Builds the reference scene, puts a camera 2 m above the ground at the scene
// centre looking along +x (90 degree horizontal FOV), casts one primary ray
// per pixel and writes DIR/depth.png (DIR/depth.pgm when built without
// libpng), DIR/depth.pfm (float ranges) and DIR/stats.txt.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#ifdef SENSORCL_HAVE_PNG
#include <png.h>
#endif

#include "engine/device_scene.hpp"
#include "engine/device_set.hpp"
#include "engine/error.hpp"
#include "engine/raycaster.hpp"
#include "samples/cli.hpp"
#include "scene/mesh_io.hpp"
#include "scene/procedural.hpp"
#include "scene/scene.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

constexpr float kCameraHeight = 2.0f;              // metres above the ground
constexpr double kHorizontalFov = 90.0;            // degrees
constexpr uint32_t kTerrainClass = 1, kTreeClass = 2;  // build_reference_scene's class ids
constexpr int kMaxSide = 16384;

#ifdef SENSORCL_HAVE_PNG
constexpr const char* kImageName = "depth.png";

// Only plain pointers live across setjmp, so the longjmp of libpng's error
// handler skips no destructor.
bool png_rows(png_structp png, png_infop info, std::FILE* file, int width, int height, const uint8_t* pixels) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_GRAY,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) png_write_row(png, pixels + static_cast<size_t>(y) * width);
  png_write_end(png, nullptr);
  return true;
}

void write_gray8(const fs::path& path, int width, int height, const std::vector<uint8_t>& pixels) {
  std::FILE* file = std::fopen(path.string().c_str(), "wb");
  if (!file) throw Error("cannot open for writing", path.string());
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  bool ok = png && info && png_rows(png, info, file, width, height, pixels.data());
  png_destroy_write_struct(&png, &info);
  ok = std::fclose(file) == 0 && ok;
  if (!ok) throw Error("cannot write PNG", path.string());
}
#else
constexpr const char* kImageName = "depth.pgm";

// Binary PGM (P5), 8-bit.
void write_gray8(const fs::path& path, int width, int height, const std::vector<uint8_t>& pixels) {
  std::ofstream out(path, std::ios::binary);
  out << "P5\n" << width << " " << height << "\n255\n";
  out.write(reinterpret_cast<const char*>(pixels.data()), static_cast<std::streamsize>(pixels.size()));
  if (!out) throw Error("cannot write PGM", path.string());
}
#endif

// Grayscale PFM ("Pf"), little-endian (scale -1), rows stored bottom to top
// as the format requires.
void write_pfm(const fs::path& path, int width, int height, const std::vector<float>& values) {
  static_assert(std::numeric_limits<float>::is_iec559);
  std::ofstream out(path, std::ios::binary);
  out << "Pf\n" << width << " " << height << "\n-1.0\n";
  const uint16_t probe = 1;
  const bool little = *reinterpret_cast<const uint8_t*>(&probe) == 1;
  std::vector<float> row(static_cast<size_t>(width));
  for (int y = height - 1; y >= 0; --y) {
    std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(y) * width, width, row.begin());
    if (!little)
      for (float& v : row) {
        auto* b = reinterpret_cast<uint8_t*>(&v);
        std::swap(b[0], b[3]);
        std::swap(b[1], b[2]);
      }
    out.write(reinterpret_cast<const char*>(row.data()), static_cast<std::streamsize>(row.size() * sizeof(float)));
  }
  if (!out) throw Error("cannot write PFM", path.string());
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_arg = "out/quickstart", kind_arg = "any";
  uint64_t seed = 1;
  int width = 640, height = 360, device_index = 0;
  bool write_scene_ply = false;
  cli::CommandLine cmd(
      "quickstart",
      "Renders a depth image of the reference scene (build_reference_scene) from a pinhole camera\n"
      "2 m above the ground at the scene centre, looking along +x with a 90 degree horizontal FOV.\n"
      "Writes DIR/" + std::string(kImageName) +
          " (8-bit gray: near bright, misses black; scale in stats.txt), DIR/depth.pfm\n"
          "(range in metres per pixel, +inf for misses) and DIR/stats.txt, and prints a summary.");
  cmd.option("--out", "DIR", "output directory, created if missing (default out/quickstart)", &out_arg);
  cmd.option("--seed", "N", "reference scene seed (default 1)", &seed);
  cmd.option("--width", "W", "image width in pixels (default 640)", &width);
  cmd.option("--height", "H", "image height in pixels (default 360)", &height);
  cmd.flag("--write-ply", "also write DIR/reference_scene.ply (the flattened scene)", &write_scene_ply);
  cmd.option("--device-kind", "KIND", "cpu, gpu or any (default any)", &kind_arg);
  cmd.option("--device", "N", "index among the devices of that kind (default 0)", &device_index);
  cmd.parse(argc, argv);
  if (width < 1 || width > kMaxSide || height < 1 || height > kMaxSide)
    cmd.fail("--width and --height must be between 1 and " + std::to_string(kMaxSide));
  if (kind_arg != "cpu" && kind_arg != "gpu" && kind_arg != "any")
    cmd.fail("--device-kind must be cpu, gpu or any, got '" + kind_arg + "'");
  if (device_index < 0) cmd.fail("--device must be >= 0");

  try {
    const fs::path out_dir = out_arg;
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) throw Error("cannot create output directory: " + ec.message(), out_dir.string());

    Scene scene;
    const ReferenceSceneInfo info = build_reference_scene(scene, seed);
    if (write_scene_ply) write_ply(scene.flatten(), out_dir / "reference_scene.ply");

    // Pinhole camera: forward +x, image right -y, image down -z (z is up).
    const Eigen::Vector3f eye(0.0f, 0.0f, info.ground_height(0.0f, 0.0f) + kCameraHeight);
    const double focal = 0.5 * width / std::tan(0.5 * kHorizontalFov * 3.14159265358979323846 / 180.0);
    std::vector<Ray> rays;
    rays.reserve(static_cast<size_t>(width) * height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const double right = (x + 0.5 - 0.5 * width) / focal, down = (y + 0.5 - 0.5 * height) / focal;
        const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -right, -down).normalized();
        rays.push_back(Ray{{eye.x(), eye.y(), eye.z()},
                           0.0f,
                           {static_cast<float>(dir.x()), static_cast<float>(dir.y()), static_cast<float>(dir.z())},
                           INFINITY});
      }

    DeviceSet devices = DeviceSet::open({.kind = parse_device_kind(kind_arg), .indices = {device_index}});
    Device& device = devices[0];
    DeviceScene device_scene(device);
    device_scene.sync(scene);
    RayCaster caster(device);
    // The first launch includes the OpenCL runtime's one-off kernel
    // finalisation (PoCL compiles work-group functions on first enqueue), so
    // the rate is taken from a second, identical cast.
    auto start = std::chrono::steady_clock::now();
    caster.cast(device_scene, rays);
    const double first_seconds = seconds_since(start);
    start = std::chrono::steady_clock::now();
    const std::vector<Hit> hits = caster.cast(device_scene, rays);
    const double cast_seconds = seconds_since(start);

    // Statistics over hits; unit directions, so t is the range in metres.
    size_t hit_count = 0, terrain_hits = 0, tree_hits = 0, other_hits = 0;
    double range_sum = 0.0;
    float range_min = INFINITY, range_max = 0.0f;
    std::vector<float> range(hits.size(), INFINITY);
    for (size_t i = 0; i < hits.size(); ++i) {
      const Hit& h = hits[i];
      if (h.triangle == SCL_NO_HIT) continue;
      ++hit_count;
      range[i] = h.t;
      range_sum += h.t;
      range_min = std::min(range_min, h.t);
      range_max = std::max(range_max, h.t);
      const uint32_t cls = scene.instance(h.instance).class_id;
      if (cls == kTerrainClass) ++terrain_hits;
      else if (cls == kTreeClass) ++tree_hits;
      else ++other_hits;
    }
    const double hit_fraction = rays.empty() ? 0.0 : static_cast<double>(hit_count) / rays.size();
    const double range_mean = hit_count ? range_sum / hit_count : 0.0;
    if (!hit_count) range_min = 0.0f;

    // Depth image: gray = 1 + round(254 * (1 - range / scale)) for hits (255
    // at range 0, 1 at the scale), 0 for misses.
    const float scale = std::max(1.0f, std::ceil(range_max));
    std::vector<uint8_t> gray(hits.size(), 0);
    for (size_t i = 0; i < hits.size(); ++i)
      if (std::isfinite(range[i])) {
        const float closeness = 1.0f - std::clamp(range[i] / scale, 0.0f, 1.0f);
        gray[i] = static_cast<uint8_t>(1 + std::lround(254.0f * closeness));
      }
    write_gray8(out_dir / kImageName, width, height, gray);
    write_pfm(out_dir / "depth.pfm", width, height, range);

    const double mrays = cast_seconds > 0.0 ? rays.size() / cast_seconds / 1e6 : 0.0;
    const fs::path stats_path = out_dir / "stats.txt";
    {
      std::ofstream s(stats_path);
      char line[256];
      s << "image: " << width << " x " << height << "\n";
      s << "seed: " << seed << "\n";
      std::snprintf(line, sizeof line, "camera: eye (%.3f, %.3f, %.3f) m, looking +x, horizontal fov %.1f deg\n",
                    eye.x(), eye.y(), eye.z(), kHorizontalFov);
      s << line;
      s << "scene: " << info.terrain_triangles << " terrain triangles, " << info.tree_instances.size() << " trees ("
        << info.tree_triangles << " triangles)\n";
      s << "device: " << device.label() << "\n";
      s << "rays: " << rays.size() << "\n";
      s << "hits: " << hit_count << "\n";
      std::snprintf(line, sizeof line, "hit_fraction: %.6f\n", hit_fraction);
      s << line;
      std::snprintf(line, sizeof line, "range_min_m: %.4f\nrange_mean_m: %.4f\nrange_max_m: %.4f\n",
                    static_cast<double>(range_min), range_mean, static_cast<double>(range_max));
      s << line;
      s << "hits_terrain: " << terrain_hits << "\n";
      s << "hits_tree: " << tree_hits << "\n";
      if (other_hits) s << "hits_other: " << other_hits << "\n";
      std::snprintf(line, sizeof line, "first_cast_s: %.6f\ncast_s: %.6f\nmrays_per_s: %.3f\n", first_seconds,
                    cast_seconds, mrays);
      s << line;
      s << "depth_image: " << kImageName << "\n";
      std::snprintf(line, sizeof line,
                    "depth_scale_m: %.1f (gray = 1 + round(254 * (1 - range / %.1f)); 255 nearest, 1 at %.1f m, "
                    "0 = miss)\n",
                    static_cast<double>(scale), static_cast<double>(scale), static_cast<double>(scale));
      s << line;
      s << "depth_pfm: depth.pfm (range in metres, +inf for misses)\n";
      if (!s) throw Error("cannot write", stats_path.string());
    }

    std::printf("quickstart: %dx%d depth image of the reference scene (seed %llu) -> %s\n", width, height,
                static_cast<unsigned long long>(seed), (out_dir / kImageName).string().c_str());
    std::printf("hits: %.1f%% of %zu rays (terrain %zu, tree %zu), range %.2f..%.2f m, mean %.2f m\n",
                100.0 * hit_fraction, rays.size(), terrain_hits, tree_hits, static_cast<double>(range_min),
                static_cast<double>(range_max), range_mean);
    std::printf("cast: %.4f s, %.2f Mrays/s on %s\n", cast_seconds, mrays, device.label().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "quickstart: " << e.what() << "\n";
    return 1;
  }
}
