#include "sensorcl/scene/procedural.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Geometry>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

constexpr float kPi = 3.14159265358979323846f;

// splitmix64 finaliser: a well-mixed 64-bit hash, identical on every platform.
uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Counter-based random stream over splitmix64: its output depends only on the
// seed, unlike std:: distributions whose algorithms vary between libraries.
struct HashRng {
  uint64_t state;
  uint64_t next() { return splitmix64(state++); }
  // Top 24 bits -> [0, 1) exactly representable in float.
  float uniform() { return static_cast<float>(next() >> 40) * 0x1.0p-24f; }
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
};

void require(bool ok, const std::string& what, const char* where) {
  if (!ok) throw Error(what, where);
}

bool positive_finite(float v) { return std::isfinite(v) && v > 0.0f; }

uint32_t add_vertex(Mesh& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  m.positions.push_back(p);
  m.normals.push_back(n);
  return static_cast<uint32_t>(m.positions.size() - 1);
}

void add_triangle(Mesh& m, uint32_t a, uint32_t b, uint32_t c) { m.triangles.push_back({a, b, c}); }

// A mesh with no vertices yet and the single default material, so builders
// can push vertices/normals in lockstep.
Mesh empty_mesh() {
  Mesh m;
  m.materials = {Material{}};
  return m;
}

Eigen::Vector3f on_circle(float radius, float angle, float z) {
  return {radius * std::cos(angle), radius * std::sin(angle), z};
}

// Fan closing a ring at height z; `up` picks which side the disc faces, and
// so the winding. The ring gets its own vertices so the normal is flat.
void add_disc(Mesh& m, float radius, float z, int segments, bool up) {
  const Eigen::Vector3f n(0.0f, 0.0f, up ? 1.0f : -1.0f);
  const uint32_t centre = add_vertex(m, {0.0f, 0.0f, z}, n);
  for (int j = 0; j < segments; ++j)
    add_vertex(m, on_circle(radius, 2.0f * kPi * j / segments, z), n);
  for (int j = 0; j < segments; ++j) {
    const uint32_t a = centre + 1 + j, b = centre + 1 + (j + 1) % segments;
    if (up) add_triangle(m, centre, a, b);  // counter-clockwise seen from +z
    else add_triangle(m, centre, b, a);
  }
}

// ---- Heightfield grid -------------------------------------------------------

void validate_grid(const std::vector<float>& heights, int nx, int ny, float size_x, float size_y,
                   const char* where) {
  require(nx >= 2 && ny >= 2, "grid needs at least 2x2 vertices, got " + std::to_string(nx) + "x" +
                                  std::to_string(ny), where);
  require(positive_finite(size_x) && positive_finite(size_y), "grid size must be positive and finite",
          where);
  require(static_cast<uint64_t>(nx) * static_cast<uint64_t>(ny) < (1ull << 32),
          "grid has more vertices than 32-bit indices address", where);
  require(heights.size() == static_cast<size_t>(nx) * static_cast<size_t>(ny),
          "heights has " + std::to_string(heights.size()) + " values, expected nx*ny = " +
              std::to_string(static_cast<size_t>(nx) * static_cast<size_t>(ny)),
          where);
  for (float h : heights) require(std::isfinite(h), "a height is not finite", where);
}

// Coordinate of grid line i of n spanning [-size/2, size/2]; shared by the
// mesh and the terrain sampler so both see the same vertex positions.
float grid_coord(int i, int n, float size) { return -0.5f * size + size * static_cast<float>(i) / (n - 1); }

// Slope of heights along one axis by central differences, one-sided at the border.
float slope(const std::vector<float>& h, int i, int n, size_t index, size_t stride, float step) {
  const size_t lo = i > 0 ? index - stride : index;
  const size_t hi = i < n - 1 ? index + stride : index;
  const int span = (i > 0) + (i < n - 1);
  return (h[hi] - h[lo]) / (span * step);
}

void add_grid_vertices(Mesh& m, const std::vector<float>& h, int nx, int ny, float sx, float sy) {
  const float dx = sx / (nx - 1), dy = sy / (ny - 1);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const size_t k = static_cast<size_t>(j) * nx + i;
      const float gx = slope(h, i, nx, k, 1, dx), gy = slope(h, j, ny, k, nx, dy);
      add_vertex(m, {grid_coord(i, nx, sx), grid_coord(j, ny, sy), h[k]},
                 Eigen::Vector3f(-gx, -gy, 1.0f).normalized());
    }
}

