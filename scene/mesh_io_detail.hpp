#pragma once
// Internal to the mesh readers (scene/mesh_io.cpp and the per-format files mesh_obj.cpp,
// mesh_ply.cpp, mesh_stl.cpp, mesh_off.cpp, mesh_openmesh.cpp); not installed. What a
// format's scan found (Expected), the text helpers every scan uses, and the steps
// load_mesh runs in order: scan_<format>, read_with_openmesh, then the per-format repairs.
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/scene/mesh.hpp"

namespace sensorcl::mesh_io {

namespace fs = std::filesystem;
using std::string_view;

constexpr size_t kUnknown = std::numeric_limits<size_t>::max();
constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

// Throws sensorcl::Error(reason, file).
[[noreturn]] void fail(const std::string& reason, const fs::path& file);
std::string at_line(size_t line);  // "line N: "
std::string quote(string_view s);  // 'the first 60 characters'
std::string lower(string_view s);
// 8-bit sRGB-encoded texels as a linear Texture named `name` (load_texture, decode_texture,
// and textures a model file embeds as raw texels, scene/asset_assimp.cpp).
Texture linear_texture(const Rgb8Image& image, const std::string& name);
// Whether a file begins as a PNG or a JPEG does (png_or_jpeg, engine/base/image_io.hpp), the
// texture formats SensorCL decodes; textures in other formats (TGA, BMP, DDS...) are skipped
// with a warning by the readers.
bool png_or_jpeg_file(const fs::path& file);

// ---------------------------------------------------------------------------------------
// Numbers and tokens
// ---------------------------------------------------------------------------------------

enum class Number { ok, non_finite, malformed };

// Classifies a text token the way OpenMesh's `stream >> float` will take it, and reads it
// the same way (correctly rounded to float); see mesh_io.cpp.
Number parse_real(string_view token, float& value);
// A whole decimal integer (a leading '+' allowed, as iostreams do).
bool parse_int(string_view token, long long& value);

constexpr string_view kSpace = " \t\r\n\v\f";

std::vector<string_view> split(string_view line);

// Walks a text buffer line by line ('\n' separated; a '\r' stays and counts as space).
class LineReader {
public:
  explicit LineReader(string_view text, size_t start = 0) : text_(text), pos_(start) {}
  bool next(string_view& line) {
    if (pos_ >= text_.size()) return false;
    const size_t nl = std::min(text_.find('\n', pos_), text_.size());
    line = text_.substr(pos_, nl - pos_);
    pos_ = nl + 1;
    ++number_;
    return true;
  }
  // Next line with any non-space content.
  bool next_nonblank(string_view& line) {
    while (next(line))
      if (line.find_first_not_of(kSpace) != string_view::npos) return true;
    return false;
  }
  size_t number() const { return number_; }
  size_t offset() const { return std::min(pos_, text_.size()); }

private:
  string_view text_;
  size_t pos_;
  size_t number_ = 0;
};

// Walks whitespace-separated tokens regardless of lines (ASCII PLY bodies).
class TokenReader {
public:
  TokenReader(string_view text, size_t start) : text_(text), pos_(start) {}
  bool next(string_view& token) {
    const size_t begin = text_.find_first_not_of(kSpace, pos_);
    if (begin == string_view::npos) return false;
    pos_ = std::min(text_.find_first_of(kSpace, begin), text_.size());
    token = text_.substr(begin, pos_ - begin);
    return true;
  }
  size_t offset() const { return pos_; }

private:
  string_view text_;
  size_t pos_;
};

// Faces as a file lists them (corners may repeat: keyholes): the vertex indices of face f are
// corners[start[f] .. start[f + 1]).
struct Polygons {
  std::vector<uint32_t> corners;
  std::vector<size_t> start{0};
  size_t size() const { return start.size() - 1; }
  std::span<const uint32_t> face(size_t f) const {
    return std::span<const uint32_t>(corners).subspan(start[f], start[f + 1] - start[f]);
  }
  template <class Range>
  void add(const Range& face) {
    corners.insert(corners.end(), std::begin(face), std::end(face));
    start.push_back(corners.size());
  }
};

// OBJ data the scan collects itself: OpenMesh's OBJ reader gives neither material names per
// face nor per-corner texture coordinates to an importer, and drops every repeated corner of
// a face (a keyhole's bridge), so the faces are taken from here. Per corner and per face in
// file order.
struct ObjSurface {
  Polygons faces;                                         // 0-based vertex indices
  std::vector<uint32_t> corner_texcoords;                 // per corner, 0-based "vt"; kNone: none
  std::vector<uint32_t> face_material;                    // per face, into names; kNone: none
  std::vector<Eigen::Vector2f> texcoords;                 // "vt" lines (u, v), file order
  std::vector<std::string> names;                         // usemtl names, in order of first use
  std::vector<std::pair<std::string, size_t>> libraries;  // mtllib file names and their lines
  std::string deferred_error;  // a bad "vt" line: reported unless OpenMesh rejects the file first
  size_t max_texcoord = 0, max_texcoord_line = 0;  // largest 1-based vt index used, its line
  size_t max_vertex = 0, max_vertex_line = 0;      // largest 1-based vertex index used, its line
};

// What the scan of a file found, to compare with what OpenMesh delivers.
struct Expected {
  size_t vertices = kUnknown;  // vertex records the reader must deliver
  size_t faces = 0;            // faces (polygons, facets) in the file
  size_t triangles = 0;        // after triangulation: n - 2 per face of n corners
  bool colors_usable = true;   // false where OpenMesh would pair colours with the wrong vertices
  std::vector<std::array<Eigen::Vector3f, 3>> stl_facets;  // STL: every facet's corners
  bool stl_binary = false;
  std::string memory;  // PLY, STL: the bytes OpenMesh reads (from memory, not from the file)
  ObjSurface obj;      // OBJ only
};

// A face of `corners` vertices counted into ex (faces, triangles); fewer than 3 is an error.
void count_face(long long corners, size_t face, Expected& ex, const fs::path& file);
// `size` bytes at `pos` as an unsigned number.
uint64_t read_unsigned(string_view data, size_t pos, int size, bool big_endian);
// The whole file; throws sensorcl::Error naming it when it cannot be read.
std::string read_file(const fs::path& file);

// ---------------------------------------------------------------------------------------
// Per format (mesh_<format>.cpp): the scan before OpenMesh reads, the repairs after.
// ---------------------------------------------------------------------------------------

Expected scan_obj(string_view data, const fs::path& file);
// The scan's faces, once checked against what OpenMesh's reader made of them (the same faces
// with repeated corners removed; those left with fewer than 3 corners missing).
const Polygons& obj_faces(const ObjSurface& obj, const Polygons& read, const fs::path& file);
// Texture coordinates and materials of an OBJ onto the mesh: `corners` names each triangle's
// corners as indices into obj.faces.corners, `face_of` its face.
void apply_obj_surface(Mesh& mesh, const ObjSurface& obj, const std::vector<std::array<uint32_t, 3>>& corners,
                       const std::vector<uint32_t>& face_of, const fs::path& file);

// PLY and STL scans leave the bytes OpenMesh is to read in Expected::memory.
Expected scan_ply(std::string& data, const fs::path& file);
Expected scan_off(string_view data, const fs::path& file);
Expected scan_stl(std::string& data, const fs::path& file);
// The STL triangles from the facets OpenMesh read (`read`, triangles) and the scan's, with
// those OpenMesh dropped put back in file order.
void restore_stl_facets(Mesh& mesh, const Polygons& read, const Expected& ex, const fs::path& file);

// ---------------------------------------------------------------------------------------
// OpenMesh (mesh_openmesh.cpp)
// ---------------------------------------------------------------------------------------

enum class Format { obj, ply, stl, off };

// What OpenMesh's reader delivered through the raw importer.
struct OpenMeshResult {
  Mesh mesh;                         // positions, normals and colours; no triangles yet
  Polygons faces;                    // the faces the reader added, in its order
  std::vector<Eigen::Vector2f> vertex_texcoords;  // PLY u v per vertex, when every vertex has one
  std::string error;                 // the first bad face the reader reported, or empty
  std::vector<std::string> dropped;  // per-vertex attributes given for only some vertices
};

// Reads the file (PLY and STL: ex.memory) with OpenMesh's reader. Throws sensorcl::Error
// when the reader fails or rejects the file. Thread-safe (serialised internally).
// max_elements bounds what a header may make the importer reserve.
OpenMeshResult read_with_openmesh(Format format, const fs::path& file, Expected& ex, size_t max_elements);

}  // namespace sensorcl::mesh_io
