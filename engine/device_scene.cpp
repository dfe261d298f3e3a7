#include "engine/device_scene.hpp"

#include "engine/error.hpp"

namespace sensorcl {

DeviceScene::DeviceScene(Device& device) : device_(&device) {}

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
    throw Error("scene upload of " + std::to_string(bytes) + " bytes failed (" +
                    std::to_string(e.err()) + ")",
                device_->label());
  }
  uploaded_bytes_ += data.size() * sizeof(T);
}

void DeviceScene::sync(const Scene& scene) {
  if (scene.geometry_version() != geometry_version_) {
    const GeometryPack& g = scene.geometry();
    upload(nodes_, nodes_cap_, g.nodes);
    upload(tris_, tris_cap_, g.triangles);
    upload(tri_ids_, tri_ids_cap_, g.triangle_ids);
    geometry_version_ = scene.geometry_version();
    top_version_ = ~uint64_t(0);  // instances refer to mesh roots
  }
  if (scene.top_level_version() != top_version_) {
    const TopLevelPack& t = scene.top_level();
    upload(top_, top_cap_, t.nodes);
    upload(instances_, instances_cap_, t.instances);
    top_count_ = static_cast<uint32_t>(t.nodes.size());
    top_version_ = scene.top_level_version();
  }
}

void DeviceScene::set_args(cl::Kernel& kernel, cl_uint first) const {
  if (geometry_version_ == ~uint64_t(0))
    throw Error("scene used on a device before sync()", device_->label());
  kernel.setArg(first + 0, top_);
  kernel.setArg(first + 1, top_count_);
  kernel.setArg(first + 2, instances_);
  kernel.setArg(first + 3, nodes_);
  kernel.setArg(first + 4, tris_);
  kernel.setArg(first + 5, tri_ids_);
}

}  // namespace sensorcl
