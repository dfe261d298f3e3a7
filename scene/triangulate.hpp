#pragma once
// Triangulation of one polygon of a mesh file (a face of n >= 3 corners) into n - 2
// triangles that cover exactly the polygon: concave faces, keyhole faces (a hole joined to
// the outline by a bridge, so corners repeat) and faces with collinear runs or a slight bend
// out of their plane included. A fan (0, i, i + 1) covers a concave face wrongly: it spills
// over the notch and counts part of the face twice.
//
// How: the polygon is projected onto its best-fit plane (the plane of its Newell normal; a
// polygon in a coordinate plane keeps its floats unrounded), then ears are clipped.
// An ear is a corner whose triangle turns the polygon's way and holds no other corner, on
// its boundary included; orientation tests use Shewchuk's error bound, so a sign is either
// certain or the test answers "collinear", which never lets a wrong ear through. A convex
// polygon gives the fan (0, i, i + 1), so files of convex faces triangulate as before.
//
// Nothing is dropped: corners that repeat side by side or a polygon without area give
// zero-area triangles, counted in `degenerate`; a polygon without any ear (it crosses
// itself) has its remaining corners clipped anyway, counted in `forced`. The caller reports
// both (scene/mesh_io.cpp logs a warning per file).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

struct PolygonTriangles {
  std::vector<std::array<uint32_t, 3>> triangles;  // n - 2 of them, as corner numbers 0..n-1, the polygon's winding
  size_t degenerate = 0;  // triangles of zero area (in the projection plane)
  size_t forced = 0;      // triangles clipped where no ear was left: the polygon crosses itself
};

// The polygon positions[corners[0]], positions[corners[1]], ... (indices must be valid).
// Triangles name corners (0..n-1), not vertices, so per-corner data (texture coordinates)
// follows them. Fewer than 3 corners: no triangles; 3: the triangle as it is (its area is
// not looked at: a file's own triangles are kept and counted nowhere).
SENSORCL_API PolygonTriangles triangulate_polygon(const std::vector<Eigen::Vector3f>& positions,
                                                  std::span<const uint32_t> corners);

}  // namespace sensorcl
