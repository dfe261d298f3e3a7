#include "sensorcl/scene/mesh_io.hpp"

// How a load works, and why it is not just IOManager().read():
//  1. The file is read into memory and checked per format ("scan"): structure, declared
//     counts, number syntax. OpenMesh 9's readers do not fail on bad input, they go wrong
//     quietly: a truncated PLY or OFF gets its missing faces filled with copies of the last
//     one, a PLY header without end_header loops forever, a comment right before end_header
//     shifts binary PLY data by one byte, a list count of 4e9 allocates until bad_alloc, an
//     OBJ vertex with "nan" is skipped (shifting every later index), OBJ faces that repeat a
//     vertex and degenerate STL facets are dropped, a truncated binary STL is read as an
//     empty ASCII one. The scan rejects all of these with a reason.
//  2. OpenMesh reads the file into RawImporter, which records vertices and faces as they
//     come: no halfedge mesh, so no face is refused as "complex".
//  4. Per format, what the reader cannot say is put on (OBJ materials and texture
//     coordinates, STL facets OpenMesh dropped).
// The formats are one file each: mesh_obj.cpp, mesh_ply.cpp (and write_ply), mesh_stl.cpp,
// mesh_off.cpp; OpenMesh runs in mesh_openmesh.cpp; mesh_io_detail.hpp joins them.
#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/mesh_io_detail.hpp"
#include "sensorcl/scene/triangulate.hpp"