// Two triangles per cell, split along (i,j)-(i+1,j+1); ReferenceSceneInfo::
// ground_height relies on this diagonal.
void add_grid_triangles(Mesh& m, int nx, int ny) {
  m.triangles.reserve(2 * static_cast<size_t>(nx - 1) * (ny - 1));
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const uint32_t v00 = j * nx + i, v10 = v00 + 1, v01 = v00 + nx, v11 = v01 + 1;
      add_triangle(m, v00, v10, v11);
      add_triangle(m, v00, v11, v01);
    }
}

// ---- Terrain noise ----------------------------------------------------------

struct Octave {
  double wavelength;  // metres between lattice points
  double amplitude;   // metres, lattice values are in [-amplitude, amplitude]
};
constexpr std::array<Octave, 4> kTerrainOctaves{{{64.0, 3.0}, {32.0, 1.5}, {16.0, 0.7}, {8.0, 0.3}}};

double lattice_value(int64_t ix, int64_t iy, uint64_t key) {
  const uint64_t h = splitmix64(splitmix64(key + static_cast<uint64_t>(ix)) + static_cast<uint64_t>(iy));
  return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;  // [-1, 1)
}

// Quintic fade: zero first and second derivative at lattice points, so the
// terrain has no creases along lattice lines.
double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

double value_noise(double x, double y, uint64_t key) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double u = fade(x - fx), v = fade(y - fy);
  const double a = lattice_value(ix, iy, key), b = lattice_value(ix + 1, iy, key);
  const double c = lattice_value(ix, iy + 1, key), d = lattice_value(ix + 1, iy + 1, key);
  return (a + (b - a) * u) + ((c + (d - c) * u) - (a + (b - a) * u)) * v;
}

// ---- Reference scene --------------------------------------------------------

struct TreeShape {
  const char* name;
  float trunk_radius, trunk_height;
  bool conifer;          // cone canopy; otherwise a sphere
  float canopy_radius;
  float canopy_height;   // cone height (conifers only)
  float canopy_z;        // cone base or sphere centre
};
// Trunks reach into the canopy so no gap shows between them.
constexpr std::array<TreeShape, 4> kTreeShapes{{
    {"tree_spruce", 0.15f, 2.5f, true, 1.6f, 5.5f, 1.5f},
    {"tree_fir_tall", 0.22f, 3.5f, true, 2.2f, 9.0f, 2.5f},
    {"tree_oak", 0.28f, 3.4f, false, 2.6f, 0.0f, 4.8f},
    {"tree_birch_small", 0.12f, 2.2f, false, 1.3f, 0.0f, 2.9f},
}};
constexpr float kTreeScaleMin = 0.85f, kTreeScaleMax = 1.15f;
constexpr float kTreeMargin = 4.0f;    // keeps canopies (<= 3 m radius) inside the square
constexpr float kTreeSpacing = 4.0f;   // minimum trunk distance, so canopies rarely merge
constexpr float kTrunkSink = 0.15f;    // below the lowest ground point under the trunk

Material ground_material() { return {"ground", {0.35f, 0.3f, 0.2f}, 0.25f, nullptr}; }
Material bark_material() { return {"bark", {0.25f, 0.16f, 0.09f}, 0.3f, nullptr}; }
Material foliage_material() { return {"foliage", {0.1f, 0.35f, 0.08f}, 0.45f, nullptr}; }

void translate(Mesh& m, const Eigen::Vector3f& offset) {
  for (auto& p : m.positions) p += offset;
}

// Trunk (material 0, bark) plus canopy (material 1, foliage) as one mesh.
Mesh make_tree(const TreeShape& s) {
  Mesh tree = make_cylinder(s.trunk_radius, s.trunk_height, 12, true);
  tree.materials = {bark_material()};
  Mesh canopy = s.conifer ? make_cone(s.canopy_radius, s.canopy_height, 20)
                          : make_uv_sphere(s.canopy_radius, 16, 10);
  translate(canopy, {0.0f, 0.0f, s.canopy_z});
  canopy.materials = {foliage_material()};
  tree.append(canopy);
  return tree;
}

// Lowest ground under the trunk's footprint (centre and 8 rim points), so a
// trunk sunk below it never floats on a slope.
float footprint_min(const ReferenceSceneInfo& info, float x, float y, float radius) {
  float lowest = info.ground_height(x, y);
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3f rim = on_circle(radius, 2.0f * kPi * k / 8, 0.0f);
    lowest = std::min(lowest, info.ground_height(x + rim.x(), y + rim.y()));
  }
  return lowest;
}

