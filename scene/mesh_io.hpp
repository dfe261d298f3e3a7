#pragma once
// Mesh files in and out.
//
// load_mesh reads through OpenMesh's readers but never through a halfedge mesh: a custom
// importer records the raw vertices and faces, so non-manifold, duplicate and
// inconsistently oriented faces all survive, in file order. Because OpenMesh's readers
// silently skip, repeat or misread data on several kinds of damaged or unusual input, each
// file is first checked here (structure, declared counts, number syntax) and the reader's
// result is compared with what the file declares; any disagreement is an error rather than
// a quietly different mesh.
#include <filesystem>

#include "scene/mesh.hpp"

namespace sensorcl {

// Loads OBJ, PLY (ASCII and binary), STL (ASCII and binary) and OFF (ASCII) through
// OpenMesh's readers, chosen by the (case-insensitive) extension.
//  - Every face of the file is kept. Polygons with n > 3 corners are fan-triangulated as
//    (0,i,i+1); triangles are in the file's face order. STL facets keep their file order
//    and count, degenerate facets included (OpenMesh merges equal STL vertices).
//  - Per-vertex normals and colours are kept when the file has them for every vertex a
//    triangle uses. Colours become float RGB: 8-bit values are divided by 255, float values
//    are kept as given (no sRGB decoding). Alpha is dropped.
//  - Throws sensorcl::Error (where = the file path) for a missing file, an unsupported
//    extension, a file the reader rejects or would misread (truncated, malformed, layouts
//    OpenMesh 9 cannot read), non-finite vertices, out-of-range face indices, a mesh without
//    faces and any face count that differs from what the file declares.
// Thread-safe: OpenMesh's reader singletons are shared, so reads are serialised internally.
Mesh load_mesh(const std::filesystem::path& file);

// Writes binary little-endian PLY: float x,y,z per vertex, float nx,ny,nz when the mesh has
// normals, uchar red/green/blue when it has colours (clamped to 0..1, times 255, rounded),
// and faces as a uchar count plus int indices. Validates the mesh first. Throws
// sensorcl::Error (where = the file path) when the mesh is invalid or the file cannot be
// written; a partly written file is removed.
void write_ply(const Mesh& mesh, const std::filesystem::path& file);

}  // namespace sensorcl
