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
//  3. What the reader delivered is compared with what the scan counted.
#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <OpenMesh/Core/IO/IOInstances.hh>  // makes sure every reader module is linked in
#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/text_encoding.hpp"

namespace sensorcl {
namespace {

namespace fs = std::filesystem;
using OpenMesh::FaceHandle;
using OpenMesh::VertexHandle;
using std::string_view;

constexpr size_t kUnknown = std::numeric_limits<size_t>::max();

[[noreturn]] void fail(const std::string& reason, const fs::path& file) {
  throw Error(reason, file.string());
}

std::string at_line(size_t line) { return "line " + std::to_string(line) + ": "; }

std::string quote(string_view s) { return "'" + std::string(s.substr(0, 60)) + "'"; }

std::string lower(string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// ---------------------------------------------------------------------------------------
// Numbers and tokens
// ---------------------------------------------------------------------------------------

enum class Number { ok, non_finite, malformed };

// iostreams accept a leading '+', std::from_chars does not.
string_view drop_plus(string_view t) {
  if (t.size() > 1 && t[0] == '+' && t[1] != '+' && t[1] != '-') t.remove_prefix(1);
  return t;
}

// Classifies a text token the way OpenMesh's `stream >> float` will take it, and reads it
// the same way (correctly rounded to float). iostreams reject nan/inf and overflow, and after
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

constexpr string_view kSpace = " \t\r\n\v\f";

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

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

// OBJ surface data the scan collects itself (OpenMesh's OBJ reader gives neither material
// names per face nor per-corner texture coordinates to an importer): texture coordinates,
// and per triangle (after fan triangulation, file order) its corners' "vt" indices and the
// name of the material in effect.
struct ObjSurface {
  std::vector<Eigen::Vector2f> texcoords;                 // "vt" lines (u, v), file order
  std::vector<std::array<uint32_t, 3>> corner_texcoords;  // per triangle, 0-based; kNone: none
  std::vector<uint32_t> triangle_material;                // per triangle, into names; kNone: none
  std::vector<std::string> names;                         // usemtl names, in order of first use
  std::vector<std::pair<std::string, size_t>> libraries;  // mtllib file names and their lines
  std::string deferred_error;  // a bad "vt" line: reported unless OpenMesh rejects the file first
  size_t max_texcoord = 0, max_texcoord_line = 0;  // largest 1-based vt index used, its line
};

// What the scan of a file found, to compare with what OpenMesh delivers.
struct Expected {
  size_t vertices = kUnknown;  // vertex records the reader must deliver
  size_t faces = 0;            // faces (polygons, facets) in the file
  size_t triangles = 0;        // after fan triangulation
  bool colors_usable = true;   // false where OpenMesh would pair colours with the wrong vertices
  std::vector<std::array<Eigen::Vector3f, 3>> stl_facets;  // STL: every facet's corners
  bool stl_binary = false;
  std::string memory;  // PLY, STL: the bytes OpenMesh reads (from memory, not from the file)
  ObjSurface obj;      // OBJ only
};

// ---------------------------------------------------------------------------------------
// OBJ scan: OpenMesh's OBJ reader skips "v" lines it cannot parse (shifting every later
// index), drops faces that repeat a vertex and ignores face entries it cannot parse, and
// none of that is visible afterwards. So every "v", "vn" and "f" line is checked here.
// ---------------------------------------------------------------------------------------

void check_real(string_view token, const std::string& what, size_t line, const fs::path& file) {
  float value = 0.0f;
  const Number n = parse_real(token, value);
  if (n == Number::non_finite)
    fail(at_line(line) + what + " " + quote(token) + " is not finite (NaN or Inf)", file);
  if (n == Number::malformed) fail(at_line(line) + "malformed " + what + " " + quote(token), file);
}

// Returns whether the line also carries a colour ("v x y z r g b").
bool check_obj_vertex(const std::vector<string_view>& t, size_t line, const fs::path& file) {
  if (t.size() < 4) fail(at_line(line) + "vertex needs three coordinates", file);
  for (size_t i = 1; i < 4; ++i) check_real(t[i], "vertex coordinate", line, file);
  if (t.size() < 7) return false;
  float c = 0.0f;
  for (size_t i = 4; i < 7; ++i)
    if (parse_real(t[i], c) != Number::ok) return false;  // OpenMesh then reads no colour
  return true;
}

void check_obj_normal(const std::vector<string_view>& t, size_t line, const fs::path& file) {
  if (t.size() < 4) fail(at_line(line) + "normal needs three components", file);
  for (size_t i = 1; i < 4; ++i) check_real(t[i], "normal component", line, file);
}

// A corner's "vt" index ("v/vt", "v/vt/vn"; none for "v" and "v//vn"), 1-based after
// resolving relative (negative) indices against the texture coordinates so far.
long long obj_corner_texcoord(string_view corner, size_t texcoords_so_far, size_t line, const fs::path& file) {
  const size_t slash = corner.find('/');
  if (slash == string_view::npos) return 0;
  const string_view rest = corner.substr(slash + 1);
  const string_view vt = rest.substr(0, rest.find('/'));
  if (vt.empty()) return 0;
  long long index = 0;
  if (!parse_int(vt, index) || index == 0)
    fail(at_line(line) + "malformed texture coordinate index in face vertex " + quote(corner), file);
  if (index < 0) index += static_cast<long long>(texcoords_so_far) + 1;
  if (index <= 0)
    fail(at_line(line) + "face vertex " + quote(corner) + " refers to a texture coordinate before the first",
         file);
  return index;
}

void check_obj_face(const std::vector<string_view>& t, size_t vertices_so_far, size_t line,
                    const fs::path& file, Expected& ex, uint32_t material) {
  std::vector<long long> corners, uvs;
  ObjSurface& obj = ex.obj;
  for (size_t i = 1; i < t.size() && t[i][0] != '#'; ++i) {
    long long v = 0;
    if (!parse_int(t[i].substr(0, t[i].find('/')), v) || v == 0)
      fail(at_line(line) + "malformed face vertex " + quote(t[i]), file);
    corners.push_back(v < 0 ? v + static_cast<long long>(vertices_so_far) + 1 : v);
    uvs.push_back(obj_corner_texcoord(t[i], obj.texcoords.size(), line, file));
    if (size_t(uvs.back()) > obj.max_texcoord) obj.max_texcoord = size_t(uvs.back()), obj.max_texcoord_line = line;
  }
  // Triangles as RawImporter fans them out: (0, i, i + 1).
  const auto uv_of = [&](size_t c) { return uvs[c] > 0 ? static_cast<uint32_t>(uvs[c] - 1) : kNone; };
  for (size_t i = 1; i + 1 < uvs.size(); ++i) {
    obj.corner_texcoords.push_back({uv_of(0), uv_of(i), uv_of(i + 1)});
    obj.triangle_material.push_back(material);
  }
  if (corners.size() < 3)
    fail(at_line(line) + "face has " + std::to_string(corners.size()) +
             " vertices (needs at least 3)",
         file);
  std::sort(corners.begin(), corners.end());
  if (std::adjacent_find(corners.begin(), corners.end()) != corners.end())
    fail(at_line(line) +
             "face repeats a vertex; OpenMesh's OBJ reader would drop it and "
             "shift the order of all later faces",
         file);
  ++ex.faces;
  ex.triangles += corners.size() - 2;
}

// The rest of a line after its first token, without surrounding space: material and
// file names may contain spaces.
string_view rest_of_line(string_view line, string_view first) {
  const size_t start = line.find(first) + first.size();
  string_view rest = line.substr(std::min(start, line.size()));
  const size_t b = rest.find_first_not_of(kSpace);
  if (b == string_view::npos) return {};
  return rest.substr(b, rest.find_last_not_of(kSpace) - b + 1);
}

void scan_obj_texcoord(const std::vector<string_view>& t, size_t line, ObjSurface& obj) {
  Eigen::Vector2f uv(0, 0);
  std::string error;
  if (t.size() < 2) error = "texture coordinate needs at least u";
  for (size_t i = 1; i < std::min<size_t>(t.size(), 3) && error.empty(); ++i) {
    const Number n = parse_real(t[i], uv[int(i) - 1]);
    if (n != Number::ok)
      error = std::string(n == Number::non_finite ? "non-finite" : "malformed") + " texture coordinate " + quote(t[i]);
  }
  if (!error.empty() && obj.deferred_error.empty()) obj.deferred_error = at_line(line) + error;
  obj.texcoords.push_back(uv);
}

uint32_t obj_material(string_view name, ObjSurface& obj) {
  const auto it = std::find(obj.names.begin(), obj.names.end(), name);
  if (it != obj.names.end()) return static_cast<uint32_t>(it - obj.names.begin());
  obj.names.emplace_back(name);
  return static_cast<uint32_t>(obj.names.size() - 1);
}

Expected scan_obj(string_view data, const fs::path& file) {
  check_text_encoding(data, file.string());
  Expected ex;
  size_t vertices = 0, colored = 0;
  uint32_t material = kNone;
  LineReader lines(data);
  string_view line;
  while (lines.next(line)) {
    const auto t = split(line);
    if (t.empty() || t[0][0] == '#') continue;
    if (t[0] == "v") {
      colored += check_obj_vertex(t, lines.number(), file) ? 1 : 0;
      ++vertices;
    } else if (t[0] == "vn") {
      check_obj_normal(t, lines.number(), file);
    } else if (t[0] == "vt") {
      scan_obj_texcoord(t, lines.number(), ex.obj);
    } else if (t[0] == "f") {
      check_obj_face(t, vertices, lines.number(), file, ex, material);
    } else if (t[0] == "usemtl") {
      const string_view name = rest_of_line(line, t[0]);
      if (name.empty()) fail(at_line(lines.number()) + "usemtl needs a material name", file);
      material = obj_material(name, ex.obj);
    } else if (t[0] == "mtllib") {
      for (size_t i = 1; i < t.size() && t[i][0] != '#'; ++i) ex.obj.libraries.emplace_back(t[i], lines.number());
    }
  }
  if (ex.obj.max_texcoord > ex.obj.texcoords.size())
    fail(at_line(ex.obj.max_texcoord_line) + "face refers to texture coordinate " +
             std::to_string(ex.obj.max_texcoord) + " but the file has " + std::to_string(ex.obj.texcoords.size()),
         file);
  ex.vertices = vertices;
  // OpenMesh indexes its colour list by vertex number: with only some vertices coloured,
  // colours would land on the wrong vertices.
  ex.colors_usable = colored == vertices;
  return ex;
}

// ---------------------------------------------------------------------------------------
// PLY scan. The header is parsed here and the body walked element by element, so that
// truncation and absurd list counts are caught before OpenMesh reads anything. OpenMesh then
// reads a copy with a canonical header (no comments, '\n' line ends): its binary reader
// finds the start of the data by assuming exactly one byte before "end_header".
// ---------------------------------------------------------------------------------------

struct PlyType {
  string_view name;
  int size;
  bool is_float;
  bool is_signed;
};

constexpr PlyType kPlyTypes[] = {
    {"char", 1, false, true},    {"int8", 1, false, true},    {"uchar", 1, false, false},
    {"uint8", 1, false, false},  {"short", 2, false, true},   {"int16", 2, false, true},
    {"ushort", 2, false, false}, {"uint16", 2, false, false}, {"int", 4, false, true},
    {"int32", 4, false, true},   {"uint", 4, false, false},   {"uint32", 4, false, false},
    {"float", 4, true, true},    {"float32", 4, true, true},  {"double", 8, true, true},
    {"float64", 8, true, true}};

const PlyType* ply_type(string_view name) {
  for (const PlyType& t : kPlyTypes)
    if (t.name == name) return &t;
  return nullptr;
}

struct PlyProperty {
  std::string name;
  const PlyType* type = nullptr;   // scalar type, or the entry type of a list
  const PlyType* count = nullptr;  // non-null for lists
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  std::string format;  // ascii, binary_little_endian, binary_big_endian
  std::vector<PlyElement> elements;
  size_t body = 0;  // offset of the first byte after the header
  size_t vertex = kUnknown, face = kUnknown;
};

PlyProperty parse_ply_property(const std::vector<string_view>& t, size_t line,
                               const fs::path& file) {
  PlyProperty p;
  if (t.size() == 5 && t[1] == "list") {
    p.count = ply_type(t[2]);
    p.type = ply_type(t[3]);
    p.name = t[4];
  } else if (t.size() == 3) {
    // OpenMesh also accepts "property <name> <type>".
    const bool reversed = !ply_type(t[1]) && ply_type(t[2]);
    p.type = ply_type(reversed ? t[2] : t[1]);
    p.name = reversed ? t[1] : t[2];
  } else {
    fail(at_line(line) + "malformed PLY property line", file);
  }
  if (!p.type || (t.size() == 5 && (!p.count || p.count->is_float)))
    fail(at_line(line) + "unknown PLY property type in " + quote(t.size() == 5 ? t[2] : t[1]) +
             " line",
         file);
  return p;
}

void parse_ply_header_line(const std::vector<string_view>& t, size_t line, PlyHeader& h,
                           const fs::path& file) {
  if (t[0] == "comment" || t[0] == "obj_info") return;
  if (t[0] == "format") {
    if (t.size() < 2 ||
        (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian"))
      fail(at_line(line) + "unsupported PLY format " + quote(t.size() < 2 ? "" : t[1]), file);
    h.format = t[1];
  } else if (t[0] == "element") {
    long long count = -1;
    if (t.size() != 3 || !parse_int(t[2], count) || count < 0 ||
        count > std::numeric_limits<uint32_t>::max())
      fail(at_line(line) + "malformed PLY element line", file);
    h.elements.push_back({std::string(t[1]), static_cast<size_t>(count), {}});
  } else if (t[0] == "property") {
    if (h.elements.empty()) fail(at_line(line) + "PLY property before any element", file);
    h.elements.back().properties.push_back(parse_ply_property(t, line, file));
  } else {
    fail(at_line(line) + "unexpected PLY header line starting with " + quote(t[0]), file);
  }
}

PlyHeader parse_ply_header(string_view data, const fs::path& file) {
  check_text_encoding(data.substr(0, data.find('\n')), file.string());  // the body may be binary
  LineReader lines(data);
  string_view line;
  lines.next(line);
  const auto magic = split(line);
  if (magic.size() != 1 || (magic[0] != "ply" && magic[0] != "PLY"))
    fail("not a PLY file (first line is not 'ply')", file);
  PlyHeader h;
  while (lines.next(line)) {
    const auto t = split(line);
    if (t.empty()) continue;
    if (t[0] == "end_header") {
      if (h.format.empty()) fail("PLY header has no format line", file);
      h.body = lines.offset();
      return h;
    }
    parse_ply_header_line(t, lines.number(), h, file);
  }
  fail("PLY header has no end_header line (truncated, or not a PLY file)", file);
}

const PlyProperty* find_property(const PlyElement& e, string_view name) {
  for (const PlyProperty& p : e.properties)
    if (p.name == name) return &p;
  return nullptr;
}

void find_ply_elements(PlyHeader& h, const fs::path& file) {
  for (size_t i = 0; i < h.elements.size(); ++i) {
    const std::string& name = h.elements[i].name;
    size_t* slot = name == "vertex" ? &h.vertex : name == "face" ? &h.face : nullptr;
    if (!slot) continue;
    if (*slot != kUnknown) fail("PLY declares element '" + name + "' twice", file);
    *slot = i;
  }
  if (h.vertex == kUnknown) fail("PLY has no vertex element", file);
  if (h.face == kUnknown) fail("PLY has no face element, so the mesh has no faces", file);
  // OpenMesh stops reading after the faces.
  if (h.face < h.vertex)
    fail(
        "PLY face element precedes the vertex element; OpenMesh's "
        "reader would never read the vertices",
        file);
  for (const char* axis : {"x", "y", "z"})
    if (!find_property(h.elements[h.vertex], axis))
      fail(std::string("PLY vertex element has no '") + axis + "' property", file);
}

bool is_face_indices(const PlyProperty& p) {
  return p.count && (p.name == "vertex_indices" || p.name == "vertex_index");
}

// OpenMesh skips list properties (other than face indices) as if they were one scalar, and
// drops face properties declared before the index list: both would misalign the data. An
// element without properties but with billions of items would just take long.
void check_ply_properties(const PlyHeader& h, const fs::path& file) {
  const auto& face = h.elements[h.face].properties;
  if (face.empty() || !is_face_indices(face.front()))
    fail(
        "PLY face element must begin with a 'vertex_indices' list; OpenMesh's reader "
        "skips face properties before it",
        file);
  for (size_t e = 0; e <= h.face; ++e) {
    if (h.elements[e].properties.empty() && h.elements[e].count > 0)
      fail("PLY element '" + h.elements[e].name + "' has items but no properties", file);
    for (size_t i = 0; i < h.elements[e].properties.size(); ++i)
      if (h.elements[e].properties[i].count && !(e == h.face && i == 0))
        fail("PLY list property '" + h.elements[e].properties[i].name + "' of element '" +
                 h.elements[e].name + "' is not supported by OpenMesh's PLY reader",
             file);
  }
}

// OpenMesh's binary PLY reader reads these properties with type-specific routines that
// neither convert nor skip other types (a double x reads as 0 and misaligns everything after).
void check_ply_binary_types(const PlyHeader& h, const fs::path& file) {
  auto reject = [&](const PlyProperty& p, const std::string& why) {
    fail("binary PLY property '" + p.name + "' has type " + std::string(p.type->name) +
             "; OpenMesh's reader " + why,
         file);
  };
  for (const PlyProperty& p : h.elements[h.vertex].properties) {
    static constexpr string_view floats[] = {"x", "y", "z", "nx", "ny", "nz", "u", "v", "s", "t"};
    if (std::find(std::begin(floats), std::end(floats), p.name) != std::end(floats) &&
        !(p.type->is_float && p.type->size == 4))
      reject(p, "only reads float32 coordinates, normals and texture coordinates");
  }
  for (size_t e : {h.vertex, h.face})
    for (const PlyProperty& p : h.elements[e].properties) {
      static constexpr string_view colours[] = {
          "red", "green", "blue", "alpha", "diffuse_red", "diffuse_green", "diffuse_blue"};
      const bool colour =
          std::find(std::begin(colours), std::end(colours), p.name) != std::end(colours);
      if (colour && !p.count && (p.type->size == 2 || p.type->size == 8))
        reject(p, "reads colours only as 8- or 32-bit integers or float32");
    }
  const PlyProperty& indices = h.elements[h.face].properties.front();
  if (indices.count->size == 2) reject(indices, "cannot read 16-bit list counts");
  if (indices.type->is_float || indices.type->size == 2)
    reject(indices, "reads vertex indices only as 8- or 32-bit integers");
}

uint64_t read_unsigned(string_view data, size_t pos, int size, bool big_endian) {
  uint64_t v = 0;
  for (int i = 0; i < size; ++i) {
    const int byte = big_endian ? i : size - 1 - i;
    v = (v << 8) | static_cast<unsigned char>(data[pos + static_cast<size_t>(byte)]);
  }
  return v;
}

// A list count as a signed number (a negative count of a signed type stays negative).
long long read_count(string_view data, size_t pos, const PlyType& t, bool big_endian) {
  const uint64_t raw = read_unsigned(data, pos, t.size, big_endian);
  if (!t.is_signed || t.size == 8) return static_cast<long long>(raw);
  const uint64_t sign = uint64_t{1} << (8 * t.size - 1);
  return (raw & sign) ? static_cast<long long>(raw) - static_cast<long long>(sign << 1)
                      : static_cast<long long>(raw);
}

[[noreturn]] void ply_truncated(const PlyElement& e, size_t item, const fs::path& file) {
  fail("PLY file is truncated: element '" + e.name + "' ends after " + std::to_string(item) +
           " of its " + std::to_string(e.count) + " items",
       file);
}

void count_face(long long corners, size_t face, Expected& ex, const fs::path& file) {
  if (corners < 3)
    fail("face " + std::to_string(face) + " has " + std::to_string(corners) +
             " vertices (needs at least 3)",
         file);
  ++ex.faces;
  ex.triangles += static_cast<size_t>(corners) - 2;
}

size_t record_size(const PlyElement& e) {
  size_t size = 0;
  for (const PlyProperty& p : e.properties) size += static_cast<size_t>(p.type->size);
  return size;
}

// Walks one binary element; returns the offset after it.
size_t walk_ply_binary_element(string_view data, size_t pos, const PlyElement& e, bool is_face,
                               bool big, Expected& ex, const fs::path& file) {
  const bool has_list = std::any_of(e.properties.begin(), e.properties.end(),
                                    [](const PlyProperty& p) { return p.count != nullptr; });
  if (!has_list) {
    const size_t size = record_size(e);
    if (size != 0 && (data.size() - pos) / size < e.count)
      ply_truncated(e, (data.size() - pos) / size, file);
    return pos + size * e.count;
  }
  for (size_t i = 0; i < e.count; ++i)
    for (const PlyProperty& p : e.properties) {
      const size_t head = p.count ? static_cast<size_t>(p.count->size) : 0;
      if (data.size() - pos < head) ply_truncated(e, i, file);
      const long long n = p.count ? read_count(data, pos, *p.count, big) : 1;
      if (is_face && p.count) count_face(n, i, ex, file);
      pos += head;
      const size_t entry = static_cast<size_t>(p.type->size);
      if (n < 0 || static_cast<size_t>(n) > (data.size() - pos) / entry) ply_truncated(e, i, file);
      pos += static_cast<size_t>(n) * entry;
    }
  return pos;
}

size_t walk_ply_binary(string_view data, const PlyHeader& h, Expected& ex, const fs::path& file) {
  const bool big = h.format == "binary_big_endian";
  size_t pos = h.body;
  for (size_t e = 0; e <= h.face; ++e)
    pos = walk_ply_binary_element(data, pos, h.elements[e], e == h.face, big, ex, file);
  return pos;
}

void check_ply_token(string_view token, const PlyProperty& p, const PlyElement& e, size_t item,
                     bool coordinate, const fs::path& file) {
  const std::string where =
      " in property '" + p.name + "' of " + e.name + " " + std::to_string(item);
  if (!p.type->is_float) {
    long long v = 0;
    if (!parse_int(token, v)) fail("malformed integer " + quote(token) + where, file);
    return;
  }
  float v = 0.0f;
  const Number n = parse_real(token, v);
  if (n == Number::non_finite && coordinate)
    fail("vertex " + std::to_string(item) + " is not finite (NaN or Inf)", file);
  if (n == Number::non_finite)
    fail("non-finite value " + quote(token) + where + " (OpenMesh's reader cannot read it)", file);
  if (n == Number::malformed) fail("malformed number " + quote(token) + where, file);
}

// The properties OpenMesh parses as numbers (it reads all others as words and drops them).
bool openmesh_parses(const PlyProperty& p, bool is_vertex) {
  static constexpr string_view vertex[] = {
      "x",           "y", "z", "nx", "ny", "nz", "u", "v", "s", "t", "diffuse_red", "diffuse_green",
      "diffuse_blue"};
  static constexpr string_view both[] = {"red", "green", "blue", "alpha"};
  auto in = [&](const auto& names) {
    return std::find(std::begin(names), std::end(names), p.name) != std::end(names);
  };
  return in(both) || (is_vertex && in(vertex));
}

void walk_ply_ascii_item(TokenReader& tokens, const PlyElement& e, size_t item, bool is_vertex,
                         bool is_face, Expected& ex, const fs::path& file) {
  string_view token;
  for (const PlyProperty& p : e.properties) {
    if (!p.count) {
      if (!tokens.next(token)) ply_truncated(e, item, file);
      const bool coordinate = is_vertex && (p.name == "x" || p.name == "y" || p.name == "z");
      if ((is_vertex || is_face) && openmesh_parses(p, is_vertex))
        check_ply_token(token, p, e, item, coordinate, file);
      continue;
    }
    long long n = 0;
    if (!tokens.next(token)) ply_truncated(e, item, file);
    if (!parse_int(token, n) || n < 0)
      fail("malformed list count " + quote(token) + " in " + e.name + " " + std::to_string(item),
           file);
    if (is_face) count_face(n, item, ex, file);
    // Only the face index list gets here; OpenMesh reads its entries as unsigned integers.
    for (long long j = 0; j < n; ++j) {
      long long index = 0;
      if (!tokens.next(token)) ply_truncated(e, item, file);
      if (!parse_int(token, index))
        fail("malformed vertex index " + quote(token) + " in face " + std::to_string(item), file);
    }
  }
}

size_t walk_ply_ascii(string_view data, const PlyHeader& h, Expected& ex, const fs::path& file) {
  TokenReader tokens(data, h.body);
  for (size_t e = 0; e <= h.face; ++e)
    for (size_t i = 0; i < h.elements[e].count; ++i)
      walk_ply_ascii_item(tokens, h.elements[e], i, e == h.vertex, e == h.face, ex, file);
  return tokens.offset();
}

// The header OpenMesh gets: only the elements it reads, one space between words, '\n' ends.
std::string canonical_ply_header(const PlyHeader& h) {
  std::string out = "ply\nformat " + h.format + " 1.0\n";
  for (size_t e = 0; e <= h.face; ++e) {
    const PlyElement& el = h.elements[e];
    out += "element " + el.name + " " + std::to_string(el.count) + "\n";
    for (const PlyProperty& p : el.properties) {
      if (!p.count) {
        out += "property " + std::string(p.type->name) + " " + p.name + "\n";
        continue;
      }
      // OpenMesh's header parser knows only uchar, uint8, uint16 and int as count types; the
      // walk above has ruled out counts these cannot hold.
      const char* count = p.count->size == 1 ? "uchar" : p.count->size == 2 ? "uint16" : "int";
      out += std::string("property list ") + count + " " + std::string(p.type->name) + " " +
             p.name + "\n";
    }
  }
  return out + "end_header\n";
}

Expected scan_ply(std::string& data, const fs::path& file) {
  PlyHeader h = parse_ply_header(data, file);
  find_ply_elements(h, file);
  check_ply_properties(h, file);
  if (h.format != "ascii") check_ply_binary_types(h, file);
  Expected ex;
  ex.vertices = h.elements[h.vertex].count;
  const size_t end =
      h.format == "ascii" ? walk_ply_ascii(data, h, ex, file) : walk_ply_binary(data, h, ex, file);
  data.resize(end);
  if (h.format == "ascii") data += '\n';  // the last number must not end at end-of-stream
  data.replace(0, h.body, canonical_ply_header(h));
  ex.memory = std::move(data);
  return ex;
}

// ---------------------------------------------------------------------------------------
// OFF scan. OpenMesh's OFF reader takes the first line as the header, reads counts and
// numbers with `>>` (no comments; a failed read leaves the stream failed and the rest of the
// faces become copies of the last one) and reads face colours only under a COFF header.
// ---------------------------------------------------------------------------------------

struct OffLayout {
  bool texcoords = false, normals = false, colors = false;
};

OffLayout parse_off_magic(string_view line, const fs::path& file) {
  const auto t = split(line);
  string_view m = t.empty() ? string_view() : t[0];
  OffLayout layout;
  if (m.substr(0, 2) == "ST") {  // texture coordinates: not kept
    layout.texcoords = true;
    m.remove_prefix(2);
  }
  if (m.substr(0, 1) == "C") {
    layout.colors = true;
    m.remove_prefix(1);
  }
  if (m.substr(0, 1) == "N") {
    layout.normals = true;
    m.remove_prefix(1);
  }
  if (m.substr(0, 1) == "4" || m.substr(0, 1) == "n")
    fail("OFF with 4-D or n-D vertices is not supported", file);
  if (m != "OFF") fail("not an OFF file (first line is not an OFF header)", file);
  if (t.size() > 1 && t[1] == "BINARY")
    fail(
        "binary OFF is not supported (OpenMesh's binary OFF reader does not follow the "
        "Geomview layout)",
        file);
  if (t.size() > 1)
    fail(
        "OFF header line must hold only the keyword; OpenMesh's reader ignores anything "
        "after it, such as counts",
        file);
  return layout;
}

std::vector<string_view> next_off_line(LineReader& lines, const std::string& what,
                                       const fs::path& file) {
  string_view line;
  if (!lines.next_nonblank(line)) fail("OFF file is truncated: " + what + " is missing", file);
  auto t = split(line);
  if (t[0][0] == '#')
    fail(at_line(lines.number()) + "comments are not supported by OpenMesh's OFF reader", file);
  return t;
}

// OpenMesh reads a COFF colour as the 1, 3 or 4 values after the numbers it needs (and
// before any texture coordinates), ignores 2 and complains on stderr about more.
void check_off_colour(size_t values, const OffLayout& layout, const std::string& name, size_t line,
                      const fs::path& file) {
  if (layout.colors && (values == 2 || values > 4))
    fail(at_line(line) + name + " has " + std::to_string(values) +
             " colour values; a COFF colour has 1, 3 or 4",
         file);
}

// Colour and texture values must be numbers: OpenMesh's `>>` reads "25F" as 25 and "x" as
// 0 without a word (and the stream's failure then spoils every later value).
void check_off_values(const std::vector<string_view>& t, size_t first, const std::string& name, size_t line,
                      const fs::path& file) {
  float v = 0.0f;
  for (size_t k = first; k < t.size(); ++k)
    if (parse_real(t[k], v) != Number::ok)
      fail(at_line(line) + name + " has a malformed colour or texture value " + quote(t[k]), file);
}

// After a vertex's position (and normal): its colour under COFF, then exactly two texture
// coordinates under STOFF.
void check_off_vertex_extras(const std::vector<string_view>& t, size_t needed, const OffLayout& layout,
                             const std::string& name, size_t line, const fs::path& file) {
  if (!layout.colors && !layout.texcoords) return;  // extra values are ignored by the reader
  check_off_values(t, needed, name, line, file);
  size_t colour_values = t.size() - needed;
  if (layout.texcoords) {
    if (colour_values < 2)
      fail(at_line(line) + name + " has " + std::to_string(colour_values) +
               " texture coordinate(s); an ST OFF vertex has 2",
           file);
    colour_values -= 2;
  }
  check_off_colour(colour_values, layout, name, line, file);
}

void check_off_vertex(LineReader& lines, const OffLayout& layout, size_t i, const fs::path& file) {
  const std::string name = "vertex " + std::to_string(i);
  const auto t = next_off_line(lines, name, file);
  const size_t needed = layout.normals ? 6 : 3;
  if (t.size() < needed)
    fail(at_line(lines.number()) + name + " needs " + std::to_string(needed) + " numbers", file);
  float v = 0.0f;
  for (size_t k = 0; k < needed; ++k) {
    const Number n = parse_real(t[k], v);
    if (n == Number::non_finite && k < 3) fail(name + " is not finite (NaN or Inf)", file);
    if (n != Number::ok) fail(at_line(lines.number()) + "malformed number " + quote(t[k]), file);
  }
  check_off_vertex_extras(t, needed, layout, name, lines.number(), file);
}

void check_off_face(LineReader& lines, const OffLayout& layout, size_t i, Expected& ex,
                    const fs::path& file) {
  const std::string name = "face " + std::to_string(i);
  const auto t = next_off_line(lines, name, file);
  long long corners = 0;
  if (!parse_int(t[0], corners)) fail(at_line(lines.number()) + "malformed " + name, file);
  count_face(corners, i, ex, file);
  if (t.size() < 1 + static_cast<size_t>(corners))
    fail(at_line(lines.number()) + name + " lists fewer than its " + std::to_string(corners) +
             " vertex indices",
         file);
  long long index = 0;
  for (size_t k = 1; k <= static_cast<size_t>(corners); ++k)
    if (!parse_int(t[k], index))
      fail(at_line(lines.number()) + "malformed index " + quote(t[k]), file);
  const size_t rest = t.size() - 1 - static_cast<size_t>(corners);
  if (rest > 0 && !layout.colors)
    fail(at_line(lines.number()) + name +
             " has values after its indices (face colours?); "
             "OpenMesh's reader reads those only under a COFF header and would misread the file",
         file);
  check_off_values(t, t.size() - rest, name, lines.number(), file);
  check_off_colour(rest, layout, name, lines.number(), file);
}

Expected scan_off(string_view data, const fs::path& file) {
  check_text_encoding(data, file.string());
  LineReader lines(data);
  string_view line;
  lines.next(line);
  const OffLayout layout = parse_off_magic(line, file);
  const auto t = next_off_line(lines, "the counts line", file);
  long long nv = -1, nf = -1, ne = -1;
  if (t.size() != 3 || !parse_int(t[0], nv) || !parse_int(t[1], nf) || !parse_int(t[2], ne) ||
      nv < 0 || nf < 0 || nv > std::numeric_limits<uint32_t>::max() ||
      nf > std::numeric_limits<uint32_t>::max())
    fail(at_line(lines.number()) +
             "OFF counts line must hold three integers: vertices, "
             "faces, edges",
         file);
  Expected ex;
  ex.vertices = static_cast<size_t>(nv);
  for (size_t i = 0; i < ex.vertices; ++i) check_off_vertex(lines, layout, i, file);
  for (size_t i = 0; i < static_cast<size_t>(nf); ++i) check_off_face(lines, layout, i, ex, file);
  return ex;
}

// ---------------------------------------------------------------------------------------
// STL scan. Every facet is read here, because OpenMesh's STL reader merges equal vertices and
// then drops facets whose corners merged; the facets recorded here put them back in order.
// Binary or ASCII is decided as OpenMesh does (file size 84 + 50 n means binary).
// ---------------------------------------------------------------------------------------

uint32_t le32(const char* p) {
  return static_cast<uint32_t>(read_unsigned(string_view(p, 4), 0, 4, false));
}

void scan_stl_binary(string_view data, size_t facets, Expected& ex, const fs::path& file) {
  ex.stl_facets.resize(facets);
  for (size_t f = 0; f < facets; ++f)
    for (size_t c = 0; c < 3; ++c)
      for (size_t k = 0; k < 3; ++k) {
        const float v =
            std::bit_cast<float>(le32(data.data() + 84 + 50 * f + 12 * (c + 1) + 4 * k));
        if (!std::isfinite(v))
          fail("facet " + std::to_string(f) + " has a vertex that is not finite (NaN or Inf)",
               file);
        ex.stl_facets[f][c][static_cast<Eigen::Index>(k)] = v;
      }
}

// OpenMesh starts a facet at any line containing "outer" or "OUTER" and takes the next three
// lines as its vertices; a line that merely mentions it ("solid outer_wall") would be misread.
bool starts_facet(string_view line, size_t number, const fs::path& file) {
  if (lower(line).find("outer") == std::string::npos) return false;
  const bool openmesh_sees_it =
      line.find("outer") != string_view::npos || line.find("OUTER") != string_view::npos;
  if (!openmesh_sees_it || lower(split(line)[0]) != "outer")
    fail(at_line(number) + quote(line) +
             " mentions 'outer' outside an 'outer loop' line; "
             "OpenMesh's STL reader would misread it",
         file);
  return true;
}

Eigen::Vector3f read_stl_vertex(LineReader& lines, size_t facet, const fs::path& file) {
  string_view line;
  if (!lines.next(line)) fail("STL file is truncated inside facet " + std::to_string(facet), file);
  const auto t = split(line);
  if (t.size() != 4 || lower(t[0]) != "vertex")
    fail(at_line(lines.number()) + "expected 'vertex x y z' (facet " + std::to_string(facet) + ")",
         file);
  Eigen::Vector3f v;
  for (int k = 0; k < 3; ++k) {
    float value = 0.0f;
    const Number n = parse_real(t[static_cast<size_t>(k) + 1], value);
    if (n == Number::non_finite)
      fail("facet " + std::to_string(facet) + " has a vertex that is not finite (NaN or Inf)",
           file);
    if (n == Number::malformed) fail(at_line(lines.number()) + "malformed vertex coordinate", file);
    v[k] = value;
  }
  return v;
}

void scan_stl_ascii(string_view data, Expected& ex, const fs::path& file) {
  LineReader lines(data);
  string_view line;
  while (lines.next(line)) {
    if (!starts_facet(line, lines.number(), file)) continue;
    std::array<Eigen::Vector3f, 3> facet;
    for (auto& corner : facet) corner = read_stl_vertex(lines, ex.stl_facets.size(), file);
    ex.stl_facets.push_back(facet);
  }
}

std::string stl_binary_hint(string_view data) {
  if (data.size() < 84) return "the file is shorter than a binary STL header (84 bytes)";
  const uint64_t n = le32(data.data() + 80);
  return "as binary STL its header declares " + std::to_string(n) +
         " facets, which need 84 + 50 * " + std::to_string(n) + " = " +
         std::to_string(84 + 50 * n) + " bytes, but the file has " + std::to_string(data.size()) +
         " bytes";
}

Expected scan_stl(std::string& data, const fs::path& file) {
  Expected ex;
  if (data.size() >= 84 && data.size() == 84 + 50 * uint64_t{le32(data.data() + 80)}) {
    scan_stl_binary(data, (data.size() - 84) / 50, ex, file);
    ex.stl_binary = true;
  } else {
    check_text_encoding(data, file.string());
    const size_t start = data.find_first_not_of(kSpace);
    if (start == std::string::npos || lower(string_view(data).substr(start, 5)) != "solid")
      fail("not an STL file: it does not start with 'solid' like ASCII STL, and " +
               stl_binary_hint(data),
           file);
    scan_stl_ascii(data, ex, file);
    if (ex.stl_facets.empty())
      fail("STL file has no facets, so the mesh has no faces (" + stl_binary_hint(data) + ")",
           file);
  }
  if (ex.stl_facets.empty()) fail("binary STL file has no facets, so the mesh has no faces", file);
  ex.faces = ex.triangles = ex.stl_facets.size();
  ex.memory = std::move(data);
  return ex;
}

// ---------------------------------------------------------------------------------------
// The importer: records what OpenMesh's readers deliver, nothing more.
// ---------------------------------------------------------------------------------------

class RawImporter final : public OpenMesh::IO::BaseImporter {
public:
  using BaseImporter::add_vertex;  // the Vec3d overload converts to float
  // index_base: how the file numbers vertices (OBJ from 1), for error messages only.
  // max_elements bounds what reserve() believes of a header.
  RawImporter(int index_base, size_t max_elements)
      : index_base_(index_base), max_elements_(max_elements) {}

  VertexHandle add_vertex(const OpenMesh::Vec3f& p) override {
    positions_.emplace_back(p[0], p[1], p[2]);
    return VertexHandle(static_cast<int>(positions_.size() - 1));
  }
  VertexHandle add_vertex() override { return add_vertex(OpenMesh::Vec3f(0.f, 0.f, 0.f)); }
  FaceHandle add_face(const VHandles& corners) override;
  void set_point(VertexHandle v, const OpenMesh::Vec3f& p) override {
    if (valid(v)) positions_[index(v)] = Eigen::Vector3f(p[0], p[1], p[2]);
  }
  void set_normal(VertexHandle v, const OpenMesh::Vec3f& n) override {
    store(normals_, has_normal_, v, Eigen::Vector3f(n[0], n[1], n[2]));
  }
  void set_normal(VertexHandle v, const OpenMesh::Vec3d& n) override {
    set_normal(v, OpenMesh::Vec3f(static_cast<float>(n[0]), static_cast<float>(n[1]),
                                  static_cast<float>(n[2])));
  }
  void set_color(VertexHandle v, const OpenMesh::Vec3uc& c) override {
    store_byte_color(v, c[0], c[1], c[2]);
  }
  void set_color(VertexHandle v, const OpenMesh::Vec4uc& c) override {
    store_byte_color(v, c[0], c[1], c[2]);
  }
  void set_color(VertexHandle v, const OpenMesh::Vec3f& c) override {
    store(colors_, has_color_, v, {c[0], c[1], c[2]});
  }
  void set_color(VertexHandle v, const OpenMesh::Vec4f& c) override {
    store(colors_, has_color_, v, {c[0], c[1], c[2]});
  }

  // Everything below is data this loader does not keep (or halfedge calls only the .om
  // reader makes, which is not used).
  OpenMesh::HalfedgeHandle add_edge(VertexHandle, VertexHandle) override {
    return OpenMesh::HalfedgeHandle();
  }
  FaceHandle add_face(OpenMesh::HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<OpenMesh::Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_halfedge(VertexHandle, OpenMesh::HalfedgeHandle) override {}
  void set_texcoord(VertexHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(VertexHandle, const OpenMesh::Vec3f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec2f&) override {}
  void set_texcoord(OpenMesh::HalfedgeHandle, const OpenMesh::Vec3f&) override {}
  void set_status(VertexHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_status(OpenMesh::HalfedgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_status(OpenMesh::EdgeHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_status(FaceHandle, const OpenMesh::Attributes::StatusInfo&) override {}
  void set_next(OpenMesh::HalfedgeHandle, OpenMesh::HalfedgeHandle) override {}
  void set_face(OpenMesh::HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec3f&) override {}
  void set_color(OpenMesh::EdgeHandle, const OpenMesh::Vec4f&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_normal(FaceHandle, const OpenMesh::Vec3d&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec3uc&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec4uc&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec3f&) override {}
  void set_color(FaceHandle, const OpenMesh::Vec4f&) override {}
  void add_texture_information(int, std::string) override {}

  size_t n_vertices() const override { return positions_.size(); }
  size_t n_faces() const override { return faces_; }
  size_t n_edges() const override { return 0; }
  void reserve(unsigned int vertices, unsigned int, unsigned int faces) override {
    positions_.reserve(std::min<size_t>(vertices, max_elements_));
    triangles_.reserve(std::min<size_t>(faces, max_elements_));
  }

  // The first bad face the reader reported, or empty.
  std::string error() const {
    if (bad_faces_ <= 1) return error_;
    return error_ + " (and " + std::to_string(bad_faces_ - 1) + " more bad faces)";
  }
  Mesh take_mesh(bool colors_usable);

private:
  bool valid(VertexHandle v) const { return v.idx() >= 0 && index(v) < positions_.size(); }
  static size_t index(VertexHandle v) { return static_cast<size_t>(v.idx()); }
  void note_error(const std::string& what);
  void store(std::vector<Eigen::Vector3f>& values, std::vector<uint8_t>& has, VertexHandle v,
             const Eigen::Vector3f& value);
  void store_byte_color(VertexHandle v, unsigned char r, unsigned char g, unsigned char b) {
    store(colors_, has_color_, v, Eigen::Vector3f(r, g, b) / 255.0f);
  }
  bool covers_used_vertices(const std::vector<uint8_t>& has) const;
  void keep_if_complete(std::vector<Eigen::Vector3f>& values, const std::vector<uint8_t>& has,
                        const Eigen::Vector3f& fill, std::vector<Eigen::Vector3f>& out);

  int index_base_;
  size_t max_elements_;
  std::vector<Eigen::Vector3f> positions_;
  std::vector<std::array<uint32_t, 3>> triangles_;
  size_t faces_ = 0;
  // Filled lazily, only if the reader reports normals or colours at all.
  std::vector<Eigen::Vector3f> normals_, colors_;
  std::vector<uint8_t> has_normal_, has_color_;
  std::string error_;
  size_t bad_faces_ = 0;
};

// Records the face as the file has it (fan-triangulated), whatever it shares with others.
// Every supported reader adds all vertices before the first face, so indices are checked
// here against the final vertex count.
FaceHandle RawImporter::add_face(const VHandles& corners) {
  const size_t face = faces_++;
  const FaceHandle handle(static_cast<int>(face));
  if (corners.size() < 3) {
    note_error("face " + std::to_string(face) + " has " + std::to_string(corners.size()) +
               " vertices (needs at least 3)");
    return handle;
  }
  for (const VertexHandle& v : corners)
    if (!valid(v)) {
      const auto n = static_cast<long long>(positions_.size());
      note_error("face " + std::to_string(face) + " (counting from 0) refers to vertex " +
                 std::to_string(v.idx() + index_base_) + " but the file's vertices are " +
                 (n == 0 ? std::string("none")
                         : "numbered " + std::to_string(index_base_) + ".." +
                               std::to_string(n - 1 + index_base_)));
      return handle;
    }
  for (size_t i = 1; i + 1 < corners.size(); ++i)
    triangles_.push_back({static_cast<uint32_t>(corners[0].idx()),
                          static_cast<uint32_t>(corners[i].idx()),
                          static_cast<uint32_t>(corners[i + 1].idx())});
  return handle;
}

void RawImporter::note_error(const std::string& what) {
  if (bad_faces_++ == 0) error_ = what;
}

void RawImporter::store(std::vector<Eigen::Vector3f>& values, std::vector<uint8_t>& has,
                        VertexHandle v, const Eigen::Vector3f& value) {
  if (!valid(v)) return;
  if (values.size() < positions_.size()) {
    values.resize(positions_.size(), Eigen::Vector3f::Zero());
    has.resize(positions_.size(), 0);
  }
  values[index(v)] = value;
  has[index(v)] = 1;
}

bool RawImporter::covers_used_vertices(const std::vector<uint8_t>& has) const {
  if (has.empty()) return false;
  for (const auto& t : triangles_)
    for (uint32_t v : t)
      if (v >= has.size() || !has[v]) return false;
  return true;
}

// A per-vertex attribute is kept when every vertex a triangle uses has one; vertices no
// triangle uses get `fill`, the default Mesh::append uses too.
void RawImporter::keep_if_complete(std::vector<Eigen::Vector3f>& values,
                                   const std::vector<uint8_t>& has, const Eigen::Vector3f& fill,
                                   std::vector<Eigen::Vector3f>& out) {
  if (!covers_used_vertices(has)) return;
  values.resize(positions_.size(), fill);
  for (size_t i = 0; i < has.size(); ++i)
    if (!has[i]) values[i] = fill;
  out = std::move(values);
}

Mesh RawImporter::take_mesh(bool colors_usable) {
  Mesh mesh;
  keep_if_complete(normals_, has_normal_, Eigen::Vector3f::Zero(), mesh.normals);
  if (colors_usable) keep_if_complete(colors_, has_color_, Eigen::Vector3f::Ones(), mesh.colors);
  mesh.positions = std::move(positions_);
  mesh.triangles = std::move(triangles_);
  return mesh;
}

// ---------------------------------------------------------------------------------------
// Running OpenMesh
// ---------------------------------------------------------------------------------------

// OpenMesh reports through its omerr/omlog/omout streams (stderr/stdout by default). During
// a read, omerr writes into a string instead (its stream buffer is swapped, so nothing reaches
// the console and the error message can carry what the reader said), and omlog and omout are
// switched off. The buffer swap is used rather than OpenMesh's connect()/disconnect(), because
// disconnect() never frees what connect() allocated.
class ConsoleCapture {
public:
  ConsoleCapture()
      : old_err_(omerr().rdbuf(&captured_)),
        log_was_enabled_(omlog().is_enabled()),
        out_was_enabled_(omout().is_enabled()) {
    omlog().disable();
    omout().disable();
  }
  ~ConsoleCapture() {
    omerr().rdbuf(old_err_);
    if (log_was_enabled_) omlog().enable();
    if (out_was_enabled_) omout().enable();
  }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;

  // What the reader printed, on one line.
  std::string text() const {
    std::string s = captured_.str();
    std::replace(s.begin(), s.end(), '\n', ' ');
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
  }

private:
  std::stringbuf captured_;  // declared first: the constructor hands it to omerr
  std::streambuf* old_err_;
  bool log_was_enabled_, out_was_enabled_;
};

enum class Format { obj, ply, stl, off };

std::mutex& openmesh_mutex() {
  static std::mutex m;
  return m;
}

// PLY and STL are read from the checked bytes in memory: PLY because its header was
// rewritten, STL so that OpenMesh reads it as binary or ASCII exactly as the scan did. OBJ
// and OFF are read from the file (OpenMesh's stream variants of those readers use state left
// over from the previous file).
void read_with_openmesh(Format format, const fs::path& file, Expected& ex, RawImporter& importer) {
  // OpenMesh's reader singletons keep per-file state in mutable members.
  std::lock_guard<std::mutex> lock(openmesh_mutex());
  ConsoleCapture console;
  OpenMesh::IO::Options options;
  options += OpenMesh::IO::Options::VertexNormal;
  options += OpenMesh::IO::Options::VertexColor;
  if (ex.stl_binary) options += OpenMesh::IO::Options::Binary;
  bool ok = false;
  try {
    if (format == Format::ply || format == Format::stl) {
      std::istringstream in(std::move(ex.memory));
      ok = OpenMesh::IO::IOManager().read(in, format == Format::ply ? "ply" : "stl", importer,
                                          options);
    } else {
      ok = OpenMesh::IO::IOManager().read(file.string(), importer, options);
    }
  } catch (const std::exception& e) {
    fail(std::string("OpenMesh's reader failed: ") + e.what(), file);
  }
  if (!ok) {
    const std::string said = console.text();
    fail("OpenMesh's reader rejected the file" + (said.empty() ? "" : ": " + said), file);
  }
}

// ---------------------------------------------------------------------------------------
// Checking the result
// ---------------------------------------------------------------------------------------

struct PositionHash {
  size_t operator()(const std::array<uint32_t, 3>& k) const {
    return (size_t{k[0]} * 73856093u) ^ (size_t{k[1]} * 19349663u) ^ (size_t{k[2]} * 83492791u);
  }
};

std::array<uint32_t, 3> position_key(const Eigen::Vector3f& p) {
  std::array<uint32_t, 3> key{};
  for (int k = 0; k < 3; ++k)
    key[static_cast<size_t>(k)] = std::bit_cast<uint32_t>(p[k] == 0.f ? 0.f : p[k]);
  return key;
}

// Rebuilds the STL triangle list from the file's facets, using the vertices OpenMesh merged.
// Facets OpenMesh kept must match its triangles one for one; the ones it dropped (corners
// that merged) are put back in their place.
void restore_stl_facets(Mesh& mesh, const Expected& ex, const fs::path& file) {
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, PositionHash> index;
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    index.emplace(position_key(mesh.positions[i]), static_cast<uint32_t>(i));
  std::vector<std::array<uint32_t, 3>> triangles;
  triangles.reserve(ex.stl_facets.size());
  size_t kept = 0;
  for (size_t f = 0; f < ex.stl_facets.size(); ++f) {
    std::array<uint32_t, 3> t{};
    for (size_t c = 0; c < 3; ++c) {
      const auto it = index.find(position_key(ex.stl_facets[f][c]));
      if (it == index.end())
        fail("OpenMesh's STL reader lost a vertex of facet " + std::to_string(f), file);
      t[c] = it->second;
    }
    const bool degenerate = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (!degenerate && (kept >= mesh.triangles.size() || mesh.triangles[kept++] != t))
      fail("OpenMesh's STL reader disagrees with the file at facet " + std::to_string(f), file);
    triangles.push_back(t);
  }
  if (kept != mesh.triangles.size())
    fail("OpenMesh's STL reader delivered more facets than the file has", file);
  mesh.triangles = std::move(triangles);
}

void check_counts(const Mesh& mesh, size_t faces, const Expected& ex, const fs::path& file) {
  if (ex.vertices != kUnknown && mesh.positions.size() != ex.vertices)
    fail("OpenMesh's reader delivered " + std::to_string(mesh.positions.size()) +
             " vertices but the file has " + std::to_string(ex.vertices),
         file);
  if (faces != ex.faces || mesh.triangles.size() != ex.triangles)
    fail("OpenMesh's reader delivered " + std::to_string(faces) + " faces (" +
             std::to_string(mesh.triangles.size()) + " triangles) but the file has " +
             std::to_string(ex.faces) + " faces (" + std::to_string(ex.triangles) + " triangles)",
         file);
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

std::string read_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(std::string("cannot open file: ") + std::strerror(errno), file);
  std::ostringstream data;
  data << in.rdbuf();
  if (in.bad()) fail("cannot read file", file);
  return std::move(data).str();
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

// ---------------------------------------------------------------------------------------
// PLY writing
// ---------------------------------------------------------------------------------------

void put_le32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

void put_float(std::string& out, float v) { put_le32(out, std::bit_cast<uint32_t>(v)); }

void put_vector(std::string& out, const Eigen::Vector3f& v) {
  for (int k = 0; k < 3; ++k) put_float(out, v[k]);
}

unsigned char to_byte(float c) {
  const float clamped = c >= 0.0f ? std::min(c, 1.0f) : 0.0f;  // NaN becomes 0
  return static_cast<unsigned char>(std::lround(clamped * 255.0f));
}

std::string ply_header(const Mesh& mesh) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment written by SensorCL\n";
  h += "element vertex " + std::to_string(mesh.positions.size()) + "\n";
  h += "property float x\nproperty float y\nproperty float z\n";
  if (!mesh.normals.empty()) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (!mesh.colors.empty()) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h += "element face " + std::to_string(mesh.triangles.size()) + "\n";
  return h + "property list uchar int vertex_indices\nend_header\n";
}

// Writes one buffer at a time so a large mesh needs only a small extra allocation.
void write_ply_body(std::ofstream& out, const Mesh& mesh) {
  std::string buffer;
  auto flush_if_full = [&] {
    if (buffer.size() < (1u << 20)) return;
    out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    buffer.clear();
  };
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    put_vector(buffer, mesh.positions[i]);
    if (!mesh.normals.empty()) put_vector(buffer, mesh.normals[i]);
    if (!mesh.colors.empty())
      for (int k = 0; k < 3; ++k) buffer.push_back(static_cast<char>(to_byte(mesh.colors[i][k])));
    flush_if_full();
  }
  for (const auto& t : mesh.triangles) {
    buffer.push_back(3);
    for (uint32_t v : t) put_le32(buffer, v);
    flush_if_full();
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
}

// ---------------------------------------------------------------------------------------
// OBJ materials and texture coordinates (from the scan; MTL files read here)
// ---------------------------------------------------------------------------------------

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

struct MtlMaterial {
  Material material;
  bool has_kd = false;
  fs::path texture;  // map_Kd, resolved against the MTL's folder; empty: none
};

// A file name from an OBJ or MTL line, relative to `dir` unless absolute. Windows
// separators are accepted when the name as written does not exist.
fs::path resolve(const fs::path& dir, string_view name) {
  fs::path p = fs::path(std::string(name));
  if (p.is_relative()) p = dir / p;
  std::error_code ec;
  if (!fs::exists(p, ec) && name.find('\\') != string_view::npos) {
    std::string slashed(name);
    std::replace(slashed.begin(), slashed.end(), '\\', '/');
    fs::path q = fs::path(slashed);
    if (q.is_relative()) q = dir / q;
    if (fs::exists(q, ec)) return q;
  }
  return p;
}

void finish_mtl(std::vector<MtlMaterial>& out) {
  if (out.empty()) return;
  MtlMaterial& m = out.back();
  // MTL multiplies map_Kd by Kd; a map without Kd shows as it is.
  if (!m.has_kd && !m.texture.empty()) m.material.albedo = Eigen::Vector3f::Ones();
}

// newmtl / Kd / map_Kd of one MTL file; every other statement is ignored.
std::vector<MtlMaterial> read_mtl(const fs::path& file) {
  const std::string data = read_file(file);
  check_text_encoding(data, file.string());
  std::vector<MtlMaterial> out;
  LineReader lines(data);
  string_view line;
  while (lines.next(line)) {
    const auto t = split(line);
    if (t.empty() || t[0][0] == '#') continue;
    const size_t n = lines.number();
    if (t[0] == "newmtl") {
      finish_mtl(out);
      const string_view name = rest_of_line(line, t[0]);
      if (name.empty()) fail(at_line(n) + "newmtl needs a material name", file);
      out.emplace_back();
      out.back().material.name = std::string(name);
    } else if (t[0] == "Kd" || t[0] == "map_Kd") {
      if (out.empty()) fail(at_line(n) + std::string(t[0]) + " before the first newmtl", file);
      MtlMaterial& m = out.back();
      if (t[0] == "Kd") {
        if ((t.size() != 2 && t.size() != 4) || t[1] == "spectral" || t[1] == "xyz")
          fail(at_line(n) + "Kd needs r g b (or one gray value)", file);
        for (size_t i = 1; i < t.size(); ++i) {
          float c = 0.0f;
          if (parse_real(t[i], c) != Number::ok || c < 0.0f)
            fail(at_line(n) + "malformed Kd component " + quote(t[i]) + " (need a finite value >= 0)", file);
          m.material.albedo[int(i) - 1] = c;
        }
        if (t.size() == 2) m.material.albedo = Eigen::Vector3f::Constant(m.material.albedo[0]);
        m.has_kd = true;
      } else {
        const string_view name = rest_of_line(line, t[0]);
        if (name.empty()) fail(at_line(n) + "map_Kd needs a file name", file);
        if (name[0] == '-')
          fail(at_line(n) + "map_Kd options (" + quote(t[1]) + ") are not supported", file);
        m.texture = resolve(file.parent_path(), name);
      }
    }
  }
  finish_mtl(out);
  return out;
}

// Texture coordinates and materials of an OBJ, onto the mesh OpenMesh read (same
// triangles, same order: the counts were checked).
void apply_obj_surface(Mesh& mesh, const ObjSurface& obj, const fs::path& file) {
  if (!obj.deferred_error.empty()) fail(obj.deferred_error, file);
  if (obj.corner_texcoords.size() != mesh.triangles.size())
    fail("scan and reader disagree on the triangle count", file);
  const bool any_uv = std::any_of(obj.corner_texcoords.begin(), obj.corner_texcoords.end(), [](const auto& c) {
    return c[0] != kNone || c[1] != kNone || c[2] != kNone;
  });
  if (any_uv) {
    mesh.texcoords.resize(mesh.triangles.size());
    for (size_t f = 0; f < mesh.triangles.size(); ++f)
      for (size_t c = 0; c < 3; ++c) {
        const uint32_t i = obj.corner_texcoords[f][c];
        mesh.texcoords[f][c] = i == kNone ? Eigen::Vector2f::Zero() : obj.texcoords[i];
      }
  }
  if (obj.names.empty()) return;
  // Every library that exists; the first definition of a name counts.
  std::map<std::string, MtlMaterial> defined;
  for (const auto& [name, line] : obj.libraries) {
    const fs::path lib = resolve(file.parent_path(), name);
    std::error_code ec;
    if (!fs::is_regular_file(lib, ec)) continue;  // a missing library leaves its names undefined
    for (MtlMaterial& m : read_mtl(lib)) defined.try_emplace(m.material.name, std::move(m));
  }
  // Materials: the default one for faces before any usemtl (only if there are such), then
  // one per usemtl name in order of first use; unknown names get default properties.
  const bool untagged = std::find(obj.triangle_material.begin(), obj.triangle_material.end(), kNone) !=
                        obj.triangle_material.end();
  mesh.materials.clear();
  if (untagged) mesh.materials.push_back(Material{});
  const auto base = static_cast<uint32_t>(mesh.materials.size());
  std::map<fs::path, std::shared_ptr<const Texture>> textures;
  for (const std::string& name : obj.names) {
    const auto it = defined.find(name);
    if (it == defined.end()) {
      Material m;
      m.name = name;
      mesh.materials.push_back(m);
      continue;
    }
    Material m = it->second.material;
    const fs::path& tex = it->second.texture;
    if (!tex.empty()) {
      auto& slot = textures[tex];
      if (!slot) slot = std::make_shared<const Texture>(load_texture(tex));
      m.texture = slot;
    }
    mesh.materials.push_back(std::move(m));
  }
  mesh.face_materials.resize(mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    mesh.face_materials[f] = obj.triangle_material[f] == kNone ? 0u : base + obj.triangle_material[f];
}

}  // namespace

Texture load_texture(const std::filesystem::path& file) {
  const Rgb8Image image = read_rgb8(file);
  Texture tex;
  tex.path = file.string();
  tex.width = image.width;
  tex.height = image.height;
  const auto& table = srgb_to_linear_table();
  tex.rgb.resize(image.rgb.size());
  for (size_t i = 0; i < image.rgb.size(); ++i) tex.rgb[i] = table[image.rgb[i]];
  return tex;
}

Mesh load_mesh(const std::filesystem::path& file) {
  check_exists(file);
  const Format format = format_of(file);
  std::string data = read_file(file);
  const size_t max_elements = data.size();
  Expected ex = scan(format, data, file);
  RawImporter importer(format == Format::obj ? 1 : 0, max_elements);
  try {
    read_with_openmesh(format, file, ex, importer);
  } catch (const Error& e) {
    // A bad "vt" line makes OpenMesh fail without saying where: say it.
    if (!ex.obj.deferred_error.empty()) fail(ex.obj.deferred_error + " (" + e.reason() + ")", file);
    throw;
  }
  if (!importer.error().empty()) fail(importer.error(), file);
  const size_t faces = importer.n_faces();
  Mesh mesh = importer.take_mesh(ex.colors_usable);
  if (format == Format::stl) {
    restore_stl_facets(mesh, ex, file);
  } else {
    check_counts(mesh, faces, ex, file);
  }
  if (format == Format::obj) apply_obj_surface(mesh, ex.obj, file);
  mesh.validate(file.string());
  return mesh;
}

void write_ply(const Mesh& mesh, const std::filesystem::path& file) {
  mesh.validate(file.string());
  if (mesh.positions.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    fail("too many vertices for PLY int indices", file);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) fail(std::string("cannot open file for writing: ") + std::strerror(errno), file);
  const std::string header = ply_header(mesh);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  write_ply_body(out, mesh);
  out.close();
  if (!out) {
    std::error_code ec;
    fs::remove(file, ec);
    fail("writing the file failed (disk full?)", file);
  }
}

}  // namespace sensorcl
