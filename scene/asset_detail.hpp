#pragma once
// Internal to scene/asset.cpp and scene/asset_assimp.cpp; not installed. What a reader
// gives before the import options: meshes and nodes in the file's own units and axes.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sensorcl/scene/asset.hpp"

namespace sensorcl::asset_io {

struct FileNode {
  uint32_t mesh = 0;
  Eigen::Affine3d node_to_file = Eigen::Affine3d::Identity();  // the node's world transform
  std::vector<std::string> names;  // the node's name, then its ancestors' up to the root
};

struct FileAsset {
  std::vector<Mesh> meshes;
  std::vector<std::string> mesh_names;
  std::vector<FileNode> nodes;
  Axis up = Axis::pos_z, forward = Axis::pos_x;  // the format's convention (auto_detect)
  double metres_per_unit = 1.0;  // the unit the file declares (FBX UnitScaleFactor), else 1
};

// True for the extensions Assimp reads that load_mesh does not (case-insensitive).
bool read_by_assimp(const std::filesystem::path& file);
// Throws sensorcl::Error (where = the file) as import_asset documents. read_with_assimp runs
// read_in_process in the importer process (scene/asset_importer.cpp), which is the only
// caller of read_in_process (scene/asset_assimp.cpp).
FileAsset read_with_assimp(const std::filesystem::path& file, double timeout_s);
FileAsset read_in_process(const std::filesystem::path& file);

}  // namespace sensorcl::asset_io
