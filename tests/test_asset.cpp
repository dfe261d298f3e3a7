// Model files through import_asset (scene/asset.hpp): the axis rotation against its
// definition, import options on an OBJ, and a glTF 2.0 file written here byte by byte (a
// node hierarchy in centimetres, Y-up, one textured mesh placed twice) that must come out
// as one mesh with two instances, in metres and Z-up, and render in the camera with its
// texture's quadrants where the file puts them.
#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/asset.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"
#include "tests/camera_support.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

fs::path write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  REQUIRE(out.good());
  return path;
}

std::string base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t n = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) n |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) n |= uint32_t(uint8_t(bytes[i + 2]));
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? k[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? k[n & 63] : '=';
  }
  return out;
}

template <class T>
void put(std::string& buffer, std::initializer_list<T> values) {
  for (T v : values) buffer.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// A 16 x 16 PNG in quadrants: image top-left red, top-right green, bottom-left blue,
// bottom-right white.
void write_quadrant_png(const fs::path& path) {
  std::vector<uint8_t> px;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const bool right = x >= 8, bottom = y >= 8;
      const uint8_t r = (!right && !bottom) || (right && bottom) ? 255 : 0;
      const uint8_t g = (right && !bottom) || (right && bottom) ? 255 : 0;
      const uint8_t b = (!right && bottom) || (right && bottom) ? 255 : 0;
      px.insert(px.end(), {r, g, b});
    }
  write_png(path, px, 16, 16, 3);
}

