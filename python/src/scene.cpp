// Poses, meshes, materials, the scene, procedural shapes and model files for
// Python. Poses are sensorcl.Pose (position and unit quaternion, double);
// every function that takes one also takes a 4x4 rigid matrix.
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "python/src/bindings.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/scene/asset.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"

namespace sensorcl::python {

namespace {

constexpr double kDeg = M_PI / 180.0;

// R = Rz(yaw) Ry(pitch) Rx(roll), as scenario files and ROS.
Eigen::Quaterniond from_rpy_deg(const Eigen::Vector3d& rpy) {
  return Eigen::AngleAxisd(rpy.z() * kDeg, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rpy.y() * kDeg, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy.x() * kDeg, Eigen::Vector3d::UnitX());
}

Pose make_pose(const Vec3& xyz, std::optional<Vec3> rpy_deg, std::optional<std::array<double, 4>> quaternion_wxyz) {
  if (rpy_deg && quaternion_wxyz) throw Error("give rpy_deg or quaternion_wxyz, not both", "Pose");
  Pose p;
  p.position = vec(xyz);
  if (rpy_deg) p.orientation = from_rpy_deg(vec(*rpy_deg));
  if (quaternion_wxyz) {
    const std::array<double, 4>& q = *quaternion_wxyz;
    p.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  }
  check_pose(p, "Pose");
  p.orientation.normalize();
  return p;
}

Pose from_matrix(const Eigen::Matrix4d& m) {
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || (r * r.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || r.determinant() < 0 ||
      (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12)
    throw Error("not a rigid transform (a rotation and a translation)", "Pose.from_matrix");
  Pose p;
  p.position = m.topRightCorner<3, 1>();
  p.orientation = Eigen::Quaterniond(r).normalized();
  return p;
}

Eigen::Affine3f affine(const Pose& p) {
  Eigen::Affine3f a = Eigen::Affine3f::Identity();
  a.linear() = p.orientation.normalized().toRotationMatrix().cast<float>();
  a.translation() = p.position.cast<float>();
  return a;
}

using Points = nb::ndarray<const float, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using Indices = nb::ndarray<const uint32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;

Mesh mesh_from_arrays(Points positions, Indices triangles, std::optional<Points> normals) {
  Mesh mesh;
  for (size_t i = 0; i < positions.shape(0); ++i)
    mesh.positions.emplace_back(positions(i, 0), positions(i, 1), positions(i, 2));
  for (size_t i = 0; i < triangles.shape(0); ++i)
    mesh.triangles.push_back({triangles(i, 0), triangles(i, 1), triangles(i, 2)});
  if (normals)
    for (size_t i = 0; i < normals->shape(0); ++i)
      mesh.normals.emplace_back((*normals)(i, 0), (*normals)(i, 1), (*normals)(i, 2));
  mesh.validate("Mesh");
  return mesh;
}

template <class T, int N>
nb::object to_array(const std::vector<T>& rows) {
  Eigen::Matrix<float, Eigen::Dynamic, N, Eigen::RowMajor> m(rows.size(), N);
  for (size_t i = 0; i < rows.size(); ++i)
    for (int c = 0; c < N; ++c) m(i, c) = static_cast<float>(rows[i][c]);
  return nb::cast(m);
}

Axis parse_axis(const std::string& text) {
  static const std::pair<const char*, Axis> names[] = {{"auto", Axis::auto_detect}, {"+x", Axis::pos_x},
                                                       {"-x", Axis::neg_x},         {"+y", Axis::pos_y},
                                                       {"-y", Axis::neg_y},         {"+z", Axis::pos_z},
                                                       {"-z", Axis::neg_z}};
  for (const auto& [name, axis] : names)
    if (text == name) return axis;
  throw Error("unknown axis \"" + text + "\" (auto, +x, -x, +y, -y, +z, -z)", "import_asset");
}

ImportOptions::Recentre parse_recentre(const std::string& text) {
  if (text == "none") return ImportOptions::Recentre::none;
  if (text == "centre") return ImportOptions::Recentre::centre;
  if (text == "base") return ImportOptions::Recentre::base;
  throw Error("unknown recentre \"" + text + "\" (none, centre, base)", "import_asset");
}

void bind_pose(nb::module_& m) {
  nb::class_<Pose>(m, "Pose",
                   "A rigid pose, child-to-parent (p_parent = R p + t): position in metres and a unit quaternion.")
      .def(
          "__init__",
          [](Pose* self, const Vec3& xyz, std::optional<Vec3> rpy_deg,
             std::optional<std::array<double, 4>> quaternion_wxyz) {
            new (self) Pose(make_pose(xyz, rpy_deg, quaternion_wxyz));
          },
          nb::arg("xyz") = Vec3{0, 0, 0}, nb::kw_only(), nb::arg("rpy_deg").none() = nb::none(),
          nb::arg("quaternion_wxyz").none() = nb::none(),
          "Pose(xyz, rpy_deg=(roll, pitch, yaw)) with R = Rz(yaw) Ry(pitch) Rx(roll), or quaternion_wxyz.")
      .def(
          "__init__", [](Pose* self, const Eigen::Matrix4d& m) { new (self) Pose(from_matrix(m)); },
          nb::arg("matrix"), "From a 4x4 rigid transform (also accepted wherever a Pose is).")
      .def_static("from_matrix", &from_matrix, nb::arg("matrix"), "From a 4x4 rigid transform.")
      .def_prop_ro("position", [](const Pose& p) { return p.position; })
      .def_prop_ro("quaternion_wxyz", [](const Pose& p) {
        return Eigen::Vector4d(p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z());
      })
      .def("matrix", &pose_matrix, "The 4x4 homogeneous transform.")
      .def("inverse", [](const Pose& p) {
        Pose inv;
        inv.orientation = p.orientation.conjugate();
        inv.position = -(inv.orientation * p.position);
        return inv;
      })
      .def("__mul__", [](const Pose& a, const Pose& b) { return compose(a, b); }, "a * b: b given in a's frame.")
      .def("__repr__", [](const Pose& p) {
        char text[160];
        std::snprintf(text, sizeof text, "Pose(xyz=(%g, %g, %g), quaternion_wxyz=(%g, %g, %g, %g))", p.position.x(),
                      p.position.y(), p.position.z(), p.orientation.w(), p.orientation.x(), p.orientation.y(),
                      p.orientation.z());
        return std::string(text);
      });
  nb::implicitly_convertible<Eigen::Matrix4d, Pose>();
}

void bind_mesh(nb::module_& m) {
  nb::class_<Material>(m, "Material",
                       "Surface properties: linear albedo (RGB), lidar reflectance, radar reflectivity and exponent.")
      .def(
          "__init__",
          [](Material* self, const std::string& name, const Vec3& albedo, float lidar_reflectance,
             float radar_reflectivity, float radar_exponent) {
            new (self) Material{name, vecf(albedo), lidar_reflectance, nullptr, radar_reflectivity, radar_exponent};
          },
          nb::arg("name") = "default", nb::arg("albedo") = Vec3{0.7, 0.7, 0.7},
          nb::arg("lidar_reflectance") = 0.5f, nb::arg("radar_reflectivity") = 1.0f, nb::arg("radar_exponent") = 1.0f)
      .def_rw("name", &Material::name)
      .def_prop_rw(
          "albedo", [](const Material& m) { return m.albedo; },
          [](Material& m, const Vec3& albedo) { m.albedo = vecf(albedo); })
      .def_rw("lidar_reflectance", &Material::lidar_reflectance)
      .def_rw("radar_reflectivity", &Material::radar_reflectivity)
      .def_rw("radar_exponent", &Material::radar_exponent);

  nb::class_<Mesh>(m, "Mesh", "A triangle mesh: positions (N, 3), triangles (M, 3), optional normals, materials.")
      .def("__init__",
           [](Mesh* self, Points positions, Indices triangles, std::optional<Points> normals) {
             new (self) Mesh(mesh_from_arrays(positions, triangles, normals));
           },
           nb::arg("positions"), nb::arg("triangles"), nb::arg("normals").none() = nb::none())
      .def_prop_ro("positions", [](const Mesh& mesh) { return to_array<Eigen::Vector3f, 3>(mesh.positions); })
      .def_prop_ro("triangles",
                   [](const Mesh& mesh) { return to_array<std::array<uint32_t, 3>, 3>(mesh.triangles); })
      .def_prop_ro("triangle_count", &Mesh::triangle_count)
      .def_prop_ro("vertex_count", &Mesh::vertex_count)
      .def_prop_rw(
          "materials", [](const Mesh& mesh) { return mesh.materials; },
          [](Mesh& mesh, std::vector<Material> materials) {
            Mesh changed = mesh;
            changed.materials = std::move(materials);
            changed.validate("Mesh.materials");
            mesh = std::move(changed);
          },
          "The mesh's materials (a copy; assign a list to change them).")
      .def("set_material",
           [](Mesh& mesh, const Material& material) {
             mesh.materials = {material};
             mesh.face_materials.clear();
           },
           nb::arg("material"), "One material for every triangle.")
      .def("append", &Mesh::append, nb::arg("other"));

  m.def("load_mesh", &load_mesh, nb::arg("path"), "Reads an OBJ, PLY, STL or OFF file.");
  m.def("make_plane", &make_plane, nb::arg("size_x"), nb::arg("size_y"), nb::arg("segments_x") = 1,
        nb::arg("segments_y") = 1, "A rectangle in z = 0 centred at the origin, normal +z.");
  m.def(
      "make_box", [](const Vec3& half_extents) { return make_box(vecf(half_extents)); }, nb::arg("half_extents"), "An axis-aligned box centred at the origin.");
  m.def("make_uv_sphere", &make_uv_sphere, nb::arg("radius"), nb::arg("segments") = 32, nb::arg("rings") = 16);
  m.def("make_cylinder", &make_cylinder, nb::arg("radius"), nb::arg("height"), nb::arg("segments") = 32,
        nb::arg("caps") = true, "Base at z = 0, axis +z.");
  m.def("make_cone", &make_cone, nb::arg("radius"), nb::arg("height"), nb::arg("segments") = 32);
}

void bind_scene_class(nb::module_& m) {
  nb::class_<ReferenceSceneInfo>(m, "ReferenceSceneInfo")
      .def_ro("terrain_instance", &ReferenceSceneInfo::terrain_instance)
      .def_ro("tree_instances", &ReferenceSceneInfo::tree_instances)
      .def("ground_height", &ReferenceSceneInfo::ground_height, nb::arg("x"), nb::arg("y"),
           "Terrain height at world (x, y), m.");

  nb::class_<Asset>(m, "Asset", "A model file's meshes and node instances (import_asset).")
      .def_prop_ro("mesh_names", [](const Asset& a) { return a.mesh_names; })
      .def_prop_ro("instance_names", [](const Asset& a) {
        std::vector<std::string> names;
        for (const AssetInstance& i : a.instances) names.push_back(i.name);
        return names;
      })
      .def_prop_ro("triangle_count", &Asset::triangle_count)
      .def("flatten", &Asset::flatten, "Every instance in asset space as one mesh.");

  m.def(
      "import_asset",
      [](const std::filesystem::path& path, float scale, bool file_units, const std::string& up,
         const std::string& forward, bool flip_winding, const std::string& recentre,
         std::vector<std::pair<std::string, uint32_t>> class_ids, uint32_t default_class_id,
         std::vector<std::pair<std::string, float>> lidar_reflectance, double timeout_s) {
        ImportOptions o;
        o.scale = scale;
        o.file_units = file_units;
        o.up = parse_axis(up);
        o.forward = parse_axis(forward);
        o.flip_winding = flip_winding;
        o.recentre = parse_recentre(recentre);
        o.class_ids = std::move(class_ids);
        o.default_class_id = default_class_id;
        o.lidar_reflectance = std::move(lidar_reflectance);
        o.timeout_s = timeout_s;
        nb::gil_scoped_release release;
        return import_asset(path, o);
      },
      nb::arg("path"), nb::kw_only(), nb::arg("scale") = 1.0f, nb::arg("file_units") = true, nb::arg("up") = "auto",
      nb::arg("forward") = "auto", nb::arg("flip_winding") = false, nb::arg("recentre") = "none",
      nb::arg("class_ids") = std::vector<std::pair<std::string, uint32_t>>{}, nb::arg("default_class_id") = 0,
      nb::arg("lidar_reflectance") = std::vector<std::pair<std::string, float>>{}, nb::arg("timeout_s") = 600.0,
      "Reads a model file (OBJ, PLY, STL, OFF, glTF/GLB, COLLADA, FBX, 3DS...) into meshes and node instances. "
      "class_ids and lidar_reflectance are lists of (name, value) pairs matched against node, mesh and material "
      "names (scene/asset.hpp).");

  nb::class_<Scene>(m, "Scene", "Meshes and their instances (placed copies with segmentation ids).")
      .def(nb::init<>())
      .def("add_mesh", &Scene::add_mesh, nb::arg("mesh"), nb::arg("name") = "mesh", "Returns the mesh id.")
      .def(
          "add_instance",
          [](Scene& s, MeshId mesh, const Pose& pose, uint32_t user_id, uint32_t class_id) {
            return s.add_instance(mesh, affine(pose), user_id, class_id);
          },
          nb::arg("mesh"), nb::arg("pose") = Pose{}, nb::arg("user_id") = 0, nb::arg("class_id") = 0,
          "Places mesh at pose (object-to-world); returns the instance id.")
      .def(
          "add",
          [](Scene& s, Mesh mesh, const Pose& pose, uint32_t user_id, uint32_t class_id, const std::string& name) {
            return s.add_instance(s.add_mesh(std::move(mesh), name), affine(pose), user_id, class_id);
          },
          nb::arg("mesh"), nb::arg("pose") = Pose{}, nb::arg("user_id") = 0, nb::arg("class_id") = 0,
          nb::arg("name") = "mesh", "add_mesh and add_instance in one; returns the instance id.")
      .def(
          "set_atmosphere",
          [](Scene& s, double fog_mor_m, const Vec3& fog_color, double rain_mm_per_h, double snow_mm_per_h) {
            Atmosphere a;
            a.fog_visibility = fog_mor_m;
            a.fog_color = vecf(fog_color);
            a.rain_rate = rain_mm_per_h;
            a.snow_rate = snow_mm_per_h;
            s.set_atmosphere(a);
          },
          nb::arg("fog_mor_m") = 0.0, nb::arg("fog_color") = Vec3{0.8, 0.8, 0.8},
          nb::arg("rain_mm_per_h") = 0.0, nb::arg("snow_mm_per_h") = 0.0,
          "The weather every sensor reads: fog by its visibility (MOR, m; 0: none) and airlight colour, rain "
          "or snow (melted) in mm/h (scene/atmosphere.hpp). Set it before the manager's first update().")
      .def_prop_ro(
          "fog_mor_m", [](const Scene& s) { return s.atmosphere().fog_visibility; })
      .def_prop_ro("rain_mm_per_h", [](const Scene& s) { return s.atmosphere().rain_rate; })
      .def_prop_ro("snow_mm_per_h", [](const Scene& s) { return s.atmosphere().snow_rate; })
      .def(
          "add_asset",
          [](Scene& s, const Asset& asset, const Pose& pose, uint32_t user_id) {
            return add_asset(s, asset, affine(pose), user_id);
          },
          nb::arg("asset"), nb::arg("pose") = Pose{}, nb::arg("user_id") = 0,
          "Adds an imported asset's meshes and instances; returns the instance ids.")
      .def(
          "set_pose", [](Scene& s, InstanceId id, const Pose& pose) { s.set_transform(id, affine(pose)); },
          nb::arg("instance"), nb::arg("pose"))
      .def_prop_ro("mesh_count", &Scene::mesh_count)
      .def_prop_ro("instance_count", &Scene::instance_count)
      .def("add_reference_scene", &build_reference_scene, nb::arg("seed") = 1,
           "The reference benchmark scene: 200 m x 200 m terrain and 200 trees.");
}

}  // namespace

void bind_scene(nb::module_& m) {
  bind_pose(m);
  bind_mesh(m);
  bind_scene_class(m);
}

}  // namespace sensorcl::python
