// raycast: closest hits of rays from a text file against one mesh file.
//
//   raycast MESH RAYS [--out DIR] [--device-kind cpu|gpu|any] [--device N]
//
// One output line per input ray, in input order: "t triangle_index", or
// "-1 -1" for a miss. See --help for the file formats.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/engine/base/text_encoding.hpp"
#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/scene/asset.hpp"
#include "sensorcl/scene/scene.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

constexpr const char* kSummary =
    "Casts rays against a mesh on an OpenCL device (closest hit, t in [0, inf)) and writes\n"
    "one line per ray, in input order.\n"
    "\n"
    "MESH: OBJ, PLY, STL, OFF, glTF 2.0, COLLADA, FBX, 3DS or another format Assimp reads,\n"
    "  as stored (no unit or axis change); polygons are triangulated, and triangles are\n"
    "  numbered from 0 in the file's face order after triangulation (for a model with a node\n"
    "  hierarchy, each node's triangles in turn, in node order).\n"
    "RAYS: text, one ray per line: \"ox oy oz dx dy dz\" (origin, direction; 6 numbers\n"
    "  separated by whitespace). Blank lines and lines starting with '#' are ignored;\n"
    "  any other line that is not 6 finite numbers with a non-zero direction is an\n"
    "  error naming its line number. The direction need not be unit length.\n"
    "Output (DIR/hits.txt with --out, else stdout): per ray \"t triangle_index\", with t\n"
    "  the hit distance in units of the ray's direction length (printed as %.9g, which\n"
    "  round-trips a float), or \"-1 -1\" when the ray hits nothing.\n"
    "Exit status: 0 success, 1 error (bad file, device), 2 usage error.";

// Splits `line` at spaces and tabs.
std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

bool parse_float(std::string_view text, float& value) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);  // from_chars rejects a leading '+'
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size();
}

// The stream's first bytes, leaving it at its start.
std::string read_head(std::ifstream& in) {
  std::string head(64, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  in.clear();
  in.seekg(0);
  return head;
}

std::vector<Ray> read_rays(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(fs::exists(path) ? "cannot open ray file" : "ray file not found", path.string());
  check_text_encoding(read_head(in), path.string());
  std::vector<Ray> rays;
  std::string line;
  size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto words = tokens(line);
    if (words.empty() || words.front().front() == '#') continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    if (words.size() != 6)
      throw Error("expected 6 numbers \"ox oy oz dx dy dz\", found " + std::to_string(words.size()) + " fields",
                  where);
    float v[6];
    for (int k = 0; k < 6; ++k) {
      if (!parse_float(words[k], v[k]))
        throw Error("field " + std::to_string(k + 1) + " '" + std::string(words[k]) + "' is not a number", where);
      if (!std::isfinite(v[k]))
        throw Error("field " + std::to_string(k + 1) + " '" + std::string(words[k]) + "' is not finite", where);
    }
    if (v[3] == 0.0f && v[4] == 0.0f && v[5] == 0.0f) throw Error("ray direction is zero", where);
    rays.push_back(Ray{{v[0], v[1], v[2]}, 0.0f, {v[3], v[4], v[5]}, INFINITY});
  }
  if (in.bad()) throw Error("read error", path.string());
  return rays;
}

void write_hits(std::FILE* out, const std::vector<Hit>& hits) {
  for (const Hit& h : hits) {
    if (h.triangle == SCL_NO_HIT) std::fputs("-1 -1\n", out);
    else std::fprintf(out, "%.9g %u\n", static_cast<double>(h.t), h.triangle);
  }
}

// An index past the devices of `kind` is a usage error; no device at all is
// a runtime error, reported when the devices are opened.
void check_device_index(DeviceKind kind, int index) {
  size_t matching = 0;
  for (const DeviceInfo& d : DeviceSet::enumerate()) matching += kind == DeviceKind::Any || d.kind == kind;
  if (matching > 0 && static_cast<size_t>(index) >= matching)
    throw Error(std::to_string(index) + " requested but only " + std::to_string(matching) + " device(s) of kind '" +
                    to_string(kind) + "' exist (indices from 0)",
                "");
}

}  // namespace

int main(int argc, char** argv) {
  std::string mesh_arg, rays_arg, out_dir, kind_arg = "any";
  int device_index = 0;
  cli::CommandLine cmd("raycast", kSummary);
  cmd.positional("MESH", "mesh or model file (OBJ, PLY, STL, OFF, glTF, ...)", &mesh_arg);
  cmd.positional("RAYS", "ray file (text, \"ox oy oz dx dy dz\" per line)", &rays_arg);
  cmd.option("--out", "DIR", "write DIR/hits.txt instead of stdout (DIR is created)", &out_dir);
  cmd.option("--device-kind", "KIND", "any, cpu, gpu or accelerator (default any)", &kind_arg);
  cmd.option("--device", "N", "index among the devices of that kind (default 0)", &device_index,
             cli::Range{0, 1 << 20});
  cmd.parse(argc, argv);
  DeviceKind kind = DeviceKind::Any;
  cmd.require("--device-kind", [&] { kind = parse_device_kind(kind_arg); });
  cmd.require("--device", [&] { check_device_index(kind, device_index); });

  return cmd.run([&] {
    const fs::path mesh_path = mesh_arg, rays_path = rays_arg;
    if (!fs::exists(mesh_path)) throw Error("mesh file not found", mesh_path.string());
    // As stored: the file's own axes, so that hits are in the file's coordinates.
    Mesh mesh = import_asset(mesh_path, {.up = Axis::pos_z, .forward = Axis::pos_x}).flatten();
    const std::vector<Ray> rays = read_rays(rays_path);

    Scene scene;
    scene.add_instance(scene.add_mesh(std::move(mesh), mesh_path.filename().string()));

    DeviceSet devices = DeviceSet::open({.kind = kind, .indices = {device_index}});
    Device& device = devices[0];
    DeviceScene device_scene(device);
    device_scene.sync(scene);
    RayCaster caster(device);
    const std::vector<Hit> hits = caster.cast(device_scene, rays, {.sort_for_coherence = true});

    if (out_dir.empty()) {
      write_hits(stdout, hits);
      if (std::fflush(stdout) != 0) throw Error("write error", "stdout");
    } else {
      const fs::path file = cli::output_directory(out_dir) / "hits.txt";
      std::FILE* out = std::fopen(file.string().c_str(), "w");
      if (!out) throw Error("cannot open for writing", file.string());
      write_hits(out, hits);
      const bool failed = std::ferror(out) != 0;
      if (std::fclose(out) != 0 || failed) throw Error("write error", file.string());
    }
    return 0;
  });
}
