// Camera albedo from vertex colours and textures (kernels/surface.h), and the
// OBJ/MTL/PNG/JPEG loading that feeds it (scene/mesh_io.hpp).
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "tests/camera_support.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

double srgb_to_linear(int byte) {
  const double c = byte / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// Pinhole looking straight down from `height` (test::looking_down): pixel
// point (px, py) of a w x w image with horizontal FOV hfov hits z = 0 at
// world (x, y), analytically: sensor direction (1, -a, -b), a = (px - w/2) / f,
// b = (py - w/2) / f, f = (w/2) / tan(hfov/2); sensor z is world +x, y is +y.
Eigen::Vector2d ground_hit(double px, double py, uint32_t w, double hfov, double height) {
  const double f = (w / 2.0) / std::tan(hfov / 2);
  const double a = (px - w / 2.0) / f, b = (py - w / 2.0) / f;
  return {-b * height, -a * height};
}

// Barycentric weights of q in the 2-D triangle (p0, p1, p2).
Eigen::Vector3d barycentric(const Eigen::Vector2d& q, const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
                            const Eigen::Vector2d& p2) {
  const auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  const double area = cross(p1 - p0, p2 - p0);
  const double w1 = cross(q - p0, p2 - p0) / area, w2 = cross(p1 - p0, q - p0) / area;
  return {1 - w1 - w2, w1, w2};
}

}  // namespace

TEST_CASE("camera: vertex colours are interpolated with the hit barycentrics and multiply albedo cos E") {
  // Quad corners red, green, blue, white; triangles (0, 1, 2) below the
  // diagonal y = x and (0, 2, 3) above it.
  Mesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  quad.colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  const Eigen::Vector3f albedo(0.8f, 0.6f, 0.5f);
  quad.materials[0].albedo = albedo;
  Scene scene;
  scene.add_instance(scene.add_mesh(quad, "quad"));
  const double theta = 0.5, hfov = 0.8, height = 3.0;
  const Eigen::Vector3d E(2.0, 3.0, 4.0);
  CameraParams p;
  p.width = p.height = 32;
  p.lens.hfov = hfov;
  p.sky = {0, 0, 0};
  p.lights.push_back(Light::directional({std::sin(theta), 0, -std::cos(theta)}, E));
  const Frame f = test::render(scene, p, test::looking_down(height));
  const Channel& color = test::channel(f, "color");
  std::vector<Eigen::Vector2d> corner;
  for (const auto& v : quad.positions) corner.push_back(v.head<2>().cast<double>());
  int checked = 0;
  for (uint32_t v = 0; v < 32; ++v)
    for (uint32_t u = 0; u < 32; ++u) {
      const Eigen::Vector2d q = ground_hit(u + 0.5, v + 0.5, 32, hfov, height);
      if (std::abs(q.x()) > 0.99 || std::abs(q.y()) > 0.99) {
        if (std::abs(q.x()) > 1.01 || std::abs(q.y()) > 1.01) CHECK(color.at(u, v, 0) == 0.0f);  // sky
        continue;
      }
      if (std::abs(q.y() - q.x()) < 1e-3) continue;  // on the shared diagonal
      const bool lower = q.y() < q.x();
      const std::array<uint32_t, 3> t = lower ? quad.triangles[0] : quad.triangles[1];
      const Eigen::Vector3d w = barycentric(q, corner[t[0]], corner[t[1]], corner[t[2]]);
      for (int c = 0; c < 3; ++c) {
        double interp = 0;
        for (int k = 0; k < 3; ++k) interp += w[k] * quad.colors[t[size_t(k)]][c];
        const double expected = interp * albedo[c] * std::cos(theta) * E[c];
        CHECK(color.at(u, v, c) == doctest::Approx(expected).epsilon(1e-4));
      }
      ++checked;
    }
  CHECK(checked > 400);
}

