#pragma once
// A scene's buffers on one device. Each device holds its own copy: the
// geometry (uploaded once, when meshes were added) and a few resident top
// levels, each the instance transforms of one moment. Sensors whose frames
// start at the same moment share a top level, so the device uploads it once
// per update point, not once per sensor.
#include <cstdint>
#include <vector>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/scene/scene.hpp"

namespace sensorcl {

// Kernel arguments taken by SCL_SCENE_PARAMS (kernels/raycast.h).
constexpr cl_uint SCL_SCENE_ARG_COUNT = 15;

class DeviceScene {
public:
  explicit DeviceScene(Device& device, size_t resident_top_levels = 4);

  // Blocking upload of whatever changed since the last sync, using the
  // scene's own instance transforms (tools, tests, single-moment use).
  void sync(const Scene& scene);
  // Geometry only; top levels come through use_top_level().
  void sync_geometry(const Scene& scene);
  // Makes the top level identified by `key` current, uploading `pack` only
  // when it is not resident. Returns true when it uploaded.
  bool use_top_level(uint64_t key, const TopLevelPack& pack);

  // Sets the SCL_SCENE_ARG_COUNT arguments of SCL_SCENE_PARAMS starting at `first`.
  void set_args(cl::Kernel& kernel, cl_uint first) const;

  Device& device() const { return *device_; }
  uint64_t uploaded_bytes() const { return uploaded_bytes_; }
  uint64_t top_level_uploads() const { return top_uploads_; }

private:
  struct Slot {
    uint64_t key = ~uint64_t(0);
    uint64_t last_used = 0;
    uint32_t node_count = 0;
    cl::Buffer nodes, instances, shading, motions;
    size_t nodes_cap = 0, instances_cap = 0, shading_cap = 0, motions_cap = 0;
  };
  template <class T>
  void upload(cl::Buffer& buffer, size_t& capacity, const std::vector<T>& data);

  Device* device_;
  uint64_t geometry_version_ = ~uint64_t(0);
  uint64_t scene_top_version_ = ~uint64_t(0);
  cl::Buffer nodes_, tris_, tri_ids_, tri_materials_, materials_;
  size_t nodes_cap_ = 0, tris_cap_ = 0, tri_ids_cap_ = 0, tri_materials_cap_ = 0, materials_cap_ = 0;
  cl::Buffer tri_colors_, tri_uvs_, tri_normals_, textures_, texels_;  // shade-time data
  size_t tri_colors_cap_ = 0, tri_uvs_cap_ = 0, tri_normals_cap_ = 0, textures_cap_ = 0, texels_cap_ = 0;
  std::vector<Slot> slots_;
  size_t current_ = 0;
  uint64_t clock_ = 0;
  uint64_t uploaded_bytes_ = 0;
  uint64_t top_uploads_ = 0;
};

}  // namespace sensorcl