// Random trunk position at least kTreeSpacing from the others. Rejection
// sampling with a bounded number of tries keeps it deterministic and total.
Eigen::Vector2f pick_position(HashRng& rng, const std::vector<Eigen::Vector2f>& taken, float half) {
  Eigen::Vector2f p;
  for (int attempt = 0; attempt < 64; ++attempt) {
    p = {rng.uniform(-half, half), rng.uniform(-half, half)};
    const bool free = std::none_of(taken.begin(), taken.end(), [&](const Eigen::Vector2f& q) {
      return (p - q).squaredNorm() < kTreeSpacing * kTreeSpacing;
    });
    if (free) break;
  }
  return p;
}

void add_terrain(Scene& scene, ReferenceSceneInfo& info, uint64_t seed) {
  info.grid_nx = info.grid_ny = kReferenceTerrainQuads + 1;
  info.heights = terrain_heights(info.grid_nx, info.grid_ny, info.size_x, info.size_y, seed);
  Mesh terrain = make_heightfield(info.heights, info.grid_nx, info.grid_ny, info.size_x, info.size_y);
  terrain.materials = {ground_material()};
  info.terrain_triangles = terrain.triangle_count();
  info.terrain_mesh = scene.add_mesh(std::move(terrain), "terrain");
  info.terrain_instance = scene.add_instance(info.terrain_mesh, Eigen::Affine3f::Identity(), 1, 1);
}

void add_trees(Scene& scene, ReferenceSceneInfo& info, uint64_t seed) {
  std::vector<size_t> mesh_triangles;
  for (const TreeShape& s : kTreeShapes) {
    Mesh tree = make_tree(s);
    mesh_triangles.push_back(tree.triangle_count());
    info.tree_meshes.push_back(scene.add_mesh(std::move(tree), s.name));
  }
  // Separate stream from the terrain's so the two stay independent.
  HashRng rng{splitmix64(seed ^ 0x7EE5'0000'0000'0001ull)};
  const float half = 0.5f * std::min(info.size_x, info.size_y) - kTreeMargin;
  std::vector<Eigen::Vector2f> taken;
  for (int i = 0; i < kReferenceTreeCount; ++i) {
    const Eigen::Vector2f p = pick_position(rng, taken, half);
    taken.push_back(p);
    const size_t shape = rng.next() % kTreeShapes.size();
    const float yaw = rng.uniform(0.0f, 2.0f * kPi);
    const float scale = rng.uniform(kTreeScaleMin, kTreeScaleMax);
    const float z = footprint_min(info, p.x(), p.y(), kTreeShapes[shape].trunk_radius * scale) - kTrunkSink;
    const Eigen::Affine3f to_world = Eigen::Translation3f(p.x(), p.y(), z) *
                                     Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()) * Eigen::Scaling(scale);
    info.tree_instances.push_back(scene.add_instance(info.tree_meshes[shape], to_world, 100 + i, 2));
    info.tree_triangles += mesh_triangles[shape];
  }
}

}  // namespace

// ---- Primitives ---------------------------------------------------------------

Mesh make_plane(float size_x, float size_y, int segments_x, int segments_y) {
  require(segments_x >= 1 && segments_y >= 1, "segments must be at least 1", "make_plane");
  require(positive_finite(size_x) && positive_finite(size_y), "size must be positive and finite",
          "make_plane");
  const int nx = segments_x + 1, ny = segments_y + 1;
  return make_heightfield(std::vector<float>(static_cast<size_t>(nx) * ny, 0.0f), nx, ny, size_x, size_y);
}