TEST_CASE("camera: a textured OBJ plane reads Kd times the bilinear sRGB-decoded texel at the analytic uv") {
  // A 4 x 2 texture with a different colour in every texel (checkerboard in blue).
  const uint32_t tw = 4, th = 2;
  std::vector<uint8_t> bytes;
  for (uint32_t y = 0; y < th; ++y)
    for (uint32_t x = 0; x < tw; ++x) {
      bytes.push_back(uint8_t(20 + 60 * x));
      bytes.push_back(uint8_t(50 + 150 * y));
      bytes.push_back((x + y) % 2 ? 230 : 10);
    }
  test::TempDir dir("sensorcl-texture");
  write_png(dir / "checker.png", bytes, tw, th, 3);
  write_text(dir / "plane.mtl", "# a material\nnewmtl checker\nKd 0.5 0.8 1.0\nKs 1 1 1\nmap_Kd checker.png\n");
  // u repeats twice across the plane, v one and a half times: wrap addressing.
  write_text(dir / "plane.obj",
             "mtllib plane.mtl\n"
             "v -2 -2 0\nv 2 -2 0\nv 2 2 0\nv -2 2 0\n"
             "vt 0 0\nvt 2 0\nvt 2 1.5\nvt 0 1.5\n"
             "usemtl checker\n"
             "f 1/1 2/2 3/3 4/4\n");
  const Mesh mesh = load_mesh(dir / "plane.obj");
  REQUIRE(mesh.texcoords.size() == 2);
  REQUIRE(mesh.materials.size() == 1);
  REQUIRE(mesh.materials[0].texture);
  CHECK(mesh.materials[0].name == "checker");
  CHECK(mesh.materials[0].texture->width == tw);
  CHECK(mesh.materials[0].texture->height == th);
  Scene scene;
  scene.add_instance(scene.add_mesh(mesh, "plane"));
  const double hfov = 1.0, height = 3.0;
  CameraParams p;
  p.width = p.height = 40;
  p.lens.hfov = hfov;
  p.ambient = {1, 1, 1};
  const Frame f = test::render(scene, p, test::looking_down(height));
  const Channel& color = test::channel(f, "color");
  const double kd[3] = {0.5, 0.8, 1.0};
  const auto texel = [&](int x, int y, int c) {
    x = ((x % int(tw)) + int(tw)) % int(tw);
    y = ((y % int(th)) + int(th)) % int(th);
    return srgb_to_linear(bytes[(size_t(y) * tw + size_t(x)) * 3 + size_t(c)]);
  };
  for (uint32_t v = 0; v < 40; ++v)
    for (uint32_t u = 0; u < 40; ++u) {
      const Eigen::Vector2d q = ground_hit(u + 0.5, v + 0.5, 40, hfov, height);
      const double tu = (q.x() + 2) / 4 * 2, tv = (q.y() + 2) / 4 * 1.5;
      // Bilinear between texel centres; image row 0 is at the top (v = 1).
      const double x = (tu - std::floor(tu)) * tw - 0.5, y = (1 - (tv - std::floor(tv))) * th - 0.5;
      const double x0 = std::floor(x), y0 = std::floor(y), fx = x - x0, fy = y - y0;
      for (int c = 0; c < 3; ++c) {
        const int ix = int(x0), iy = int(y0);
        const double top = texel(ix, iy, c) * (1 - fx) + texel(ix + 1, iy, c) * fx;
        const double bottom = texel(ix, iy + 1, c) * (1 - fx) + texel(ix + 1, iy + 1, c) * fx;
        const double expected = kd[c] * (top * (1 - fy) + bottom * fy);
        CHECK(color.at(u, v, c) == doctest::Approx(expected).epsilon(2e-4));
      }
    }
  // At a texel centre the pixel is that texel alone: texel (1, 0) of the first
  // repeat is at u = 0.375, v = 0.75, i.e. x = -0.5, y = 0.
  Scene one;
  one.add_instance(one.add_mesh(mesh, "plane"));
  CameraParams centre = p;
  centre.width = centre.height = 1;
  centre.lens.hfov = 0.01;
  Pose pose = test::looking_down(height);
  pose.position.x() = 0.375 / 2 * 4 - 2;  // world x of u = 0.375
  pose.position.y() = 0.75 / 1.5 * 4 - 2;  // world y of v = 0.75
  const Frame g = test::render(one, centre, pose);
  const Channel& c1 = test::channel(g, "color");
  for (int c = 0; c < 3; ++c) CHECK(c1.at(0, 0, c) == doctest::Approx(kd[c] * texel(1, 0, c)).epsilon(1e-4));
}

