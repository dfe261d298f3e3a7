// asset_compare: one model file through SensorCL (import_asset) and through Assimp alone,
// for the assimp-testmodels test (tests/assimp_models_test.sh), which writes the table.
//
// Prints one tab-separated line:
//   model  assimp_triangles  sensorcl_triangles  box  meshes  instances  rays  hits  mismatches  grazing  note
// Triangle counts are over instances (a mesh placed by two nodes counts twice), after
// triangulation, of triangle primitives only; Assimp's is read with Triangulate,
// SortByPType and ValidateDataStructure, the post-processing SensorCL's Assimp reader
// uses (OBJ, PLY, STL and OFF go through SensorCL's own OpenMesh readers, so for them this
// compares two independent readers). `box` checks the placement: the largest difference of
// the bounding boxes of SensorCL's instances (imported as stored: no axis turn, no file
// unit) and of Assimp's meshes under Assimp's node matrices, relative to the box's size. A
// side that cannot read the file prints "error" and its message goes to the note.
//
// Rays: --rays rays from a sphere around the model's box toward points spread through the
// box (Halton points: deterministic, no seed), cast by the OpenCL ray caster on the first
// device and by the brute-force double-precision reference (tests/reference_raycast.hpp).
// A mismatch is a ray on which they disagree about hit or miss, or whose distances differ
// by more than the float caster's error bound; one where the nearer hit lies within the
// float bound of its triangle's border (one side passed it by, the other did not) is
// counted apart, as grazing.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/scene/asset.hpp"
#include "tests/reference_raycast.hpp"

using namespace sensorcl;

namespace {

// Assimp's own view of the file: triangles over instances, and the box of the vertices of
// its triangle meshes placed by the node transforms (Assimp's matrices, multiplied here).
struct Reference {
  size_t triangles = 0;
  Eigen::AlignedBox3d box;
};

void walk(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, Reference& ref) {
  const aiMatrix4x4 world = parent * node.mTransformation;
  for (unsigned i = 0; i < node.mNumMeshes; ++i) {
    const aiMesh& m = *scene.mMeshes[node.mMeshes[i]];
    size_t triangles = 0;
    for (unsigned f = 0; f < m.mNumFaces; ++f) triangles += m.mFaces[f].mNumIndices == 3;
    ref.triangles += triangles;
    if (triangles > 0)
      for (unsigned v = 0; v < m.mNumVertices; ++v) {
        const aiVector3D p = world * m.mVertices[v];
        ref.box.extend(Eigen::Vector3d(p.x, p.y, p.z));
      }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) walk(scene, *node.mChildren[c], world, ref);
}

bool assimp_reference(const std::string& file, Reference& ref, std::string& note) {
  Assimp::Importer importer;
  const aiScene* s =
      importer.ReadFile(file, aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure);
  if (!s || !s->mRootNode) {
    note += std::string("assimp: ") + importer.GetErrorString() + "; ";
    return false;
  }
  walk(*s, *s->mRootNode, aiMatrix4x4(), ref);
  return true;
}

// The largest difference of the two boxes' corners, relative to the reference's size.
double box_difference(const Eigen::AlignedBox3d& ours, const Eigen::AlignedBox3d& theirs) {
  if (ours.isEmpty() || theirs.isEmpty()) return ours.isEmpty() == theirs.isEmpty() ? 0 : 1;
  const double size = std::max(theirs.sizes().norm(), 1e-12);
  return std::max((ours.min() - theirs.min()).cwiseAbs().maxCoeff(), (ours.max() - theirs.max()).cwiseAbs().maxCoeff()) /
         size;
}

double halton(uint32_t i, uint32_t base) {
  double f = 1, r = 0;
  for (; i > 0; i /= base) {
    f /= base;
    r += f * (i % base);
  }
  return r;
}

std::vector<Ray> rays_at(const Eigen::AlignedBox3d& box, uint32_t count) {
  const Eigen::Vector3d c = box.center(), size = box.sizes().cwiseMax(1e-3 * box.sizes().maxCoeff());
  const double radius = 1.5 * std::max(size.norm(), 1e-6);
  std::vector<Ray> rays;
  for (uint32_t i = 0; i < count; ++i) {
    // Origins: a Fibonacci sphere; targets: Halton points in the box.
    const double z = 1 - 2 * (i + 0.5) / count, phi = i * M_PI * (3 - std::sqrt(5.0));
    const double r = std::sqrt(1 - z * z);
    const Eigen::Vector3d o = c + radius * Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
    const Eigen::Vector3d target = box.min() + size.cwiseProduct(Eigen::Vector3d(
                                                   halton(i + 1, 2), halton(i + 1, 3), halton(i + 1, 5)));
    const Eigen::Vector3d d = (target - o).normalized();
    Ray ray{};
    for (int k = 0; k < 3; ++k) {
      ray.org[k] = float(o[k]);
      ray.dir[k] = float(d[k]);
    }
    ray.tmin = 0;
    ray.tmax = float(4 * radius);
    rays.push_back(ray);
  }
  return rays;
}

// Where a hit lies relative to its triangle's border, and how far the float caster can be
// off there: its distance to the nearest edge, and 64 float roundings of the ray's reach
// (the bound tests/reference_raycast.hpp's distance_tolerance uses along the ray).
struct BorderDistance {
  double distance, bound;
};

BorderDistance border_distance(const Scene& scene, const Ray& ray, uint32_t instance, uint32_t triangle, double t) {
  const Instance& inst = scene.instance(instance);
  const Mesh& m = scene.mesh(inst.mesh);
  const Eigen::Affine3d xf = inst.object_to_world.cast<double>();
  Eigen::Vector3d v[3];
  const Eigen::Vector3d o(ray.org[0], ray.org[1], ray.org[2]), d(ray.dir[0], ray.dir[1], ray.dir[2]);
  double reach = o.norm();
  for (int k = 0; k < 3; ++k) {
    v[k] = xf * m.positions[m.triangles[triangle][k]].cast<double>();
    reach = std::max(reach, (v[k] - o).norm() + o.norm());
  }
  const Eigen::Vector3d p = o + t * d;
  double distance = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d a = v[k], e = v[(k + 1) % 3] - a;
    const double s = e.squaredNorm() > 0 ? std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0) : 0.0;
    distance = std::min(distance, (a + s * e - p).norm());
  }
  return {distance, 64 * (std::numeric_limits<float>::epsilon() / 2) * reach};
}

