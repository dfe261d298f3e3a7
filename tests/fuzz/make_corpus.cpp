// fuzz_corpus DIR: writes the fuzzers' seed corpus, small valid files of each
// format and variant the readers accept, into DIR/<harness>/ (scripts/fuzz.sh
// runs it, so no corpus files live in the repository). Binary formats come
// from the library's own writers.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/sensors/pointcloud_io.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/engine/remote_render.hpp"
#include "tests/fuzz/remote_fuzz_sensor.hpp"
#include "tests/jpeg_encode.hpp"

namespace fs = std::filesystem;
using namespace sensorcl;

namespace {

void put(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  if (!out) throw Error("cannot write", path.string());
}

const char* kTetraObj =
    "# a tetrahedron with texture coordinates, normals and a material\n"
    "mtllib m.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1 0.5 0.5 0.5\n"
    "vt 0 0\nvt 1 0\nvt 0 1\n"
    "vn 0 0 -1\nvn 0 -1 0\n"
    "usemtl red\n"
    "f 1/1/1 3/3/1 2/2/1\nf 1/1/2 2/2/2 4/3/2\n"
    "g side\nusemtl blue\n"
    "f -4 -1 -2\nf 2 3 4\n"
    "#---mtl\n"
    "newmtl red\nKd 1 0 0\n"
    "newmtl blue\nKd 0 0 1\nmap_Kd missing.png\n";

const char* kQuadObj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

const char* kOffs[] = {
    "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n4 0 1 2 3\n",
    "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2 10 20 30\n",
    "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n",
    "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n",
    "STCOFF\n3 1 0\n0 0 0 1 0 0 0 0\n1 0 0 0 1 0 1 0\n0 1 0 0 0 1 0 1\n3 0 1 2\n",
};

const char* kAsciiPly =
    "ply\nformat ascii 1.0\ncomment a triangle and a quad\n"
    "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 9 9 9\n3 0 1 2\n4 0 1 2 3\n";

const char* kAsciiStl =
    "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n"
    "  endloop\n endfacet\nendsolid t\n";

std::string binary_stl() {
  std::string s(80, ' ');
  auto u32 = [&](uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); };
  auto f32 = [&](float v) { s.append(reinterpret_cast<const char*>(&v), 4); };
  u32(1);
  for (float v : {0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) f32(v);
  s += std::string(2, '\0');
  return s;
}

Mesh tetrahedron() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return m;
}

std::string jpeg(uint32_t width, uint32_t height, int components) {
  std::vector<uint8_t> pixels(size_t(width) * height * components);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 37);
  return test::encode_jpeg(pixels, width, height, components);
}

// One render message of each kind, behind the byte that picks its decoder.
void write_remote_seeds(const fs::path& dir) {
  const auto seed = [&](const char* name, uint8_t kind, const std::vector<uint8_t>& bytes) {
    std::string s(1, char(kind));
    s.append(bytes.begin(), bytes.end());
    put(dir / "remote" / name, s);
  };
  Scene scene;
  scene.add_instance(scene.add_mesh(tetrahedron(), "tetra"));
  auto snapshot = std::make_shared<SceneSnapshot>();
  snapshot->key = 1;
  snapshot->top = scene.build_top_level(scene.transforms());
  seed("snapshot.bin", 0, encode_snapshot(*snapshot));
  RenderTask task;
  task.sensor = &remote_fuzz_sensor();
  task.scene_start = task.scene_end = snapshot;
  seed("request.bin", 1, encode_request(task));
  FrameOutput out;
  out.frame.sensor_name = "fuzz";
  out.frame.channels.emplace_back("range", ElementType::Float32, 2, 2, 1, "m");
  out.frame.channels.emplace_back("instance", ElementType::UInt32, 2, 2, 1, "1");
  out.taps.emplace_back(std::dynamic_pointer_cast<Tap>(remote_fuzz_sensor().host_filters()[0])->point(), out.frame);
  seed("output.bin", 2, encode_output(out, remote_fuzz_sensor()));
  out.failure = FrameFailure{"device lost", "rank 1"};
  seed("failure.bin", 2, encode_output(out, remote_fuzz_sensor()));
}

void write_corpus(const fs::path& dir) {
  write_remote_seeds(dir);
  put(dir / "obj/tetra.obj", kTetraObj);
  put(dir / "obj/quad.obj", kQuadObj);
  for (size_t i = 0; i < std::size(kOffs); ++i) put(dir / ("off/" + std::to_string(i) + ".off"), kOffs[i]);
  put(dir / "ply/ascii.ply", kAsciiPly);
  fs::create_directories(dir / "ply");
  write_ply(tetrahedron(), dir / "ply/binary.ply");
  put(dir / "stl/ascii.stl", kAsciiStl);
  put(dir / "stl/binary.stl", binary_stl());

  fs::create_directories(dir / "texture");
  const std::vector<uint8_t> rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 9, 9, 9};
  write_png(dir / "texture/rgb.png", rgb, 2, 2, 3);
  write_png(dir / "texture/gray_alpha.png", {0, 255, 128, 64}, 2, 1, 2);
  put(dir / "texture/rgb.jpg", jpeg(8, 8, 3));
  put(dir / "texture/gray.jpg", jpeg(4, 4, 1));

  fs::create_directories(dir / "pcd");
  const std::vector<LidarPoint> points = {{1, 2, 3, 0.5f, 0, 0.01f, 0, 4, 2}, {-1, 0, 2, 1, 31, 0.05f, 1}};
  write_pcd(dir / "pcd/ascii.pcd", points, false);
  write_pcd(dir / "pcd/binary.pcd", points, true);
  put(dir / "pcd/velodyne.pcd",
      "VERSION 0.7\nFIELDS x y z intensity ring time\nSIZE 4 4 4 4 2 4\nTYPE F F F F U F\nWIDTH 1\nHEIGHT 1\n"
      "POINTS 1\nDATA ascii\n1 2 3 0.5 7 0.01\n");
  fs::create_directories(dir / "plypoints");
  write_ply_points(dir / "plypoints/binary.ply", points);
  put(dir / "plypoints/ascii.ply",
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "property ushort ring\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n1 2 3 4\n");

  fs::create_directories(dir / "exr");
  write_exr(dir / "exr/range.exr", Channel("range", 2, 2, 1, std::vector<float>{1, 2, 3, INFINITY}, "m"));
  write_exr(dir / "exr/rgb.exr", Channel("color", 1, 2, 3, std::vector<float>{0, 0.5f, 1, 1, 0.5f, 0}, "1"));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_corpus DIR\n";
    return 2;
  }
  try {
    write_corpus(argv[1]);
  } catch (const std::exception& e) {
    std::cerr << "fuzz_corpus: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