TEST_CASE("mesh io: textures decode PNG and JPEG as sRGB to linear; bad texture files name themselves") {
  test::TempDir dir("sensorcl-texture");
  write_png(dir / "grey.png", {128, 64, 255, 0, 10, 200}, 2, 1, 3);
  const Texture t = load_texture(dir / "grey.png");
  CHECK(t.width == 2);
  CHECK(t.height == 1);
  REQUIRE(t.rgb.size() == 6);
  const int expected[6] = {128, 64, 255, 0, 10, 200};
  for (int i = 0; i < 6; ++i) CHECK(t.rgb[size_t(i)] == doctest::Approx(srgb_to_linear(expected[i])).epsilon(1e-6));
  // A gray + alpha PNG: gray expanded, alpha dropped (not composited).
  write_png(dir / "ga.png", {100, 0}, 1, 1, 2);
  const Texture ga = load_texture(dir / "ga.png");
  for (float c : ga.rgb) CHECK(c == doctest::Approx(srgb_to_linear(100)).epsilon(1e-6));

  const auto message = [](const fs::path& path) {
    try {
      (void)load_texture(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message(dir / "absent.png").find("absent.png") != std::string::npos);
  // A PNG cut in half, and a file that is neither PNG nor JPEG.
  std::ifstream in(dir / "grey.png", std::ios::binary);
  std::string png((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  write_text(dir / "cut.png", png.substr(0, png.size() / 2));
  CHECK(message(dir / "cut.png").find("cut.png") != std::string::npos);
  write_text(dir / "noise.png", "\x89PNG\r\n\x1a\n this is not a PNG at all");
  CHECK(message(dir / "noise.png").find("noise.png") != std::string::npos);
  write_text(dir / "text.jpg", "hello");
  CHECK(message(dir / "text.jpg").find("text.jpg") != std::string::npos);
  write_text(dir / "bad.jpg", "\xFF\xD8\xFF\xE0 truncated jpeg");
  CHECK(message(dir / "bad.jpg").find("bad.jpg") != std::string::npos);
}

TEST_CASE("mesh io: OBJ materials - a missing texture warns, a corrupt one, a malformed MTL and bad references are errors") {
  test::TempDir dir("sensorcl-mtl");
  const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";
  const auto error_of = [](const fs::path& obj) {
    try {
      (void)load_mesh(obj);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // map_Kd names a file that is not there: a warning, and the material keeps its colour.
  write_text(dir / "a.mtl", "newmtl m\nKd 0.2 0.4 0.6\nmap_Kd wood_missing.png\n");
  write_text(dir / "a.obj", "mtllib a.mtl\n" + quad + "usemtl m\nf 1/1 2/2 3/3 4/4\n");
  std::vector<std::string> warnings;
  set_log_sink([&](LogLevel level, std::string_view text) {
    if (level == LogLevel::Warning) warnings.emplace_back(text);
  });
  const Mesh untextured = load_mesh(dir / "a.obj");
  set_log_sink(nullptr);
  CHECK(!untextured.materials.at(0).texture);
  CHECK(untextured.materials.at(0).albedo.isApprox(Eigen::Vector3f(0.2f, 0.4f, 0.6f)));
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("wood_missing.png") != std::string::npos);
  // map_Kd names a corrupt PNG.
  write_text(dir / "broken.png", "\x89PNG\r\n\x1a\ngarbage");
  write_text(dir / "b.mtl", "newmtl m\nKd 1 1 1\nmap_Kd broken.png\n");
  write_text(dir / "b.obj", "mtllib b.mtl\n" + quad + "usemtl m\nf 1/1 2/2 3/3 4/4\n");
  CHECK(error_of(dir / "b.obj").find("broken.png") != std::string::npos);
  // Malformed MTL statements name the MTL file and the line.
  write_text(dir / "c.mtl", "newmtl m\n\nKd 1 x 1\n");
  write_text(dir / "c.obj", "mtllib c.mtl\n" + quad + "usemtl m\nf 1 2 3\n");
  const std::string c = error_of(dir / "c.obj");
  CHECK(c.find("c.mtl") != std::string::npos);
  CHECK(c.find("line 3") != std::string::npos);
  write_text(dir / "d.mtl", "Kd 1 1 1\n");
  write_text(dir / "d.obj", "mtllib d.mtl\n" + quad + "usemtl m\nf 1 2 3\n");
  CHECK(error_of(dir / "d.obj").find("line 1") != std::string::npos);
  write_text(dir / "e.mtl", "newmtl m\nmap_Kd -s 2 2 1 checker.png\n");
  write_text(dir / "e.obj", "mtllib e.mtl\n" + quad + "usemtl m\nf 1 2 3\n");
  CHECK(error_of(dir / "e.obj").find("not supported") != std::string::npos);
  // Bad texture coordinate references in the OBJ name the OBJ file and line.
  write_text(dir / "f.obj", quad + "f 1/1 2/9 3/3\n");
  const std::string fo = error_of(dir / "f.obj");
  CHECK(fo.find("f.obj") != std::string::npos);
  CHECK(fo.find("line 9") != std::string::npos);
  write_text(dir / "g.obj", quad + "f 1/x 2/2 3/3\n");
  CHECK(error_of(dir / "g.obj").find("line 9") != std::string::npos);
  write_text(dir / "h.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 nan\nf 1/1 2/1 3/1\n");
  CHECK(error_of(dir / "h.obj").find("line 4") != std::string::npos);

  // usemtl of a name no library defines: a default material of that name.
  // Faces before the first usemtl get the default material 0.
  write_text(dir / "k.mtl", "newmtl red\nKd 1 0 0\n");
  write_text(dir / "k.obj", "mtllib k.mtl\n" + quad + "f 1 2 3\nusemtl nowhere\nf 1 3 4\nusemtl red\nf 2 3 4\n");
  const Mesh k = load_mesh(dir / "k.obj");
  REQUIRE(k.materials.size() == 3);
  CHECK(k.materials[0].name == "default");
  CHECK(k.materials[1].name == "nowhere");
  CHECK(k.materials[1].albedo == Material{}.albedo);
  CHECK(k.materials[2].name == "red");
  CHECK(k.materials[2].albedo == Eigen::Vector3f(1, 0, 0));
  CHECK(k.face_materials == std::vector<uint32_t>{0, 1, 2});
  CHECK(k.texcoords.empty());
  // Per-corner texture coordinates, fan-triangulated like the faces; corners
  // without vt read (0, 0).
  write_text(dir / "m.obj", quad + "f 1/4 2/3 3/2 4/1\nf 1 2 3\n");
  const Mesh m = load_mesh(dir / "m.obj");
  REQUIRE(m.texcoords.size() == 3);
  CHECK(m.texcoords[0][0] == Eigen::Vector2f(0, 1));
  CHECK(m.texcoords[0][1] == Eigen::Vector2f(1, 1));
  CHECK(m.texcoords[0][2] == Eigen::Vector2f(1, 0));
  CHECK(m.texcoords[1][2] == Eigen::Vector2f(0, 0));
  CHECK(m.texcoords[1][0] == Eigen::Vector2f(0, 1));
  CHECK(m.texcoords[2][1] == Eigen::Vector2f(0, 0));
}