Mesh make_box(const Eigen::Vector3f& half_extents) {
  require(half_extents.allFinite() && (half_extents.array() > 0.0f).all(),
          "half extents must be positive and finite", "make_box");
  Mesh m = empty_mesh();
  const Eigen::Vector3f e = half_extents;
  const Eigen::Vector3f x = Eigen::Vector3f::UnitX() * e.x(), y = Eigen::Vector3f::UnitY() * e.y(),
                        z = Eigen::Vector3f::UnitZ() * e.z();
  // Per face: half-axes (u, v) with u x v along the outward normal, which
  // makes the quad (-u-v, +u-v, +u+v, -u+v) counter-clockwise from outside.
  const std::array<std::array<Eigen::Vector3f, 2>, 6> faces{{
      {y, z}, {z, y}, {z, x}, {x, z}, {x, y}, {y, x}}};
  for (const auto& [u, v] : faces) {
    const Eigen::Vector3f n = u.cross(v).normalized();
    const Eigen::Vector3f c = n.cwiseProduct(e);  // face centre
    const uint32_t b = add_vertex(m, c - u - v, n);
    add_vertex(m, c + u - v, n);
    add_vertex(m, c + u + v, n);
    add_vertex(m, c - u + v, n);
    add_triangle(m, b, b + 1, b + 2);
    add_triangle(m, b, b + 2, b + 3);
  }
  return m;
}

Mesh make_uv_sphere(float radius, int segments, int rings) {
  require(positive_finite(radius), "radius must be positive and finite", "make_uv_sphere");
  require(segments >= 3 && rings >= 2, "needs segments >= 3 and rings >= 2", "make_uv_sphere");
  Mesh m = empty_mesh();
  const uint32_t north = add_vertex(m, {0.0f, 0.0f, radius}, Eigen::Vector3f::UnitZ());
  // Interior rings 1 .. rings-1, top to bottom; vertex (k, j) is at
  // 1 + (k-1) * segments + j.
  for (int k = 1; k < rings; ++k) {
    const float theta = kPi * k / rings;
    for (int j = 0; j < segments; ++j) {
      const Eigen::Vector3f n = on_circle(std::sin(theta), 2.0f * kPi * j / segments, std::cos(theta));
      add_vertex(m, radius * n, n);
    }
  }
  const uint32_t south = add_vertex(m, {0.0f, 0.0f, -radius}, -Eigen::Vector3f::UnitZ());
  auto at = [&](int k, int j) { return static_cast<uint32_t>(1 + (k - 1) * segments + j % segments); };
  for (int j = 0; j < segments; ++j) add_triangle(m, north, at(1, j), at(1, j + 1));
  for (int k = 1; k + 1 < rings; ++k)
    for (int j = 0; j < segments; ++j) {
      add_triangle(m, at(k, j), at(k + 1, j), at(k + 1, j + 1));
      add_triangle(m, at(k, j), at(k + 1, j + 1), at(k, j + 1));
    }
  for (int j = 0; j < segments; ++j) add_triangle(m, south, at(rings - 1, j + 1), at(rings - 1, j));
  return m;
}

Mesh make_cylinder(float radius, float height, int segments, bool caps) {
  require(positive_finite(radius) && positive_finite(height), "radius and height must be positive and finite",
          "make_cylinder");
  require(segments >= 3, "needs segments >= 3", "make_cylinder");
  Mesh m = empty_mesh();
  // Side: vertex 2j at the bottom, 2j+1 at the top of direction j.
  for (int j = 0; j < segments; ++j) {
    const float a = 2.0f * kPi * j / segments;
    const Eigen::Vector3f n = on_circle(1.0f, a, 0.0f);
    add_vertex(m, on_circle(radius, a, 0.0f), n);
    add_vertex(m, on_circle(radius, a, height), n);
  }
  for (int j = 0; j < segments; ++j) {
    const uint32_t b0 = 2 * j, t0 = b0 + 1, b1 = 2 * ((j + 1) % segments), t1 = b1 + 1;
    add_triangle(m, b0, b1, t1);
    add_triangle(m, b0, t1, t0);
  }
  if (caps) {
    add_disc(m, radius, 0.0f, segments, false);
    add_disc(m, radius, height, segments, true);
  }
  return m;
}

Mesh make_cone(float radius, float height, int segments) {
  require(positive_finite(radius) && positive_finite(height), "radius and height must be positive and finite",
          "make_cone");
  require(segments >= 3, "needs segments >= 3", "make_cone");
  Mesh m = empty_mesh();
  // Slant normal of direction a: perpendicular to the side line (r, -h) in
  // the (radial, z) plane, i.e. (h, r) normalised.
  auto slant = [&](float a) { return Eigen::Vector3f(on_circle(height, a, radius)).normalized(); };
  for (int j = 0; j < segments; ++j) {
    const float a0 = 2.0f * kPi * j / segments, a1 = 2.0f * kPi * (j + 1) / segments;
    const uint32_t b0 = add_vertex(m, on_circle(radius, a0, 0.0f), slant(a0));
    const uint32_t b1 = add_vertex(m, on_circle(radius, a1, 0.0f), slant(a1));
    const uint32_t apex = add_vertex(m, {0.0f, 0.0f, height}, slant(0.5f * (a0 + a1)));
    add_triangle(m, b0, b1, apex);
  }
  add_disc(m, radius, 0.0f, segments, false);
  return m;
}