namespace sensorcl::mesh_io {

[[noreturn]] void fail(const std::string& reason, const fs::path& file) {
  throw Error(reason, file.string());
}

std::string at_line(size_t line) { return "line " + std::to_string(line) + ": "; }

std::string quote(string_view s) {
  std::string out(1, '\'');  // built piece by piece: GCC 12 warns falsely (-Wrestrict) on "'" + ...
  out.append(s.substr(0, 60));
  out += '\'';
  return out;
}

std::string lower(string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// ---------------------------------------------------------------------------------------
// Numbers and tokens
// ---------------------------------------------------------------------------------------

namespace {

// iostreams accept a leading '+', std::from_chars does not.
string_view drop_plus(string_view t) {
  if (t.size() > 1 && t[0] == '+' && t[1] != '+' && t[1] != '-') t.remove_prefix(1);
  return t;
}

// Classifies a text token the way OpenMesh's `stream >> float` will take it, and reads it
// the same way (correctly rounded to float). iostreams reject nan/inf and overflow, and after
}  // namespace

// such a token every later read of the stream fails too, so the reader would go on with stale
// values; underflow reads as zero there and here.
Number parse_real(string_view token, float& value) {
  token = drop_plus(token);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  if (ec == std::errc::invalid_argument || ptr != end) return Number::malformed;
  if (ec == std::errc::result_out_of_range) {
    const size_t e = token.find_first_of("eE");
    value = 0.0f;
    const bool underflow = e != string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
    return underflow ? Number::ok : Number::non_finite;
  }
  return std::isfinite(value) ? Number::ok : Number::non_finite;
}

bool parse_int(string_view token, long long& value) {
  token = drop_plus(token);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end;
}

std::vector<string_view> split(string_view line) {
  std::vector<string_view> tokens;
  size_t pos = line.find_first_not_of(kSpace);
  while (pos != string_view::npos) {
    const size_t end = std::min(line.find_first_of(kSpace, pos), line.size());
    tokens.push_back(line.substr(pos, end - pos));
    pos = line.find_first_not_of(kSpace, end);
  }
  return tokens;
}

void count_face(long long corners, size_t face, Expected& ex, const fs::path& file) {
  if (corners < 3)
    fail("face " + std::to_string(face) + " has " + std::to_string(corners) +
             " vertices (needs at least 3)",
         file);
  ++ex.faces;
  ex.triangles += static_cast<size_t>(corners) - 2;
}

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(std::string("cannot open file: ") + std::strerror(errno), file);
  std::ostringstream data;
  data << in.rdbuf();
  if (in.bad()) fail("cannot read file", file);
  return std::move(data).str();
}

namespace {

void check_counts(const Mesh& mesh, const Polygons& faces, const Expected& ex, const fs::path& file) {
  if (ex.vertices != kUnknown && mesh.positions.size() != ex.vertices)
    fail("OpenMesh's reader delivered " + std::to_string(mesh.positions.size()) +
             " vertices but the file has " + std::to_string(ex.vertices),
         file);
  const size_t triangles = faces.corners.size() - 2 * faces.size();
  if (faces.size() != ex.faces || triangles != ex.triangles)
    fail("OpenMesh's reader delivered " + std::to_string(faces.size()) + " faces (" + std::to_string(triangles) +
             " triangles) but the file has " + std::to_string(ex.faces) + " faces (" +
             std::to_string(ex.triangles) + " triangles)",
         file);
}

// The faces' triangles: per triangle its corners as indices into faces.corners, and its face.
struct FaceTriangles {
  std::vector<std::array<uint32_t, 3>> corners;
  std::vector<uint32_t> face_of;
};

// What triangulation could not do cleanly, reported once per file (nothing is dropped).
void report_triangulation(size_t degenerate, size_t first_degenerate, size_t forced, size_t first_forced,
                          const fs::path& file) {
  if (degenerate > 0)
    log_warning(file.string(), ": ", degenerate, " triangle(s) of faces with more than 3 corners have no area ",
                "(repeated or collinear corners; first in face ", first_degenerate, ", counting from 0); kept");
  if (forced > 0)
    log_warning(file.string(), ": ", forced, " triangle(s) of faces that cross themselves (first: face ",
                first_forced, ", counting from 0) may overlap or leave gaps; kept");
}

// Triangle i of face f: n - 2 per face, in face order; triangles keep the faces' winding.
FaceTriangles triangulate_faces(const std::vector<Eigen::Vector3f>& positions, const Polygons& faces,
                                const fs::path& file) {
  FaceTriangles out;
  out.corners.reserve(faces.corners.size() - 2 * faces.size());
  out.face_of.reserve(out.corners.capacity());
  size_t degenerate = 0, first_degenerate = 0, forced = 0, first_forced = 0;
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto base = static_cast<uint32_t>(faces.start[f]);
    const PolygonTriangles t = triangulate_polygon(positions, faces.face(f));
    for (const auto& tri : t.triangles) {
      out.corners.push_back({base + tri[0], base + tri[1], base + tri[2]});
      out.face_of.push_back(static_cast<uint32_t>(f));
    }
    if (t.degenerate > 0 && degenerate == 0) first_degenerate = f;
    if (t.forced > 0 && forced == 0) first_forced = f;
    degenerate += t.degenerate;
    forced += t.forced;
  }
  report_triangulation(degenerate, first_degenerate, forced, first_forced, file);
  return out;
}

// Mesh::texcoords per triangle corner from per-vertex (u, v).
void apply_vertex_texcoords(Mesh& mesh, const std::vector<Eigen::Vector2f>& uv) {
  if (uv.empty()) return;
  mesh.texcoords.resize(mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (size_t c = 0; c < 3; ++c) mesh.texcoords[t][c] = uv[mesh.triangles[t][c]];
}

// Triangles of the faces (OBJ: the scan's faces, which keep repeated corners), and what
// per-corner data the format has.
void add_triangles(Mesh& mesh, Format format, const OpenMeshResult& read, const Expected& ex,
                   const fs::path& file) {
  const Polygons& faces = format == Format::obj ? obj_faces(ex.obj, read.faces, file) : read.faces;
  check_counts(mesh, faces, ex, file);
  const FaceTriangles t = triangulate_faces(mesh.positions, faces, file);
  mesh.triangles.resize(t.corners.size());
  for (size_t i = 0; i < t.corners.size(); ++i)
    for (size_t c = 0; c < 3; ++c) mesh.triangles[i][c] = faces.corners[t.corners[i][c]];
  if (format == Format::obj) apply_obj_surface(mesh, ex.obj, t.corners, t.face_of, file);
  apply_vertex_texcoords(mesh, read.vertex_texcoords);
}

Format format_of(const fs::path& file) {
  const std::string ext = lower(file.extension().string());
  if (ext == ".obj") return Format::obj;
  if (ext == ".ply") return Format::ply;
  if (ext == ".stl") return Format::stl;
  if (ext == ".off") return Format::off;
  fail("unsupported mesh format " + (ext.empty() ? std::string("(no extension)") : quote(ext)) +
           "; supported: .obj, .ply, .stl, .off",
       file);
}

void check_exists(const fs::path& file) {
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (!fs::exists(status)) fail("file not found", file);
  if (!fs::is_regular_file(status)) fail("not a regular file", file);
}
Expected scan(Format format, std::string& data, const fs::path& file) {
  switch (format) {
    case Format::obj:
      return scan_obj(data, file);
    case Format::ply:
      return scan_ply(data, file);
    case Format::stl:
      return scan_stl(data, file);
    case Format::off:
      return scan_off(data, file);
  }
  fail("unsupported mesh format", file);
}

// sRGB-encoded 8-bit value -> linear (IEC 61966-2-1), as a table.
const std::array<float, 256>& srgb_to_linear_table() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t[size_t(i)] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    return t;
  }();
  return table;
}

