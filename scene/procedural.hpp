#pragma once
// Procedural geometry: analytic primitives (for tests with known areas and
// volumes), heightfield terrain, and the reference benchmark scene.
//
// Conventions shared by every builder here:
//  * Deterministic: the same arguments give bit-identical results. Randomness
//    comes from a splitmix64 hash, never from std::rand or standard
//    distributions, and terrain heights use only +, *, floor in double, so they
//    match across platforms too (the primitives and tree yaws go through
//    std::sin/std::cos, which may differ in the last bit between libms).
//  * Outward winding: triangles are counter-clockwise seen from outside, so the
//    geometric normal cross(v1 - v0, v2 - v0) points out of closed meshes and
//    up (+z) for planes and heightfields.
//  * Per-vertex normals are filled; one default material, no face_materials
//    (the reference scene's trees are the exception, see below).
//  * Bad arguments (non-positive or non-finite sizes, too few segments) throw
//    sensorcl::Error naming the builder.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sensorcl/scene/mesh.hpp"
#include "sensorcl/scene/scene.hpp"

namespace sensorcl {

// Rectangle in the z = 0 plane centred at the origin, normal +z, split into
// segments_x * segments_y quads (two triangles each).
Mesh make_plane(float size_x, float size_y, int segments_x = 1, int segments_y = 1);

// Axis-aligned box centred at the origin: 6 faces * 4 vertices (flat normals
// per face, hence no shared corners), 12 triangles.
Mesh make_box(const Eigen::Vector3f& half_extents);

// Sphere centred at the origin. `segments` (>= 3) around the z axis, `rings`
// (>= 2) latitude bands from pole to pole; the bands touching a pole are
// triangle fans so no triangle is degenerate. 2 * segments * (rings - 1)
// triangles. Normals are the exact sphere normals.
Mesh make_uv_sphere(float radius, int segments, int rings);

// Cylinder with its base at z = 0 and axis +z up to z = height. Sides have
// smooth radial normals; the optional caps have their own vertices with flat
// normals (-z bottom, +z top). 2 * segments side triangles (+ 2 * segments for
// the caps).
Mesh make_cylinder(float radius, float height, int segments, bool caps);

// Closed cone: base disc at z = 0 (normal -z), apex at z = height. The apex is
// duplicated per segment so each side triangle gets the slant normal of its own
// direction instead of an undefined average. 2 * segments triangles.
Mesh make_cone(float radius, float height, int segments);

// Grid of nx * ny vertices (heights row-major, x fastest) spanning
// [-size_x/2, size_x/2] x [-size_y/2, size_y/2]. Each cell is split along its
// (x0,y0)-(x1,y1) diagonal: 2 * (nx-1) * (ny-1) triangles. Vertex normals come
// from central differences (one-sided at the border).
// Throws sensorcl::Error if nx or ny < 2, heights.size() != nx * ny, a size is
// not positive and finite, or a height is not finite.
Mesh make_heightfield(const std::vector<float>& heights, int nx, int ny, float size_x, float size_y);

// Smooth rolling terrain height (metres) at world (x, y): four octaves of
// value noise with wavelengths 64..8 m and amplitudes 3..0.3 m (|h| < 5.5 m,
// slopes mostly below 0.4). Computed in double from an integer hash of the
// lattice points, so it is a pure function of (x, y, seed).
float terrain_height(float x, float y, uint64_t seed);

// terrain_height sampled at the vertices of the make_heightfield grid with the
// same arguments (row-major, x fastest). Throws like make_heightfield.
std::vector<float> terrain_heights(int nx, int ny, float size_x, float size_y, uint64_t seed);

// The reference benchmark scene's fixed parameters.
inline constexpr float kReferenceSceneSize = 200.0f;  // terrain is kReferenceSceneSize^2 metres
inline constexpr int kReferenceTerrainQuads = 292;    // per side: 2 * 292^2 = 170,528 triangles
inline constexpr int kReferenceTreeCount = 200;

// What build_reference_scene added, and the terrain grid so callers can place
// sensors relative to the ground.
struct ReferenceSceneInfo {
  float size_x = kReferenceSceneSize;
  float size_y = kReferenceSceneSize;
  int grid_nx = 0;              // terrain vertices along x
  int grid_ny = 0;              // terrain vertices along y
  std::vector<float> heights;   // terrain vertex heights, row-major, x fastest

