// Running OpenMesh's readers: RawImporter records what a reader delivers (vertices, faces,
// normals, colours) without building a halfedge mesh, so no face is refused as "complex";
// ConsoleCapture keeps OpenMesh's console output off stderr and in the error message.
#include <algorithm>
#include <mutex>
#include <sstream>
#include <type_traits>

#include <OpenMesh/Core/IO/IOInstances.hh>  // makes sure every reader module is linked in
#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include "sensorcl/scene/mesh_io_detail.hpp"

namespace sensorcl::mesh_io {
namespace {

using OpenMesh::FaceHandle;
using OpenMesh::VertexHandle;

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
  // Asked for only from the PLY reader (u v, s t): OBJ texture coordinates come from the scan.
  void set_texcoord(VertexHandle v, const OpenMesh::Vec2f& uv) override {
    store(texcoords_, has_texcoord_, v, Eigen::Vector2f(uv[0], uv[1]));
  }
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
  size_t n_faces() const override { return face_count_; }
  size_t n_edges() const override { return 0; }
  void reserve(unsigned int vertices, unsigned int, unsigned int faces) override {
    positions_.reserve(std::min<size_t>(vertices, max_elements_));
    faces_.start.reserve(std::min<size_t>(faces, max_elements_));
  }

  // The first bad face the reader reported, or empty.
  std::string error() const {
    if (bad_faces_ <= 1) return error_;
    return error_ + " (and " + std::to_string(bad_faces_ - 1) + " more bad faces)";
  }
  OpenMeshResult take(bool colors_usable);

private:
  bool valid(VertexHandle v) const { return v.idx() >= 0 && index(v) < positions_.size(); }
  static size_t index(VertexHandle v) { return static_cast<size_t>(v.idx()); }
  void note_error(const std::string& what);
  template <class Value>
  void store(std::vector<Value>& values, std::vector<uint8_t>& has, VertexHandle v, const std::type_identity_t<Value>& value);
  void store_byte_color(VertexHandle v, unsigned char r, unsigned char g, unsigned char b) {
    store(colors_, has_color_, v, Eigen::Vector3f(r, g, b) / 255.0f);
  }
  bool covers_used_vertices(const std::vector<uint8_t>& has) const;
  template <class Value>
  void keep_if_complete(std::vector<Value>& values, const std::vector<uint8_t>& has,
                        const std::type_identity_t<Value>& fill,
                        std::vector<Value>& out, const char* what);

  int index_base_;
  size_t max_elements_;
  std::vector<Eigen::Vector3f> positions_;
  Polygons faces_;
  size_t face_count_ = 0;  // bad faces included
  // Filled lazily, only if the reader reports normals, colours or texture coordinates at all.
  std::vector<Eigen::Vector3f> normals_, colors_;
  std::vector<Eigen::Vector2f> texcoords_;
  std::vector<uint8_t> has_normal_, has_color_, has_texcoord_;
  std::string error_;
  size_t bad_faces_ = 0;
  std::vector<std::string> dropped_;
};

// Records the face as the reader delivers it, whatever it shares with others.
// Every supported reader adds all vertices before the first face, so indices are checked
// here against the final vertex count.
FaceHandle RawImporter::add_face(const VHandles& corners) {
  const size_t face = face_count_++;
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
  faces_.start.push_back(faces_.start.back() + corners.size());
  for (const VertexHandle& v : corners) faces_.corners.push_back(static_cast<uint32_t>(v.idx()));
  return handle;
}

void RawImporter::note_error(const std::string& what) {
  if (bad_faces_++ == 0) error_ = what;
}

template <class Value>
void RawImporter::store(std::vector<Value>& values, std::vector<uint8_t>& has, VertexHandle v,
                        const std::type_identity_t<Value>& value) {
  if (!valid(v)) return;
  if (values.size() < positions_.size()) {
    values.resize(positions_.size(), Value::Zero());
    has.resize(positions_.size(), 0);
  }
  values[index(v)] = value;
  has[index(v)] = 1;
}

bool RawImporter::covers_used_vertices(const std::vector<uint8_t>& has) const {
  if (has.empty()) return false;
  for (uint32_t v : faces_.corners)
    if (v >= has.size() || !has[v]) return false;
  return true;
}

// A per-vertex attribute is kept when every vertex a triangle uses has one; vertices no
// triangle uses get `fill`, the default Mesh::append uses too.
template <class Value>
void RawImporter::keep_if_complete(std::vector<Value>& values, const std::vector<uint8_t>& has,
                                   const std::type_identity_t<Value>& fill,
                                   std::vector<Value>& out, const char* what) {
  if (!covers_used_vertices(has)) {
    if (!has.empty()) dropped_.push_back(what);
    return;
  }
  values.resize(positions_.size(), fill);
  for (size_t i = 0; i < has.size(); ++i)
    if (!has[i]) values[i] = fill;
  out = std::move(values);
}

OpenMeshResult RawImporter::take(bool colors_usable) {
  OpenMeshResult result;
  Mesh& mesh = result.mesh;
  keep_if_complete(normals_, has_normal_, Eigen::Vector3f::Zero(), mesh.normals, "normals");
  if (colors_usable) keep_if_complete(colors_, has_color_, Eigen::Vector3f::Ones(), mesh.colors, "colours");
  else if (!has_color_.empty()) dropped_.push_back("colours");
  keep_if_complete(texcoords_, has_texcoord_, Eigen::Vector2f::Zero(), result.vertex_texcoords,
                   "texture coordinates");
  mesh.positions = std::move(positions_);
  result.faces = std::move(faces_);
  result.error = error();
  result.dropped = dropped_;
  return result;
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

std::mutex& openmesh_mutex() {
  static std::mutex m;
  return m;
}

// PLY and STL are read from the checked bytes in memory: PLY because its header was
// rewritten, STL so that OpenMesh reads it as binary or ASCII exactly as the scan did. OBJ
// and OFF are read from the file (OpenMesh's stream variants of those readers use state left
// over from the previous file).
void read_into(Format format, const fs::path& file, Expected& ex, RawImporter& importer) {
  // OpenMesh's reader singletons keep per-file state in mutable members.
  std::lock_guard<std::mutex> lock(openmesh_mutex());
  ConsoleCapture console;
  OpenMesh::IO::Options options;
  options += OpenMesh::IO::Options::VertexNormal;
  options += OpenMesh::IO::Options::VertexColor;
  if (format == Format::ply || format == Format::off) options += OpenMesh::IO::Options::VertexTexCoord;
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

}  // namespace

OpenMeshResult read_with_openmesh(Format format, const fs::path& file, Expected& ex, size_t max_elements) {
  RawImporter importer(format == Format::obj ? 1 : 0, max_elements);
  read_into(format, file, ex, importer);
  return importer.take(ex.colors_usable);
}

}  // namespace sensorcl::mesh_io
