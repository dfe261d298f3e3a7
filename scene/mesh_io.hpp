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

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/scene/mesh.hpp"

namespace sensorcl {

// Loads OBJ, PLY (ASCII and binary), STL (ASCII and binary) and OFF (ASCII) through
// OpenMesh's readers, chosen by the (case-insensitive) extension.
//  - Every face of the file is kept. Polygons with n > 3 corners become n - 2 triangles
//    covering exactly the polygon (scene/triangulate.hpp: ear clipping in the best-fit
//    plane, so concave faces, keyhole faces whose corners repeat and slightly bent faces are
//    right; convex ones give the fan (0,i,i+1) as before); triangles are in the file's face
//    order and keep its winding. Zero-area triangles (repeated or collinear corners) and
//    those of self-crossing faces are kept and counted in one warning per file. STL facets
//    keep their file order and count, degenerate facets included (OpenMesh merges equal STL
//    vertices).
//  - PLY texture coordinates (u v, s t or texture_u texture_v, per vertex) and OFF ones (an
//    ST header) become Mesh::texcoords per triangle corner, when every vertex a face uses
//    has them.
//  - Harmless oddities load with a warning: a PLY header line that declares nothing
//    ("Created by Blender3D" without "comment"; one that names a type or a keyword is an
//    error, as a misspelt declaration would misread the body), an OBJ "usemtl" without a
//    name (the faces after it get the default material).
//  - Per-vertex normals and colours are kept when the file has them for every vertex a
//    triangle uses (given for only some, they are dropped with a warning, engine/base/log.hpp).
//    Colours become float RGB: 8-bit values are divided by 255, float values are kept as
//    given (no sRGB decoding). Alpha is dropped.
//  - OBJ materials and texture coordinates (read by this loader's own scan of the file:
//    OpenMesh's OBJ reader gives an importer neither per-face material names nor
//    per-corner texture coordinates):
//    * "vt u v" lines and the vt of each face corner ("v/vt", "v/vt/vn") become
//      Mesh::texcoords, per triangle corner; corners without vt in a file that has some get
//      (0, 0). A vt index past the file's vt lines, or a malformed one, is an error.
//    * "mtllib a.mtl ..." files (relative to the OBJ's folder) are read when they exist; a
//      missing library is harmless (its names stay undefined; a warning names it). Of an
//      MTL, newmtl, Kd (r g b or one gray value, >= 0) and map_Kd (a PNG or JPEG file
//      relative to the MTL's folder; options such as -s or -o are an error, not silently
//      ignored) are read, every other statement ignored. The first definition of a name
//      counts. Kd defaults to the Material default (0.7 gray), or to 1 for a material with
//      map_Kd and no Kd (MTL multiplies the map by Kd).
//    * usemtl NAME sets the material of the faces that follow. Mesh::materials are then a
//      default Material for faces before any usemtl (only when there are such faces),
//      followed by one Material per usemtl name in order of first use; face_materials index
//      them. A name no library defines gets a default Material of that name and a warning
//      (not an error: files referring to absent libraries load as before). Files without
//      usemtl keep one default material and empty face_materials.
//    * Textures (map_Kd) are decoded with load_texture; the same file is decoded once per
//      load. A missing texture file, or one neither PNG nor JPEG, is a warning (the material
//      keeps its Kd); an unreadable or corrupt PNG or JPEG throws sensorcl::Error naming it.
//    Malformed MTL statements throw sensorcl::Error with where = the MTL file and "line N"
//    in what().
//  - Throws sensorcl::Error (where = the file path; OBJ and OFF name the line) for a missing
//    file, an unsupported extension, a file the reader rejects or would misread (truncated,
//    malformed, layouts OpenMesh 9 cannot read), non-finite vertices, out-of-range face
//    indices, a mesh without faces and any face count that differs from what the file
//    declares.
// Logs the file and its vertex and triangle counts at info level (engine/base/log.hpp).
// Thread-safe: OpenMesh's reader singletons are shared, so reads are serialised internally.
SENSORCL_API Mesh load_mesh(const std::filesystem::path& file);

// A texture from a PNG or JPEG file (engine/base/image_io.hpp read_rgb8): its 8-bit texels are
// taken as sRGB-encoded and converted to linear RGB floats (IEC 61966-2-1). Throws
// sensorcl::Error (where = the file path) for a missing, unreadable or corrupt file.
SENSORCL_API Texture load_texture(const std::filesystem::path& file);
// The same from a PNG or JPEG file's bytes (textures embedded in a model file); `name`
// becomes Texture::path and the errors' where.
SENSORCL_API Texture decode_texture(const std::vector<uint8_t>& bytes, const std::string& name);

// Writes binary little-endian PLY: float x,y,z per vertex, float nx,ny,nz when the mesh has
// normals, uchar red/green/blue when it has colours (clamped to 0..1, times 255, rounded),
// and faces as a uchar count plus int indices. Validates the mesh first. Throws
// sensorcl::Error (where = the file path) when the mesh is invalid or the file cannot be
// written; a partly written file is removed.
SENSORCL_API void write_ply(const Mesh& mesh, const std::filesystem::path& file);

}  // namespace sensorcl