Mesh make_heightfield(const std::vector<float>& heights, int nx, int ny, float size_x, float size_y) {
  validate_grid(heights, nx, ny, size_x, size_y, "make_heightfield");
  Mesh m = empty_mesh();
  m.positions.reserve(heights.size());
  m.normals.reserve(heights.size());
  add_grid_vertices(m, heights, nx, ny, size_x, size_y);
  add_grid_triangles(m, nx, ny);
  return m;
}

// ---- Terrain ------------------------------------------------------------------

float terrain_height(float x, float y, uint64_t seed) {
  double h = 0.0;
  for (size_t o = 0; o < kTerrainOctaves.size(); ++o) {
    const Octave& oct = kTerrainOctaves[o];
    const uint64_t key = splitmix64(seed * 0x100000001B3ull + o);
    // Shift each octave's lattice by a random fraction of a cell so the
    // lattice points of different octaves do not line up into a visible grid.
    HashRng shift{key};
    const double ox = shift.uniform(), oy = shift.uniform();
    h += oct.amplitude * value_noise(x / oct.wavelength + ox, y / oct.wavelength + oy, key);
  }
  return static_cast<float>(h);
}

std::vector<float> terrain_heights(int nx, int ny, float size_x, float size_y, uint64_t seed) {
  // Reject negative counts before they turn into a huge allocation; the
  // grid checks then run on the (still zero) output of the right size.
  require(nx >= 2 && ny >= 2, "grid needs at least 2x2 vertices", "terrain_heights");
  std::vector<float> h(static_cast<size_t>(nx) * static_cast<size_t>(ny));
  validate_grid(h, nx, ny, size_x, size_y, "terrain_heights");
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      h[static_cast<size_t>(j) * nx + i] = terrain_height(grid_coord(i, nx, size_x), grid_coord(j, ny, size_y), seed);
  return h;
}

// ---- Reference scene ----------------------------------------------------------

float ReferenceSceneInfo::ground_height(float x, float y) const {
  if (grid_nx < 2 || grid_ny < 2 || heights.size() != static_cast<size_t>(grid_nx) * grid_ny)
    throw Error("no terrain grid (call build_reference_scene first)", "ReferenceSceneInfo::ground_height");
  // Continuous cell coordinates, clamped to the grid.
  const float fx = std::clamp((x / size_x + 0.5f) * (grid_nx - 1), 0.0f, static_cast<float>(grid_nx - 1));
  const float fy = std::clamp((y / size_y + 0.5f) * (grid_ny - 1), 0.0f, static_cast<float>(grid_ny - 1));
  const int i = std::min(static_cast<int>(fx), grid_nx - 2), j = std::min(static_cast<int>(fy), grid_ny - 2);
  const float u = fx - i, v = fy - j;
  const size_t k = static_cast<size_t>(j) * grid_nx + i;
  const float h00 = heights[k], h10 = heights[k + 1], h01 = heights[k + grid_nx], h11 = heights[k + grid_nx + 1];
  // The plane of the triangle holding (u, v): (00,10,11) below the diagonal, (00,11,01) above.
  if (u >= v) return h00 + u * (h10 - h00) + v * (h11 - h10);
  return h00 + u * (h11 - h01) + v * (h01 - h00);
}

ReferenceSceneInfo build_reference_scene(Scene& scene, uint64_t seed) {
  ReferenceSceneInfo info;
  add_terrain(scene, info, seed);
  add_trees(scene, info, seed);
  info.instance_count = 1 + info.tree_instances.size();
  return info;
}

// ---- ColorChecker scene ---------------------------------------------------------