  MeshId terrain_mesh = 0;
  InstanceId terrain_instance = 0;
  std::vector<MeshId> tree_meshes;          // the distinct tree shapes
  std::vector<InstanceId> tree_instances;   // tree i has user_id 100 + i

  size_t terrain_triangles = 0;
  size_t tree_triangles = 0;    // summed over all tree instances (what rays see)
  size_t instance_count = 0;    // terrain + trees

  // Height of the terrain surface at world (x, y): linear interpolation on the
  // very triangle of the terrain mesh that covers (x, y), so it lies on the
  // rendered surface (a bilinear patch would not). Exact vertex heights at grid
  // points; (x, y) outside the square is clamped to the border.
  float ground_height(float x, float y) const;
};

// Adds the reference benchmark scene to `scene`: a 200 m x 200 m terrain mesh
// (one instance, user_id 1, class_id 1, ground material) and 200 trees
// instanced from 4 tree meshes (trunk + canopy, per-face bark/foliage
// materials) at random positions, yaws and scales (0.85..1.15), each sunk
// slightly into the ground (user_id 100 + i, class_id 2). Deterministic in
// `seed`.
ReferenceSceneInfo build_reference_scene(Scene& scene, uint64_t seed = 1);

// --- ColorChecker scene (report Figure 3.7) -----------------------------------

// One patch of the X-Rite (formerly GretagMacbeth) ColorChecker Classic: its
// name and its published 8-bit sRGB value (IEC 61966-2-1, D65).
struct ColorCheckerPatch {
  const char* name;
  std::array<uint8_t, 3> srgb;
};

// The chart's 24 patches in chart order: row-major from the top-left patch
// ("dark skin") of the 6 x 4 chart, the bottom row the grey scale from
// "white 9.5" to "black 2". Values: BabelColor's ColorChecker sRGB table
// (D. Pascale, "RGB coordinates of the Macbeth ColorChecker", BabelColor
// 2006, and its "ColorChecker RGB and spectra" data; the same as the
// Wikipedia "ColorChecker" table).
const std::array<ColorCheckerPatch, 24>& colorchecker_patches();

// sRGB decoding (IEC 61966-2-1) of an encoded value in [0, 1]:
// v / 12.92 up to 0.04045, ((v + 0.055) / 1.055)^2.4 above.
float srgb_to_linear(float encoded);

// What build_colorchecker_scene added.
struct ColorCheckerSceneInfo {
  MeshId mesh = 0;                       // the whole scene, one mesh
  InstanceId instance = 0;               // its one instance (identity), user_id 1, class_id 3
  float distance = 0;                    // chart plane x, m (patch faces at distance - kColorCheckerRelief)
  float patch_size = 0;                  // side of a square patch, m
  float chart_width = 0, chart_height = 0;  // black frame, m
  float ground_z = 0;                    // the grey ground plane's height, m
  std::array<Eigen::Vector3f, 24> patch_centres;  // world, on the patch faces, chart order
  std::array<Eigen::Vector3f, 24> albedo;         // linear albedo of each patch, chart order
};

inline constexpr float kColorCheckerRelief = 0.005f;  // patches stand this far out of the frame, m

// The report's "color calibration object scene": an upright ColorChecker
// Classic (no stand) `distance` metres ahead of the origin along +x, facing
// -x, centred on the x axis (so a camera at the origin looking along +x sees
// it centred), above a grey ground plane. Sensor frame convention (x
// forward, y left, z up): patch "dark skin" is at the top left as seen from
// the origin. Patches are squares of `patch_size` metres, `patch_size` / 4
// apart and from the frame's edge, each a quad whose material has the linear
// albedo srgb_to_linear(value / 255) of its published sRGB value; they stand
// kColorCheckerRelief proud of the frame (so a light from the side casts
// thin shadows on it). The frame is near-black (sRGB 30), the ground plane
// (40 m x 40 m, 0.5 * chart_height below the chart's bottom edge) middle grey
// (linear 0.18). One mesh of 24 * 2 + 2 + 2 triangles with per-face
// materials (patches 0..23 in chart order, then "chart frame", "ground").
// Throws sensorcl::Error unless distance and patch_size are positive and
// finite.
ColorCheckerSceneInfo build_colorchecker_scene(Scene& scene, float distance = 1.5f, float patch_size = 0.25f);

}  // namespace sensorcl
