// OBJ files (Wavefront), and their MTL material libraries.
//
// Accepted: "v x y z [r g b]" vertices (colours only when every vertex has them), "vn",
// "vt u [v]", "f" faces of >= 3 corners as "v", "v/vt", "v//vn" or "v/vt/vn" with 1-based or
// relative (negative) indices (corners may repeat: keyhole faces), "usemtl NAME" ("usemtl"
// alone: a warning, then the default material) and "mtllib a.mtl ...". Other statements (o, g,
// s, l, p, ...) are ignored. Of an MTL: newmtl, Kd and map_Kd (a PNG or JPEG). What OpenMesh's
// OBJ reader would quietly get wrong (a vertex it cannot parse, a non-finite number, an index
// out of range) is an error here, with the line.
#include <algorithm>
#include <map>
#include <memory>
#include <system_error>

#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/engine/base/text_encoding.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/mesh_io_detail.hpp"

namespace sensorcl::mesh_io {
namespace {

// ---------------------------------------------------------------------------------------
// OBJ scan: OpenMesh's OBJ reader skips "v" lines it cannot parse (shifting every later
// index), drops repeated corners of a face (a keyhole's bridge) and ignores face entries it
// cannot parse, and none of that is visible afterwards. So every "v", "vn" and "f" line is
// checked here, and the faces are taken from here (obj_faces checks them against OpenMesh's).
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

// A face's corners (1-based, relative indices resolved) and their "vt" indices. Corners may
// repeat (a keyhole's bridge): the face is taken from here, not from OpenMesh's reader,
// which drops repeated corners.
void check_obj_face(const std::vector<string_view>& t, size_t vertices_so_far, size_t line,
                    const fs::path& file, Expected& ex, uint32_t material) {
  ObjSurface& obj = ex.obj;
  std::vector<uint32_t> corners;
  for (size_t i = 1; i < t.size() && t[i][0] != '#'; ++i) {
    long long v = 0;
    if (!parse_int(t[i].substr(0, t[i].find('/')), v) || v == 0)
      fail(at_line(line) + "malformed face vertex " + quote(t[i]), file);
    if (v < 0) v += static_cast<long long>(vertices_so_far) + 1;
    if (v <= 0) fail(at_line(line) + "face vertex " + quote(t[i]) + " refers to a vertex before the first", file);
    if (v > std::numeric_limits<int32_t>::max())  // OpenMesh reads indices as int
      fail(at_line(line) + "face vertex " + quote(t[i]) + " is out of range", file);
    if (size_t(v) > obj.max_vertex) obj.max_vertex = size_t(v), obj.max_vertex_line = line;
    corners.push_back(static_cast<uint32_t>(v - 1));
    const long long uv = obj_corner_texcoord(t[i], obj.texcoords.size(), line, file);
    if (size_t(uv) > obj.max_texcoord) obj.max_texcoord = size_t(uv), obj.max_texcoord_line = line;
    obj.corner_texcoords.push_back(uv > 0 ? static_cast<uint32_t>(uv - 1) : kNone);
  }
  if (corners.size() < 3)
    fail(at_line(line) + "face has " + std::to_string(corners.size()) + " vertices (needs at least 3)", file);
  obj.faces.add(corners);
  obj.face_material.push_back(material);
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

}  // namespace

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
      if (name.empty())  // harmless: what follows gets the default material, as before any usemtl
        log_warning(file.string(), ": ", at_line(lines.number()), "usemtl without a material name; ",
                    "the faces after it get the default material");
      material = name.empty() ? kNone : obj_material(name, ex.obj);
    } else if (t[0] == "mtllib") {
      for (size_t i = 1; i < t.size() && t[i][0] != '#'; ++i) ex.obj.libraries.emplace_back(t[i], lines.number());
    }
  }
  if (ex.obj.max_vertex > vertices)
    fail(at_line(ex.obj.max_vertex_line) + "face refers to vertex " + std::to_string(ex.obj.max_vertex) +
             " but the file has " + std::to_string(vertices) + " vertices",
         file);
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