// glTF 2.0 (Y up, +Z forward, here in centimetres): a horizontal 100 x 100 quad facing +Y,
// uv (0, 0) (image top-left) at X = -50, Z = -50, placed by two child nodes of "truck" at
// X = -60 and X = +60 (the root also lifts everything by 10 cm), textured with the PNG
// `image_uri`; `left_node_extra` adds JSON to the left node.
std::string quad_gltf(const std::string& image_uri, const std::string& left_node_extra = "") {
  std::string buffer;
  put<float>(buffer, {-50, 0, -50, 50, 0, -50, 50, 0, 50, -50, 0, 50});  // positions, 48 bytes
  put<float>(buffer, {0, 0, 1, 0, 1, 1, 0, 1});                          // uv, 32 bytes
  put<uint16_t>(buffer, {0, 2, 1, 0, 3, 2});                             // faces up (+Y), 12 bytes
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"name": "truck", "translation": [0, 10, 0], "children": [1, 2]},
            {"name": "panel_left", "translation": [-60, 0, 0], "mesh": 0)" + left_node_extra + R"(},
            {"name": "wheel.001", "translation": [60, 0, 0], "mesh": 0}],
  "meshes": [{"name": "panel", "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
  "materials": [{"name": "paint", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
  "textures": [{"source": 0}], "images": [{"uri": ")" + image_uri + R"("}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-50, 0, -50], "max": [50, 0, 50]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
    {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                  {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
  "buffers": [{"byteLength": 92, "uri": "data:application/octet-stream;base64,)" + base64(buffer) + R"("}]})";
}

ImportOptions centimetres() {
  ImportOptions o;
  o.scale = 0.01f;
  o.class_ids = {{"panel", 7}, {"wheel", 9}, {"truck", 3}};
  return o;
}

}  // namespace

TEST_CASE("asset: axis_rotation turns up onto +z and forward onto +x, right-handed") {
  const Axis axes[] = {Axis::pos_x, Axis::neg_x, Axis::pos_y, Axis::neg_y, Axis::pos_z, Axis::neg_z};
  const Eigen::Vector3f unit[] = {Eigen::Vector3f::UnitX(), -Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(),
                                  -Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitZ(), -Eigen::Vector3f::UnitZ()};
  int pairs = 0;
  for (int u = 0; u < 6; ++u)
    for (int f = 0; f < 6; ++f) {
      if (u / 2 == f / 2) {
        CHECK_THROWS_AS(axis_rotation(axes[u], axes[f], "test"), Error);
        continue;
      }
      const Eigen::Matrix3f r = axis_rotation(axes[u], axes[f], "test");
      CHECK((r * unit[u] - Eigen::Vector3f::UnitZ()).norm() < 1e-6f);
      CHECK((r * unit[f] - Eigen::Vector3f::UnitX()).norm() < 1e-6f);
      CHECK(std::abs(r.determinant() - 1.0f) < 1e-6f);
      ++pairs;
    }
  CHECK(pairs == 24);
  // Y-up with +X forward is the +90 degree turn about x that scenario files have used.
  const Eigen::Matrix3f rx = Eigen::AngleAxisf(float(M_PI / 2), Eigen::Vector3f::UnitX()).toRotationMatrix();
  CHECK((axis_rotation(Axis::pos_y, Axis::pos_x, "test") - rx).norm() < 1e-6f);
}

TEST_CASE("asset: an OBJ through import_asset with scale, axes, flipped winding and recentring") {
  test::TempDir dir("asset-obj");
  const fs::path obj = write_file(dir.path / "tri.obj", "v 0 0 0\nv 200 0 0\nv 0 100 0\nf 1 2 3\n");
  const Asset plain = import_asset(obj);
  REQUIRE(plain.meshes.size() == 1);
  REQUIRE(plain.instances.size() == 1);
  CHECK(plain.instances[0].name == "tri");
  CHECK(plain.instances[0].object_to_asset.matrix().isIdentity());

  ImportOptions o;
  o.scale = 0.01f;
  o.up = Axis::pos_y;
  o.forward = Axis::neg_x;  // file (x, y, z) -> SensorCL (-x, z, y)
  o.flip_winding = true;
  o.recentre = ImportOptions::Recentre::base;
  const Asset a = import_asset(obj, o);
  const Mesh flat = a.flatten();
  REQUIRE(flat.triangles.size() == 1);
  CHECK(flat.triangles[0] == std::array<uint32_t, 3>{0, 2, 1});
  // In SensorCL axes the scaled corners are (0,0,0), (-2,0,0), (0,0,1); the base centre of
  // their box, (-1, 0, 0), moves to the origin.
  CHECK((flat.positions[0] - Eigen::Vector3f(1, 0, 0)).norm() < 1e-6f);
  CHECK((flat.positions[1] - Eigen::Vector3f(-1, 0, 0)).norm() < 1e-6f);
  CHECK((flat.positions[2] - Eigen::Vector3f(1, 0, 1)).norm() < 1e-6f);
  // Uniform scale is baked into the mesh: the instance stays rigid.
  const Eigen::Matrix3f l = a.instances[0].object_to_asset.linear();
  CHECK((l.transpose() * l - Eigen::Matrix3f::Identity()).norm() < 1e-5f);

  ImportOptions bad;
  bad.scale = 0;
  CHECK_THROWS_AS(import_asset(obj, bad), Error);
  bad = {};
  bad.up = Axis::pos_y;
  bad.forward = Axis::neg_y;
  CHECK_THROWS_AS(import_asset(obj, bad), Error);
  bad = {};
  bad.lidar_reflectance = {{"x", 1.5f}};
  CHECK_THROWS_AS(import_asset(obj, bad), Error);
  CHECK_THROWS_AS(import_asset(dir.path / "missing.gltf"), Error);
}

TEST_CASE("asset: a glTF node hierarchy becomes one mesh placed twice, in metres and Z-up, with classes by name") {
  test::TempDir dir("asset-gltf");
  write_quadrant_png(dir.path / "quadrants.png");
  const fs::path file = write_file(dir.path / "truck.gltf", quad_gltf("quadrants.png"));
  const Asset a = import_asset(file, centimetres());
  REQUIRE(a.meshes.size() == 1);
  REQUIRE(a.instances.size() == 2);
  CHECK(a.mesh_names[0] == "panel");
  CHECK(a.meshes[0].triangles.size() == 2);
  CHECK(a.triangle_count() == 2);
  const Material& m = a.meshes[0].materials.at(0);
  CHECK(m.name == "paint");
  REQUIRE(m.texture);
  CHECK(m.texture->width == 16);
  CHECK(m.albedo.isApprox(Eigen::Vector3f::Ones()));
  REQUIRE(a.meshes[0].texcoords.size() == 2);
  // glTF +X is SensorCL +y, glTF +Y is +z, glTF +Z is +x; 0.6 m apart, 0.1 m up.
  CHECK(a.instances[0].name == "truck/panel_left");
  CHECK(a.instances[1].name == "truck/wheel.001");
  CHECK((a.instances[0].object_to_asset.translation() - Eigen::Vector3f(0, -0.6f, 0.1f)).norm() < 1e-6f);
  CHECK((a.instances[1].object_to_asset.translation() - Eigen::Vector3f(0, 0.6f, 0.1f)).norm() < 1e-6f);
  // The node's own name first ("panel_left" -> panel, "wheel.001" -> wheel), then ancestors.
  CHECK(a.instances[0].class_id == 7);
  CHECK(a.instances[1].class_id == 9);
  ImportOptions only_root = centimetres();
  only_root.class_ids = {{"truck", 3}, {"pan", 1}};  // "pan" is not a whole word of "panel_left"
  const Asset b = import_asset(file, only_root);
  CHECK(b.instances[0].class_id == 3);
  // Every corner lies in z = 0.1, |x| <= 0.5 and |y| in 0.1 .. 1.1.
  const Mesh flat = a.flatten();
  for (const auto& p : flat.positions) {
    CHECK(std::abs(p.z() - 0.1f) < 1e-6f);
    CHECK(std::abs(p.x()) < 0.5f + 1e-6f);
    CHECK(std::abs(std::abs(p.y()) - 0.6f) < 0.5f + 1e-6f);
  }

  Scene scene;
  const std::vector<InstanceId> ids = add_asset(scene, a, test::at(0, 0, 0), 42, "truck:");
  CHECK(scene.mesh_count() == 1);
  CHECK(scene.mesh_name(0) == "truck:panel");
  REQUIRE(ids.size() == 2);
  CHECK(scene.instance(ids[1]).user_id == 42);
  CHECK(scene.instance(ids[1]).class_id == 9);
}

TEST_CASE("asset: the glTF renders with its texture at the right size and orientation") {
  test::TempDir dir("asset-render");
  write_quadrant_png(dir.path / "quadrants.png");
  Scene scene;
  add_asset(scene, import_asset(write_file(dir.path / "truck.gltf", quad_gltf("quadrants.png")), centimetres()));
  const double hfov = 1.2, height = 3.1;  // 3 m above the panels
  const uint32_t w = 96;
  CameraParams p;
  p.width = p.height = w;
  p.lens.hfov = hfov;
  p.sky = {0, 0, 0};
  p.lights.push_back(Light::directional({0, 0, -1}, {3, 3, 3}));
  const Frame f = test::render(scene, p, test::looking_down(height));
  const Channel& color = test::channel(f, "color");
  const double fpx = (w / 2.0) / std::tan(hfov / 2);
  int red = 0, green = 0, blue = 0, white = 0, sky = 0;
  for (uint32_t v = 0; v < w; ++v)
    for (uint32_t u = 0; u < w; ++u) {
      // Straight down from 3.1 m (tests/test_camera_texture.cpp's ground_hit), at z = 0.1.
      const double a = (u + 0.5 - w / 2.0) / fpx, b = (v + 0.5 - w / 2.0) / fpx;
      const double x = -b * 3.0, y = -a * 3.0;
      const double px = x, py = std::abs(y) - 0.6;  // in the panel's frame
      const Eigen::Vector3f c(color.at(u, v, 0), color.at(u, v, 1), color.at(u, v, 2));
      if (std::abs(px) > 0.52 || std::abs(py) > 0.52) {
        CHECK(c.norm() == 0.0f);  // beyond either panel: sky
        ++sky;
        continue;
      }
      if (std::abs(px) < 0.05 || std::abs(py) < 0.05 || std::abs(px) > 0.45 || std::abs(py) > 0.45) continue;
      // The file's image top-left (uv 0,0; red) is at glTF X = -50, Z = -50: SensorCL
      // panel y < 0 (glTF -X), x < 0 (glTF -Z). Top-right (green): y > 0, x < 0.
      // Bottom-left (blue): y < 0, x > 0. Bottom-right (white): y > 0, x > 0.
      const bool left = (y < 0 ? y + 0.6 : y - 0.6) < 0, near = px < 0;
      const float hi = c.maxCoeff();
      REQUIRE(hi > 0.05f);
      int dominant = 0;  // the channel that is hi while the others are under 5 % of it
      c.maxCoeff(&dominant);
      const bool pure = (c.array() < 0.05f * hi).count() == 2;
      if (near && left) {
        CHECK((pure && dominant == 0));
        ++red;
      } else if (near) {
        CHECK((pure && dominant == 1));
        ++green;
      } else if (left) {
        CHECK((pure && dominant == 2));
        ++blue;
      } else {
        CHECK(c.minCoeff() > 0.95f * hi);
        ++white;
      }
    }
  CAPTURE(red);
  CAPTURE(green);
  CAPTURE(blue);
  CAPTURE(white);
  CHECK(red > 50);
  CHECK(green > 50);
  CHECK(blue > 50);
  CHECK(white > 50);
  CHECK(sky > 500);
}

TEST_CASE("asset: embedded glTF textures load; a missing texture warns and keeps the colour; broken files are errors") {
  test::TempDir dir("asset-embedded");
  write_quadrant_png(dir.path / "q.png");
  std::ifstream png(dir.path / "q.png", std::ios::binary);
  const std::string png_bytes((std::istreambuf_iterator<char>(png)), std::istreambuf_iterator<char>());
  const Asset embedded =
      import_asset(write_file(dir.path / "e.gltf", quad_gltf("data:image/png;base64," + base64(png_bytes))));
  REQUIRE(embedded.meshes[0].materials[0].texture);
  CHECK(embedded.meshes[0].materials[0].texture->height == 16);

  const Asset missing = import_asset(write_file(dir.path / "m.gltf", quad_gltf("absent.png")));
  CHECK(!missing.meshes[0].materials[0].texture);
  CHECK(missing.meshes[0].triangles.size() == 2);
  // A texture in a format SensorCL does not decode (TGA) is skipped too; a corrupt PNG is an error.
  write_file(dir.path / "t.tga", std::string("\0\0\2\0\0\0\0\0\0\0\0\0\1\0\1\0\30\0\0\0\377", 21));
  CHECK(!import_asset(write_file(dir.path / "tga.gltf", quad_gltf("t.tga"))).meshes[0].materials[0].texture);
  write_file(dir.path / "broken.png", "\x89PNG\r\n\x1a\ngarbage");
  CHECK_THROWS_AS(import_asset(write_file(dir.path / "broken.gltf", quad_gltf("broken.png"))), Error);

  const std::string whole = quad_gltf("q.png");
  CHECK_THROWS_AS(import_asset(write_file(dir.path / "cut.gltf", whole.substr(0, whole.size() / 2))), Error);
  CHECK_THROWS_AS(import_asset(write_file(dir.path / "empty.glb", "")), Error);
  try {
    import_asset(write_file(dir.path / "junk.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": 7}"));
    FAIL("expected an Error");
  } catch (const Error& e) {
    CHECK(std::string(e.where()).find("junk.gltf") != std::string::npos);
  }
}

TEST_CASE("asset: a scenario object from a glTF file: import options, a class map, and every node attached to its body") {
  test::TempDir dir("asset-scenario");
  write_quadrant_png(dir.path / "quadrants.png");
  write_file(dir.path / "truck.gltf", quad_gltf("quadrants.png"));
  const auto scenario_with = [&](const std::string& mesh) {
    return write_file(dir.path / "s.json", R"({"sensorcl": 1, "scene": {"objects": [
      {"name": "truck", "class_id": 2, "body": "car", "pose": {"xyz_m": [1, 0, 0]}, "mesh": )" + mesh + R"(}]},
      "bodies": [{"name": "car", "type": "fixed", "pose": {"xyz_m": [10, 0, 0], "rpy_deg": [0, 0, 90]}}],
      "rig": {"sensors": []}})");
  };
  const auto s = load_scenario(scenario_with(
      R"({"file": "truck.gltf", "scale": 0.01, "class_ids": {"wheel": 9}, "lidar_reflectance": {"paint": 0.25}})"));
  REQUIRE(s->scene.instance_count() == 2);
  CHECK(s->scene.mesh_count() == 1);
  CHECK(s->scene.mesh_name(0) == "truck");
  CHECK(s->scene.instance(0).class_id == 2);  // "panel_left": no key, the object's class
  CHECK(s->scene.instance(1).class_id == 9);  // "wheel.001"
  CHECK(s->scene.mesh(0).materials[0].lidar_reflectance == 0.25f);
  REQUIRE(s->attachments.size() == 2);
  // Node offsets (0, -+0.6, 0.1) in the object, which sits 1 m ahead on the body.
  CHECK((s->attachments[0].offset.position - Eigen::Vector3d(1, -0.6, 0.1)).norm() < 1e-6);
  CHECK((s->attachments[1].offset.position - Eigen::Vector3d(1, 0.6, 0.1)).norm() < 1e-6);
  // Until a run places them on the body, instances stand at their offsets.
  const Eigen::Vector3f centre = s->scene.instance(1).object_to_world * Eigen::Vector3f(0, 0, 0);
  CHECK((centre - Eigen::Vector3f(1, 0.6f, 0.1f)).norm() < 1e-5f);

  const auto error_of = [&](const std::string& mesh) {
    try {
      load_scenario(scenario_with(mesh));
    } catch (const Error& e) {
      return std::string(e.where()) + " | " + e.reason();
    }
    return std::string("no error");
  };
  CHECK(error_of(R"({"file": "truck.gltf", "class_ids": {"wheel": -1}})").find("/class_ids/wheel") != std::string::npos);
  CHECK(error_of(R"({"file": "truck.gltf", "class_ids": [1]})").find("/class_ids") != std::string::npos);
  CHECK(error_of(R"({"file": "truck.gltf", "lidar_reflectance": {"paint": 2}})").find("/lidar_reflectance/paint") !=
        std::string::npos);
  CHECK(error_of(R"({"file": "truck.gltf", "up_axis": "y", "forward_axis": "-y"})").find("/forward_axis") !=
        std::string::npos);
  CHECK(error_of(R"({"file": "truck.gltf", "up_axis": "w"})").find("/up_axis") != std::string::npos);
  CHECK(error_of(R"({"file": "truck.gltf", "recentre": "middle"})").find("/recentre") != std::string::npos);
}

