// The importer's byte form of a FileAsset (scene/asset_wire.hpp). Host byte order: both
// ends are the same build on the same machine. Layout: "SCLASSET1", up and forward axes,
// the textures (each once), the meshes (arrays with their counts; materials refer to
// textures by index, -1: none), then the nodes.
#include "sensorcl/scene/asset_wire.hpp"

#include <cmath>
#include <cstring>
#include <map>
#include <type_traits>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl::asset_io {

namespace {

constexpr std::string_view kMagic = "SCLASSET1";

class Writer {
public:
  // Plain values and Eigen's fixed-size matrices (standard layout, their coefficients only).
  template <class T>
    requires std::is_standard_layout_v<T>
  void put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put(const std::string& s) {
    put<uint64_t>(s.size());
    out_ += s;
  }
  template <class T>
  void put_array(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  std::string take() { return std::move(out_); }

private:
  std::string out_;
};

class Reader {
public:
  Reader(std::string_view bytes, const std::string& where) : bytes_(bytes), where_(where) {}

  template <class T>
    requires std::is_standard_layout_v<T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(static_cast<void*>(&v), bytes_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string get_string() {
    const size_t n = count(1);
    std::string s(bytes_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  template <class T>
  std::vector<T> get_array() {
    const size_t n = count(sizeof(T));
    std::vector<T> v(n);
    if (n) std::memcpy(static_cast<void*>(v.data()), bytes_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return v;
  }
  // A count of items of `size` bytes each that the remaining bytes can hold.
  size_t count(size_t size) {
    const uint64_t n = get<uint64_t>();
    if (n > (bytes_.size() - pos_) / std::max<size_t>(size, 1)) fail("a count exceeds the data");
    return size_t(n);
  }
  bool done() const { return pos_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error("the importer's output is malformed: " + what + " (at byte " + std::to_string(pos_) + ")", where_);
  }

private:
  void need(size_t n) {
    if (n > bytes_.size() - pos_) fail("it ends early");
  }
  std::string_view bytes_;
  std::string where_;
  size_t pos_ = 0;
};

// Arrays of these are copied as their coefficients.
static_assert(sizeof(Eigen::Vector3f) == 12 && sizeof(Eigen::Vector2f) == 8 && sizeof(Eigen::Matrix4d) == 128);

}  // namespace

std::string encode(const FileAsset& asset) {
  Writer w;
  w.put(std::string(kMagic));
  w.put<int32_t>(int32_t(asset.up));
  w.put<int32_t>(int32_t(asset.forward));
  w.put(asset.metres_per_unit);
  std::map<const Texture*, int32_t> texture_index;
  std::vector<const Texture*> textures;
  for (const Mesh& m : asset.meshes)
    for (const Material& mat : m.materials)
      if (mat.texture && texture_index.try_emplace(mat.texture.get(), int32_t(textures.size())).second)
        textures.push_back(mat.texture.get());
  w.put<uint64_t>(textures.size());
  for (const Texture* t : textures) {
    w.put(t->path);
    w.put(t->width);
    w.put(t->height);
    w.put_array(t->rgb);
  }
  w.put<uint64_t>(asset.meshes.size());
  for (size_t i = 0; i < asset.meshes.size(); ++i) {
    const Mesh& m = asset.meshes[i];
    w.put(asset.mesh_names[i]);
    w.put_array(m.positions);
    w.put_array(m.triangles);
    w.put_array(m.normals);
    w.put_array(m.colors);
    w.put_array(m.texcoords);
    w.put_array(m.face_materials);
    w.put<uint64_t>(m.materials.size());
    for (const Material& mat : m.materials) {
      w.put(mat.name);
      w.put(mat.albedo);
      w.put(mat.lidar_reflectance);
      w.put<int32_t>(mat.texture ? texture_index.at(mat.texture.get()) : -1);
    }
  }
  w.put<uint64_t>(asset.nodes.size());
  for (const FileNode& n : asset.nodes) {
    w.put(n.mesh);
    w.put(n.node_to_file.matrix());
    w.put<uint64_t>(n.names.size());
    for (const std::string& s : n.names) w.put(s);
  }
  return w.take();
}

FileAsset decode(std::string_view bytes, const std::string& where) {
  Reader r(bytes, where);
  if (r.get_string() != kMagic) r.fail("no SCLASSET1 header");
  FileAsset out;
  const auto axis = [&r] {
    const int32_t a = r.get<int32_t>();
    if (a < int32_t(Axis::pos_x) || a > int32_t(Axis::neg_z)) r.fail("an axis out of range");
    return Axis(a);
  };
  out.up = axis();
  out.forward = axis();
  out.metres_per_unit = r.get<double>();
  if (!(std::isfinite(out.metres_per_unit) && out.metres_per_unit > 0)) r.fail("a unit that is not > 0");
  // Counts of records are bounded by their smallest encoding, so that no count can make
  // this allocate more than a small multiple of the bytes it was given.
  std::vector<std::shared_ptr<const Texture>> textures(r.count(24));
  for (auto& t : textures) {
    Texture tex;
    tex.path = r.get_string();
    tex.width = r.get<uint32_t>();
    tex.height = r.get<uint32_t>();
    tex.rgb = r.get_array<float>();
    tex.validate(where);
    t = std::make_shared<const Texture>(std::move(tex));
  }
  out.meshes.resize(r.count(64));
  for (Mesh& m : out.meshes) {
    out.mesh_names.push_back(r.get_string());
    m.positions = r.get_array<Eigen::Vector3f>();
    m.triangles = r.get_array<std::array<uint32_t, 3>>();
    m.normals = r.get_array<Eigen::Vector3f>();
    m.colors = r.get_array<Eigen::Vector3f>();
    m.texcoords = r.get_array<std::array<Eigen::Vector2f, 3>>();
    m.face_materials = r.get_array<uint32_t>();
    m.materials.resize(r.count(28));
    for (Material& mat : m.materials) {
      mat.name = r.get_string();
      mat.albedo = r.get<Eigen::Vector3f>();
      mat.lidar_reflectance = r.get<float>();
      const int32_t t = r.get<int32_t>();
      if (t < -1 || t >= int32_t(textures.size())) r.fail("a texture index out of range");
      if (t >= 0) mat.texture = textures[size_t(t)];
      if (!mat.albedo.allFinite() || !std::isfinite(mat.lidar_reflectance)) r.fail("a non-finite material value");
    }
    for (uint32_t f : m.face_materials)
      if (f >= m.materials.size()) r.fail("a face material out of range");
    m.validate(where + ", mesh \"" + out.mesh_names.back() + "\"");
  }
  out.nodes.resize(r.count(140));
  for (FileNode& n : out.nodes) {
    n.mesh = r.get<uint32_t>();
    if (n.mesh >= out.meshes.size()) r.fail("a node refers to a mesh out of range");
    n.node_to_file.matrix() = r.get<Eigen::Matrix4d>();
    if (!n.node_to_file.matrix().allFinite()) throw Error("a node transform is not finite", where);
    n.names.resize(r.count(8));
    for (std::string& s : n.names) s = r.get_string();
  }
  if (out.nodes.empty()) r.fail("no node places a mesh");
  if (!r.done()) r.fail("bytes after the end");
  return out;
}

}  // namespace sensorcl::asset_io