namespace {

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

// Every library that exists; the first definition of a name counts.
std::map<std::string, MtlMaterial> read_libraries(const ObjSurface& obj, const fs::path& file) {
  std::map<std::string, MtlMaterial> defined;
  for (const auto& [name, line] : obj.libraries) {
    const fs::path lib = resolve(file.parent_path(), name);
    std::error_code ec;
    if (!fs::is_regular_file(lib, ec)) {  // a missing library leaves its names undefined
      log_warning(file.string(), ": line ", line, ": material library '", name,
                  "' not found; the materials it defines get default properties");
      continue;
    }
    for (MtlMaterial& m : read_mtl(lib)) defined.try_emplace(m.material.name, std::move(m));
  }
  return defined;
}

// Mesh::materials and the base index of the usemtl names among them.
uint32_t set_obj_materials(Mesh& mesh, const ObjSurface& obj, const fs::path& file) {
  const std::map<std::string, MtlMaterial> defined = read_libraries(obj, file);
  // Materials: the default one for faces before any usemtl (only if there are such), then
  // one per usemtl name in order of first use; unknown names get default properties.
  const bool untagged = std::find(obj.face_material.begin(), obj.face_material.end(), kNone) !=
                        obj.face_material.end();
  mesh.materials.clear();
  if (untagged) mesh.materials.push_back(Material{});
  const auto base = static_cast<uint32_t>(mesh.materials.size());
  std::map<fs::path, std::shared_ptr<const Texture>> textures;
  for (const std::string& name : obj.names) {
    const auto it = defined.find(name);
    if (it == defined.end()) {
      log_warning(file.string(), ": material '", name, "' is defined by no material library; default properties");
      Material m;
      m.name = name;
      mesh.materials.push_back(m);
      continue;
    }
    Material m = it->second.material;
    const fs::path& tex = it->second.texture;
    if (!tex.empty() && !fs::exists(tex)) {  // as harmless as a missing library: the colour stays
      log_warning(file.string(), ": texture ", tex.string(), " of material '", name,
                  "' not found; the material keeps its colour");
    } else if (!tex.empty() && !png_or_jpeg_file(tex)) {
      log_warning(file.string(), ": texture ", tex.string(), " of material '", name,
                  "' is neither PNG nor JPEG (the formats SensorCL decodes); the material keeps its colour");
    } else if (!tex.empty()) {
      auto& slot = textures[tex];
      if (!slot) slot = std::make_shared<const Texture>(load_texture(tex));
      m.texture = slot;
    }
    mesh.materials.push_back(std::move(m));
  }
  return base;
}

}  // namespace

const Polygons& obj_faces(const ObjSurface& obj, const Polygons& read, const fs::path& file) {
  size_t r = 0;
  std::vector<uint32_t> unique;
  for (size_t f = 0; f < obj.faces.size(); ++f) {
    unique.clear();
    for (uint32_t v : obj.faces.face(f))  // first occurrences, as OpenMesh keeps them
      if (std::find(unique.begin(), unique.end(), v) == unique.end()) unique.push_back(v);
    if (unique.size() < 3) continue;  // OpenMesh drops it; the scan keeps it
    const auto got = r < read.size() ? read.face(r) : std::span<const uint32_t>();
    if (!std::equal(unique.begin(), unique.end(), got.begin(), got.end()))
      fail("OpenMesh's OBJ reader disagrees with the file at face " + std::to_string(f) + " (counting from 0)", file);
    ++r;
  }
  if (r != read.size()) fail("OpenMesh's OBJ reader delivered more faces than the file has", file);
  return obj.faces;
}

void apply_obj_surface(Mesh& mesh, const ObjSurface& obj, const std::vector<std::array<uint32_t, 3>>& corners,
                       const std::vector<uint32_t>& face_of, const fs::path& file) {
  if (!obj.deferred_error.empty()) fail(obj.deferred_error, file);
  const bool any_uv = std::any_of(obj.corner_texcoords.begin(), obj.corner_texcoords.end(),
                                  [](uint32_t i) { return i != kNone; });
  if (any_uv) {
    mesh.texcoords.resize(corners.size());
    for (size_t t = 0; t < corners.size(); ++t)
      for (size_t c = 0; c < 3; ++c) {
        const uint32_t i = obj.corner_texcoords[corners[t][c]];
        mesh.texcoords[t][c] = i == kNone ? Eigen::Vector2f::Zero() : obj.texcoords[i];
      }
  }
  if (obj.names.empty()) return;
  const uint32_t base = set_obj_materials(mesh, obj, file);
  mesh.face_materials.resize(corners.size());
  for (size_t t = 0; t < corners.size(); ++t) {
    const uint32_t m = obj.face_material[face_of[t]];
    mesh.face_materials[t] = m == kNone ? 0u : base + m;
  }
}

}  // namespace sensorcl::mesh_io
