#include "sensorcl/engine/device_scene.hpp"

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {
// Keys of top levels that come from Scene::top_level() (not from snapshots).
constexpr uint64_t kSceneTopKey = ~uint64_t(0) - 1;
}  // namespace

DeviceScene::DeviceScene(Device& device, size_t resident_top_levels)
    : device_(&device), slots_(std::max<size_t>(resident_top_levels, 1)) {}

// Grows the buffer when needed (never to zero bytes: OpenCL forbids empty
// buffers, and kernels never read past the counts they are given).
template <class T>
void DeviceScene::upload(cl::Buffer& buffer, size_t& capacity, const std::vector<T>& data) {
  const size_t bytes = std::max<size_t>(data.size() * sizeof(T), sizeof(T));
  try {
    if (bytes > capacity) {
      buffer = cl::Buffer(device_->context(), CL_MEM_READ_ONLY, bytes);
      capacity = bytes;
    }
    if (!data.empty())
      device_->queue().enqueueWriteBuffer(buffer, CL_TRUE, 0, data.size() * sizeof(T), data.data());
  } catch (const cl::Error& e) {
    throw opencl_error("scene upload of " + std::to_string(bytes) + " bytes", e, device_->label());
  }
  uploaded_bytes_ += data.size() * sizeof(T);
}

void DeviceScene::sync_geometry(const Scene& scene) {
  if (scene.geometry_version() == geometry_version_) return;
  const GeometryPack& g = scene.geometry();
  upload(nodes_, nodes_cap_, g.nodes);
  upload(tris_, tris_cap_, g.triangles);
  upload(tri_ids_, tri_ids_cap_, g.triangle_ids);
  upload(tri_materials_, tri_materials_cap_, g.triangle_materials);
  upload(materials_, materials_cap_, g.materials);
  upload(tri_colors_, tri_colors_cap_, g.triangle_colors);
  upload(tri_uvs_, tri_uvs_cap_, g.triangle_uvs);
  upload(tri_normals_, tri_normals_cap_, g.triangle_normals);
  upload(textures_, textures_cap_, g.textures);
  upload(texels_, texels_cap_, g.texels);
  geometry_version_ = scene.geometry_version();
  for (Slot& s : slots_) s.key = ~uint64_t(0);  // instances refer to mesh roots
  scene_top_version_ = ~uint64_t(0);
}

void DeviceScene::sync(const Scene& scene) {
  sync_geometry(scene);
  if (scene.top_level_version() != scene_top_version_) {
    for (Slot& s : slots_)
      if (s.key == kSceneTopKey) s.key = ~uint64_t(0);
    scene_top_version_ = scene.top_level_version();
  }
  use_top_level(kSceneTopKey, scene.top_level());
}

bool DeviceScene::use_top_level(uint64_t key, const TopLevelPack& pack) {
  ++clock_;
  for (size_t i = 0; i < slots_.size(); ++i)
    if (slots_[i].key == key) {
      current_ = i;
      slots_[i].last_used = clock_;
      return false;
    }
  size_t victim = 0;
  for (size_t i = 1; i < slots_.size(); ++i)
    if (slots_[i].last_used < slots_[victim].last_used) victim = i;
  Slot& s = slots_[victim];
  upload(s.nodes, s.nodes_cap, pack.nodes);
  upload(s.instances, s.instances_cap, pack.instances);
  upload(s.shading, s.shading_cap, pack.shading);
  upload(s.motions, s.motions_cap, pack.motions);
  s.node_count = static_cast<uint32_t>(pack.nodes.size());
  s.key = key;
  s.last_used = clock_;
  current_ = victim;
  ++top_uploads_;
  return true;
}

void DeviceScene::set_args(cl::Kernel& kernel, cl_uint first) const {
  const Slot& s = slots_[current_];
  if (geometry_version_ == ~uint64_t(0) || s.key == ~uint64_t(0))
    throw Error("scene used on a device before sync()", device_->label());
  set_kernel_args(kernel, first, s.nodes, s.node_count, s.instances, nodes_, tris_, tri_ids_, tri_materials_,
                  materials_, s.motions, s.shading, tri_colors_, tri_uvs_, tri_normals_, textures_, texels_);
}

}  // namespace sensorcl
