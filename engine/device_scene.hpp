#pragma once
// A scene's buffers on one device. Each device holds its own copy; sync()
// uploads the geometry only when meshes were added and the top level (a few
// kilobytes) when instances moved.
#include <cstdint>

#include "engine/device_set.hpp"
#include "scene/scene.hpp"

namespace sensorcl {

class DeviceScene {
public:
  explicit DeviceScene(Device& device);

  // Blocking upload of whatever changed since the last sync.
  void sync(const Scene& scene);
  // Sets the six SCL_SCENE_PARAMS arguments of `kernel` starting at `first`.
  void set_args(cl::Kernel& kernel, cl_uint first) const;

  Device& device() const { return *device_; }
  uint64_t uploaded_bytes() const { return uploaded_bytes_; }

private:
  template <class T>
  void upload(cl::Buffer& buffer, size_t& capacity, const std::vector<T>& data);

  Device* device_;
  uint64_t geometry_version_ = ~uint64_t(0);
  uint64_t top_version_ = ~uint64_t(0);
  uint32_t top_count_ = 0;
  cl::Buffer top_, instances_, nodes_, tris_, tri_ids_;
  size_t top_cap_ = 0, instances_cap_ = 0, nodes_cap_ = 0, tris_cap_ = 0, tri_ids_cap_ = 0;
  uint64_t uploaded_bytes_ = 0;
};

}  // namespace sensorcl
