// PLY files (Stanford polygon format): reading, and writing binary PLY.
//
// Accepted: ascii, binary_little_endian and binary_big_endian; a vertex element with x, y, z
// (and optionally nx ny nz, red green blue [alpha] as 8-bit or float values, texture
// coordinates u v, s t or texture_u texture_v); a face element whose first property is the
// vertex_indices (or vertex_index) list; other elements before or after, comment/obj_info
// lines, and free-text lines that declare nothing (a warning). The header is parsed and the body walked here, so that
// truncation, absurd list counts and layouts OpenMesh 9's reader would misread are errors;
// OpenMesh then reads a copy with a canonical header.
#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/engine/base/text_encoding.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/mesh_io_detail.hpp"

namespace sensorcl::mesh_io {
namespace {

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

// A header line that declares something, or means to: a keyword in other letter case
// ("Element"), or a type or "list" among its words ("propety float x"). Skipping one would
// misread the body.
bool looks_like_declaration(const std::vector<string_view>& t) {
  const std::string first = lower(t[0]);
  if (first == "comment" || first == "obj_info") return false;  // "Comment ...": a comment all the same
  for (const char* keyword : {"ply", "format", "element", "property", "end_header"})
    if (first == keyword) return true;
  return std::any_of(t.begin(), t.end(), [](string_view w) { return w == "list" || ply_type(w) != nullptr; });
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
  } else if (looks_like_declaration(t)) {
    fail(at_line(line) + "unexpected PLY header line starting with " + quote(t[0]) +
             " (a misspelt declaration: reading on would misread the body)",
         file);
  } else {
    // Some exporters write free text without "comment" ("Created by Blender3D"): skipping
    // it loses nothing of the layout.
    log_warning(file.string(), ": ", at_line(line), "PLY header line starting with ", quote(t[0]),
                " is no declaration; read as a comment");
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

// Texture coordinates by another name (texture_u texture_v: Blender, MeshLab) become u v,
// which OpenMesh's reader knows (as it knows s t), when the vertex has no u v or s t.
void name_texcoords(PlyElement& vertex) {
  for (const char* name : {"u", "v", "s", "t"})
    if (find_property(vertex, name)) return;
  for (PlyProperty& p : vertex.properties)
    if (p.name == "texture_u" || p.name == "texture_v") p.name = p.name.substr(8);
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

}  // namespace

uint64_t read_unsigned(string_view data, size_t pos, int size, bool big_endian) {
  uint64_t v = 0;
  for (int i = 0; i < size; ++i) {
    const int byte = big_endian ? i : size - 1 - i;
    v = (v << 8) | static_cast<unsigned char>(data[pos + static_cast<size_t>(byte)]);
  }
  return v;
}

namespace {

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
}  // namespace


namespace {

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
}  // namespace

Expected scan_ply(std::string& data, const fs::path& file) {
  PlyHeader h = parse_ply_header(data, file);
  find_ply_elements(h, file);
  name_texcoords(h.elements[h.vertex]);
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

namespace {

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
}  // namespace

}  // namespace sensorcl::mesh_io

namespace sensorcl {

using namespace mesh_io;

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