namespace {

// Points SENSORCL_IMPORTER at `program` while alive.
class ImporterOverride {
public:
  explicit ImporterOverride(const fs::path& program) {
    if (const char* old = std::getenv("SENSORCL_IMPORTER")) old_ = old;
    ::setenv("SENSORCL_IMPORTER", program.c_str(), 1);
  }
  ~ImporterOverride() {
    if (old_.empty()) ::unsetenv("SENSORCL_IMPORTER");
    else ::setenv("SENSORCL_IMPORTER", old_.c_str(), 1);
  }

private:
  std::string old_;
};

std::string import_error(const fs::path& file) {
  try {
    import_asset(file);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("asset: Assimp runs in the importer process: its crash, garbage or absence is an Error, and warnings reach the logger") {
  test::TempDir dir("asset-importer");
  const fs::path model = write_file(dir.path / "m.gltf", quad_gltf("absent.png"));
  std::vector<std::string> warnings;
  set_log_sink([&](LogLevel level, std::string_view text) {
    if (level == LogLevel::Warning) warnings.emplace_back(text);
  });
  CHECK(import_asset(model).meshes.size() == 1);
  set_log_sink(nullptr);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("absent.png not found") != std::string::npos);

  const auto script = [&](const std::string& name, const std::string& body) {
    const fs::path p = write_file(dir.path / name, "#!/bin/sh\n" + body + "\n");
    fs::permissions(p, fs::perms::owner_all);
    return p;
  };
  {
    ImporterOverride crash(script("crash.sh", "kill -SEGV $$"));
    const std::string e = import_error(model);
    CHECK(e.find("Assimp crashed reading the file") != std::string::npos);
    CHECK(e.find("m.gltf") != std::string::npos);
  }
  {
    ImporterOverride garbage(script("garbage.sh", "printf 'SCLASSET1 and then nonsense'"));
    CHECK(import_error(model).find("the importer's output is malformed") != std::string::npos);
  }
  {
    // A well-formed header (axes +x and +z, a unit of 1 m) whose first count claims more
    // than the bytes hold.
    ImporterOverride counts(script("counts.sh", "printf '\\011\\0\\0\\0\\0\\0\\0\\0SCLASSET1\\001\\0\\0\\0\\005\\0\\0\\0\\0\\0\\0\\0\\0\\0\\360\\077\\377\\377\\377\\377\\377\\377\\377\\177'"));
    CHECK(import_error(model).find("malformed: a count exceeds the data") != std::string::npos);
  }
  {
    ImporterOverride error(script("error.sh", "echo 'E some/where\tit broke' >&2; exit 1"));
    CHECK(import_error(model) == "some/where: it broke");
  }
  {
    ImporterOverride missing(dir.path / "no-such-importer");
    CHECK(import_error(model).find("SENSORCL_IMPORTER is not an executable") != std::string::npos);
  }
  {
    // A stuck importer is stopped at the timeout (exec, so that the kill reaches the sleep).
    ImporterOverride stuck(script("stuck.sh", "exec sleep 30"));
    ImportOptions quick;
    quick.timeout_s = 0.3;
    const auto start = std::chrono::steady_clock::now();
    try {
      import_asset(model, quick);
      FAIL("expected an Error");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("did not finish reading the file in 0.3 s") != std::string::npos);
    }
    CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(10));
  }
  // OBJ, PLY, STL and OFF never need the importer.
  ImporterOverride missing(dir.path / "no-such-importer");
  CHECK(import_asset(write_file(dir.path / "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).meshes.size() == 1);
}

TEST_CASE("asset: an FBX file's unit (UnitScaleFactor) and axes (UpAxis, FrontAxis) are applied unless asked otherwise") {
  test::TempDir dir("asset-fbx");
  // Inches (2.54 cm per unit), Z up, front facing -Y (3ds Max's convention): a right triangle
  // with legs 100 along x and 50 along y.
  const fs::path file = write_file(dir.path / "tri.fbx", R"(; FBX 7.4.0 project file
FBXHeaderExtension:  {
	FBXHeaderVersion: 1003
	FBXVersion: 7400
}
GlobalSettings:  {
	Version: 1000
	Properties70:  {
		P: "UpAxis", "int", "Integer", "",2
		P: "UpAxisSign", "int", "Integer", "",1
		P: "FrontAxis", "int", "Integer", "",1
		P: "FrontAxisSign", "int", "Integer", "",-1
		P: "CoordAxis", "int", "Integer", "",0
		P: "CoordAxisSign", "int", "Integer", "",1
		P: "UnitScaleFactor", "double", "Number", "",2.54
	}
}
Objects:  {
	Geometry: 1000, "Geometry::tri", "Mesh" {
		Vertices: *9 {
			a: 0,0,0,100,0,0,0,50,0
		}
		PolygonVertexIndex: *3 {
			a: 0,1,-3
		}
	}
	Model: 2000, "Model::tri", "Mesh" {
		Version: 232
	}
}
Connections:  {
	C: "OO",2000,0
	C: "OO",1000,2000
}
)");
  const Mesh m = import_asset(file).flatten();
  REQUIRE(m.positions.size() == 3);
  // File (x, y, z) -> SensorCL (-y, x, z) (forward -y becomes +x), times 0.0254 m per unit.
  CHECK(m.positions[0].norm() < 1e-6f);
  CHECK((m.positions[1] - Eigen::Vector3f(0, 2.54f, 0)).norm() < 1e-5f);
  CHECK((m.positions[2] - Eigen::Vector3f(-1.27f, 0, 0)).norm() < 1e-5f);
  ImportOptions raw;
  raw.file_units = false;
  raw.up = Axis::pos_z;
  raw.forward = Axis::pos_x;
  const Mesh r = import_asset(file, raw).flatten();
  CHECK((r.positions[1] - Eigen::Vector3f(100, 0, 0)).norm() < 1e-4f);
  CHECK((r.positions[2] - Eigen::Vector3f(0, 50, 0)).norm() < 1e-4f);
}

TEST_CASE("asset: mirrored and non-uniformly scaled nodes are baked with their faces still facing out; hidden nodes are left out") {
  test::TempDir dir("asset-mirror");
  write_quadrant_png(dir.path / "q.png");
  // The left node mirrors glTF X and stretches glTF Z (SensorCL x) twice.
  const Asset a = import_asset(write_file(dir.path / "m.gltf", quad_gltf("q.png", R"(, "scale": [-1, 1, 2])")), centimetres());
  REQUIRE(a.instances.size() == 2);
  CHECK(a.meshes.size() == 2);  // the right node's copy (uniform 0.01) and the left node's
  for (const AssetInstance& inst : a.instances) {
    const Mesh& m = a.meshes[inst.mesh];
    const Eigen::Matrix3f r = inst.object_to_asset.linear();
    CHECK((r.transpose() * r - Eigen::Matrix3f::Identity()).norm() < 1e-5f);  // rigid
    for (const auto& t : m.triangles) {
      const Eigen::Vector3f p0 = inst.object_to_asset * m.positions[t[0]], p1 = inst.object_to_asset * m.positions[t[1]],
                            p2 = inst.object_to_asset * m.positions[t[2]];
      CHECK((p1 - p0).cross(p2 - p0).z() > 0);  // faces up, as the file's quad does (+Y)
    }
  }
  Eigen::AlignedBox3f left;
  for (const auto& p : a.meshes[a.instances[0].mesh].positions) left.extend(a.instances[0].object_to_asset * p);
  CHECK((left.min() - Eigen::Vector3f(-1, -1.1f, 0.1f)).norm() < 1e-5f);
  CHECK((left.max() - Eigen::Vector3f(1, -0.1f, 0.1f)).norm() < 1e-5f);
  // A zero scale hides a node: it is left out with a warning.
  const Asset hidden =
      import_asset(write_file(dir.path / "h.gltf", quad_gltf("q.png", R"(, "scale": [0, 0, 0])")), centimetres());
  REQUIRE(hidden.instances.size() == 1);
  CHECK(hidden.instances[0].name == "truck/wheel.001");
}
