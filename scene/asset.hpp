#pragma once
// Assets: a model file as mesh assets and the instances that place them, with the import
// options that put a file's units and axes into SensorCL's (metres; x forward, y left, z up).
//
//   ImportOptions options;
//   options.scale = 0.01f;                       // a model in centimetres
//   options.class_ids = {{"car", 10}, {"wheel", 11}};
//   const Asset asset = import_asset("truck.glb", options);
//   add_asset(scene, asset, placement);          // one mesh asset per file mesh, one instance per node
//
// glTF 2.0 (.gltf, .glb), COLLADA (.dae), FBX (.fbx) and 3DS (.3ds) are read through Assimp
// (scene/asset_assimp.cpp); OBJ, PLY, STL and OFF through load_mesh (scene/mesh_io.hpp), as
// one mesh with one instance.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/scene/mesh.hpp"
#include "sensorcl/scene/scene.hpp"

namespace sensorcl {

// A signed coordinate axis of a model file.
enum class Axis { auto_detect, pos_x, neg_x, pos_y, neg_y, pos_z, neg_z };

struct SENSORCL_API ImportOptions {
  // File units to metres: 0.01 for centimetres, 0.0254 for inches. > 0, finite. With
  // file_units, on top of the unit the file declares: FBX's UnitScaleFactor (centimetres by
  // default, so an FBX in cm comes out in metres with scale 1); COLLADA's <unit> Assimp
  // applies itself; glTF is in metres; OBJ, PLY, STL, OFF and 3DS declare none.
  float scale = 1.0f;
  bool file_units = true;
  // The file's up and forward axes, turned onto +z and +x. auto_detect: the format's
  // convention: glTF is Y-up facing +Z (its specification), COLLADA as Assimp gives it
  // (Y-up, +Z forward), FBX from its UpAxis/FrontAxis header where present (else as glTF),
  // OBJ, PLY, STL, OFF and 3DS as stored (Z-up, +X forward). An auto forward axis parallel
  // to the given up axis becomes +x (or +y when up is along x). Up and forward must be
  // perpendicular.
  Axis up = Axis::auto_detect;
  Axis forward = Axis::auto_detect;
  // Reverses every triangle's corner order (files whose faces wind clockwise).
  bool flip_winding = false;
  // none: the file's origin stays the asset's origin. centre: the centre of the imported
  // bounding box (all instances) moves to the origin. base: the centre of the box's bottom
  // face does, so a vehicle or a person stands on z = 0 at its footprint's centre.
  enum class Recentre { none, centre, base } recentre = Recentre::none;
  // Semantic classes from names: a key matches a name equal to it, or beginning with it
  // followed by a character that is neither a letter nor a digit ("car" matches "Car.001"
  // and "car_body", not "cart"), case-insensitively; the longest matching key wins. An
  // instance tries its node's name, then each ancestor's up to the root, then its mesh's,
  // then its material's; the first name that matches gives its class id, else
  // default_class_id.
  std::vector<std::pair<std::string, uint32_t>> class_ids{};
  uint32_t default_class_id = 0;
  // Lidar reflectance per material, by the same name matching. Materials of the Assimp
  // formats without a match take the luminance of their base colour factor times their
  // texture's mean luminance (a diffuse surface's visible albedo as the stand-in for its
  // near-infrared one); OBJ materials keep Material's default.
  std::vector<std::pair<std::string, float>> lidar_reflectance{};
  // How long the importer process may take on an Assimp format before it is stopped and
  // the import fails with an Error (a parser stuck on a malformed file). > 0.
  double timeout_s = 600;

  // Throws sensorcl::Error naming `where` for a scale that is not > 0 and finite, for up
  // and forward axes that are parallel, for reflectances outside 0..1 or a timeout <= 0.
  void validate(const std::string& where) const;
};

// One placement of an asset mesh: a node of the file.
struct SENSORCL_API AssetInstance {
  uint32_t mesh = 0;  // index into Asset::meshes
  // Rigid (rotation and translation): scales, shears and mirrors of the file's node
  // transforms and of ImportOptions::scale are baked into the mesh, which is then the
  // instance's own copy.
  Eigen::Affine3f object_to_asset = Eigen::Affine3f::Identity();
  std::string name{};  // the node's path from the root, "/"-separated ("truck/wheel_fl")
  uint32_t class_id = 0;
};

struct SENSORCL_API Asset {
  std::filesystem::path file;
  std::vector<Mesh> meshes;
  std::vector<std::string> mesh_names;  // parallel to meshes
  std::vector<AssetInstance> instances;

  size_t triangle_count() const;  // over meshes (each once, however many instances)
  // Every instance in asset space as one mesh (materials kept).
  Mesh flatten() const;
};

// Reads a model file into meshes and instances, with the options applied. Every triangle
// of the file's triangle, quad and polygon primitives is kept (Assimp's triangulation for
// the Assimp formats, scene/triangulate.hpp for the others); point and line primitives
// are dropped with a warning. Materials: base colour factor (glTF) or diffuse colour as
// albedo, the base colour or diffuse texture (embedded in the file or beside it, PNG or
// JPEG) with the texture coordinates it names, vertex colours and normals. A missing
// texture file, or one in another format (TGA, BMP, DDS...), is a warning (the material
// keeps its colour), as a missing OBJ material library is. Throws sensorcl::Error (where = the file) for a missing file, an unsupported
// extension, a file Assimp rejects, crashes on or takes longer than timeout_s on, a corrupt texture, non-finite vertices,
// out-of-range indices and a file without triangles.
//
// The Assimp formats are read in a child process, sensorcl-import (installed beside the
// library as ../libexec/sensorcl-import; SENSORCL_IMPORTER may name another), because
// Assimp's parsers can crash or run away on malformed files: that becomes an Error here. It
// costs a process start (a few milliseconds) per file.
SENSORCL_API Asset import_asset(const std::filesystem::path& file, const ImportOptions& options = {});

// Adds the asset's meshes (named "<mesh_name_prefix><mesh name>") and one instance per
// asset instance, placed at asset_to_world * object_to_asset with the given user id and
// the instance's class id. Returns the instances in asset order.
SENSORCL_API std::vector<InstanceId> add_asset(Scene& scene, const Asset& asset,
                                               const Eigen::Affine3f& asset_to_world = Eigen::Affine3f::Identity(),
                                               uint32_t user_id = 0, const std::string& mesh_name_prefix = "");

// The rotation that turns a file's (up, forward) axes onto (+z, +x); auto_detect is not
// allowed here. Throws sensorcl::Error naming `where` for parallel axes.
SENSORCL_API Eigen::Matrix3f axis_rotation(Axis up, Axis forward, const std::string& where);

}  // namespace sensorcl