namespace {

// Quad centre +- u +- v with normal `n` = normalised u x v (counter-clockwise
// seen from that side), both triangles with material `material`.
void add_quad(Mesh& m, const Eigen::Vector3f& centre, const Eigen::Vector3f& u, const Eigen::Vector3f& v,
              uint32_t material) {
  const Eigen::Vector3f n = u.cross(v).normalized();
  const uint32_t a = add_vertex(m, centre - u - v, n), b = add_vertex(m, centre + u - v, n);
  const uint32_t c = add_vertex(m, centre + u + v, n), d = add_vertex(m, centre - u + v, n);
  add_triangle(m, a, b, c);
  add_triangle(m, a, c, d);
  m.face_materials.push_back(material);
  m.face_materials.push_back(material);
}

Eigen::Vector3f linear_rgb(const std::array<uint8_t, 3>& srgb) {
  return {srgb_to_linear(srgb[0] / 255.0f), srgb_to_linear(srgb[1] / 255.0f), srgb_to_linear(srgb[2] / 255.0f)};
}

}  // namespace

const std::array<ColorCheckerPatch, 24>& colorchecker_patches() {
  // BabelColor's sRGB values of the ColorChecker Classic (see the header).
  static const std::array<ColorCheckerPatch, 24> patches{{
      {"dark skin", {115, 82, 68}},      {"light skin", {194, 150, 130}},  {"blue sky", {98, 122, 157}},
      {"foliage", {87, 108, 67}},        {"blue flower", {133, 128, 177}}, {"bluish green", {103, 189, 170}},
      {"orange", {214, 126, 44}},        {"purplish blue", {80, 91, 166}}, {"moderate red", {193, 90, 99}},
      {"purple", {94, 60, 108}},         {"yellow green", {157, 188, 64}}, {"orange yellow", {224, 163, 46}},
      {"blue", {56, 61, 150}},           {"green", {70, 148, 73}},         {"red", {175, 54, 60}},
      {"yellow", {231, 199, 31}},        {"magenta", {187, 86, 149}},      {"cyan", {8, 133, 161}},
      {"white 9.5", {243, 243, 242}},    {"neutral 8", {200, 200, 200}},   {"neutral 6.5", {160, 160, 160}},
      {"neutral 5", {122, 122, 121}},    {"neutral 3.5", {85, 85, 85}},    {"black 2", {52, 52, 52}},
  }};
  return patches;
}

float srgb_to_linear(float v) {
  return v <= 0.04045f ? v / 12.92f : static_cast<float>(std::pow((double(v) + 0.055) / 1.055, 2.4));
}

ColorCheckerSceneInfo build_colorchecker_scene(Scene& scene, float distance, float patch_size) {
  constexpr const char* where = "build_colorchecker_scene";
  require(positive_finite(distance), "distance must be positive and finite", where);
  require(positive_finite(patch_size), "patch_size must be positive and finite", where);
  ColorCheckerSceneInfo info;
  info.distance = distance;
  info.patch_size = patch_size;
  const float p = patch_size, g = patch_size / 4;
  info.chart_width = 6 * p + 7 * g;
  info.chart_height = 4 * p + 5 * g;
  info.ground_z = -info.chart_height;

  Mesh m;
  m.materials.clear();  // materials 0..23 are the patches
  const auto& patches = colorchecker_patches();
  for (const auto& patch : patches) m.materials.push_back({patch.name, linear_rgb(patch.srgb), 0.5f, nullptr});
  const uint32_t frame_material = 24, ground_material = 25;
  m.materials.push_back({"chart frame", linear_rgb({30, 30, 30}), 0.05f, nullptr});
  m.materials.push_back({"ground", {0.18f, 0.18f, 0.18f}, 0.18f, nullptr});

  // Facing -x: u points right as seen from the origin (-y), v up (+z).
  const Eigen::Vector3f right(0, -1, 0), up(0, 0, 1);
  for (int i = 0; i < 24; ++i) {
    const int row = i / 6, col = i % 6;
    const Eigen::Vector3f centre(distance - kColorCheckerRelief,
                                 0.5f * info.chart_width - g - 0.5f * p - col * (p + g),
                                 0.5f * info.chart_height - g - 0.5f * p - row * (p + g));
    add_quad(m, centre, 0.5f * p * right, 0.5f * p * up, static_cast<uint32_t>(i));
    info.patch_centres[i] = centre;
    info.albedo[i] = m.materials[i].albedo;
  }
  add_quad(m, {distance, 0, 0}, 0.5f * info.chart_width * right, 0.5f * info.chart_height * up, frame_material);
  add_quad(m, {0, 0, info.ground_z}, {20, 0, 0}, {0, 20, 0}, ground_material);

  info.mesh = scene.add_mesh(std::move(m), "colorchecker");
  info.instance = scene.add_instance(info.mesh, Eigen::Affine3f::Identity(), 1, 3);
  return info;
}

}  // namespace sensorcl