struct RayResult {
  size_t hits = 0, mismatches = 0, grazing = 0;
};

RayResult check_rays(const Scene& scene, Device& device, uint32_t count, bool verbose) {
  Eigen::AlignedBox3d box;
  for (InstanceId i = 0; i < scene.instance_count(); ++i) {
    const Instance& inst = scene.instance(i);
    for (const auto& p : scene.mesh(inst.mesh).positions) box.extend((inst.object_to_world * p).cast<double>());
  }
  const std::vector<Ray> rays = rays_at(box, count);
  DeviceScene device_scene(device);
  device_scene.sync(scene);
  RayCaster caster(device);
  const std::vector<Hit> hits = caster.cast(device_scene, rays, {.sort_for_coherence = true});
  RayResult out;
  for (size_t i = 0; i < rays.size(); ++i) {
    const test::RefHit ref = test::reference_cast(scene, rays[i]);
    const bool ours = hits[i].triangle != SCL_NO_HIT, theirs = ref.instance != SCL_NO_HIT;
    out.hits += theirs;
    const bool same = ours == theirs &&
                      (!theirs || std::abs(hits[i].t - ref.t) <= test::distance_tolerance(scene, rays[i], ref));
    if (same) continue;
    // Grazing: the nearer of the two hits (or the only one) lies within the float bound of
    // its triangle's border, so that the other side passing it by is within float error.
    const bool reference_nearer = theirs && (!ours || ref.t < hits[i].t);
    const BorderDistance border =
        reference_nearer ? border_distance(scene, rays[i], ref.instance, ref.triangle, ref.t)
                         : border_distance(scene, rays[i], hits[i].instance, hits[i].triangle, hits[i].t);
    const bool grazing = border.distance <= border.bound;
    ++(grazing ? out.grazing : out.mismatches);
    if (verbose)
      std::cerr << "ray " << i << (grazing ? " (grazing)" : "") << ": caster t " << hits[i].t << " (instance "
                << hits[i].instance << ", triangle " << hits[i].triangle << "), reference t " << ref.t
                << " (instance " << ref.instance << ", triangle " << ref.triangle << "), hit " << border.distance
                << " from the triangle's border, float bound " << border.bound << "\n";
  }
  return out;
}

std::string clean(std::string s) {
  std::replace(s.begin(), s.end(), '\t', ' ');
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file, label;
  uint32_t rays = 512;
  cli::CommandLine cl("asset_compare", "One model through SensorCL and through Assimp: triangle counts and rays.");
  cl.positional("FILE", "the model file", &file);
  cl.option("--label", "NAME", "the model's name in the output line (default: FILE)", &label);
  cl.option("--rays", "N", "rays cast at the model (default 512)", &rays, cli::Range<uint32_t>{0, 1u << 20});
  bool verbose = false;
  cl.flag("--verbose", "describe each mismatching ray on stderr", &verbose);
  cl.parse(argc, argv);
  if (label.empty()) label = file;
  set_log_level(LogLevel::Error);
  std::string note;
  Reference ref;
  const bool assimp_read = assimp_reference(file, ref, note);
  const std::string reference = assimp_read ? std::to_string(ref.triangles) : "error";
  std::string box = "-";
  std::string ours = "error", meshes = "-", instances = "-", cast = "-", hit = "-", mismatches = "-", grazing = "-";
  try {
    // As stored (no axis turn, no file unit), so that it is comparable with Assimp's numbers.
    const Asset asset = import_asset(file, {.file_units = false, .up = Axis::pos_z, .forward = Axis::pos_x});
    size_t triangles = 0;
    for (const AssetInstance& inst : asset.instances) triangles += asset.meshes[inst.mesh].triangles.size();
    if (assimp_read) {
      Eigen::AlignedBox3d ours;
      for (const auto& p : asset.flatten().positions) ours.extend(p.cast<double>());
      char text[32];
      std::snprintf(text, sizeof text, "%.2g", box_difference(ours, ref.box));
      box = text;
    }
    ours = std::to_string(triangles);
    meshes = std::to_string(asset.meshes.size());
    instances = std::to_string(asset.instances.size());
    if (rays > 0) {
      Scene scene;
      add_asset(scene, asset);
      DeviceSet devices = DeviceSet::open();
      const RayResult r = check_rays(scene, devices[0], rays, verbose);
      cast = std::to_string(rays);
      hit = std::to_string(r.hits);
      mismatches = std::to_string(r.mismatches);
      grazing = std::to_string(r.grazing);
    }
  } catch (const Error& e) {
    note += std::string("sensorcl: ") + e.what();
  }
  std::cout << clean(label) << '\t' << reference << '\t' << ours << '\t' << box << '\t' << meshes << '\t' << instances
            << '\t' << cast << '\t' << hit << '\t' << mismatches << '\t' << grazing << '\t' << clean(note) << '\n';
  return 0;
}