// Info: what a load brought in.
void log_loaded(const Mesh& mesh, const fs::path& file) {
  if (!log_enabled(LogLevel::Info)) return;
  std::string extras;
  if (!mesh.normals.empty()) extras += ", normals";
  if (!mesh.colors.empty()) extras += ", colours";
  if (!mesh.texcoords.empty()) extras += ", texture coordinates";
  log_info("loaded mesh ", file.string(), ": ", mesh.positions.size(), " vertices, ", mesh.triangles.size(),
           " triangles, ", mesh.materials.size(), " material(s)", extras);
}

}  // namespace

}  // namespace sensorcl::mesh_io

namespace sensorcl {

using namespace mesh_io;

Texture mesh_io::linear_texture(const Rgb8Image& image, const std::string& name) {
  Texture tex;
  tex.path = name;
  tex.width = image.width;
  tex.height = image.height;
  const auto& table = srgb_to_linear_table();
  tex.rgb.resize(image.rgb.size());
  for (size_t i = 0; i < image.rgb.size(); ++i) tex.rgb[i] = table[image.rgb[i]];
  return tex;
}

bool mesh_io::png_or_jpeg_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char head[8] = {};
  in.read(head, sizeof head);
  return png_or_jpeg(string_view(head, size_t(in.gcount())));
}

Texture load_texture(const std::filesystem::path& file) { return mesh_io::linear_texture(read_rgb8(file), file.string()); }

Texture decode_texture(const std::vector<uint8_t>& bytes, const std::string& name) {
  return mesh_io::linear_texture(decode_rgb8(bytes, name), name);
}

Mesh load_mesh(const std::filesystem::path& file) {
  check_exists(file);
  const Format format = format_of(file);
  std::string data = read_file(file);
  const size_t max_elements = data.size();
  Expected ex = scan(format, data, file);
  OpenMeshResult read;
  try {
    read = read_with_openmesh(format, file, ex, max_elements);
  } catch (const Error& e) {
    // A bad "vt" line makes OpenMesh fail without saying where: say it.
    if (!ex.obj.deferred_error.empty()) fail(ex.obj.deferred_error + " (" + e.reason() + ")", file);
    throw;
  }
  if (!read.error.empty()) fail(read.error, file);
  Mesh mesh = std::move(read.mesh);
  if (format == Format::stl) {
    restore_stl_facets(mesh, read.faces, ex, file);
  } else {
    add_triangles(mesh, format, read, ex, file);
  }
  mesh.validate(file.string());
  for (const std::string& what : read.dropped)
    log_warning(file.string(), ": vertex ", what, " given for only some of the vertices the faces use are ignored");
  log_loaded(mesh, file);
  return mesh;
}

}  // namespace sensorcl
