// The camera's "class" channel: the semantic class of the instance each pixel
// sees, from the same sample as "instance" (sensors/camera.hpp).
#include <doctest/doctest.h>

#include <map>

#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "tests/camera_support.hpp"

using namespace sensorcl;

TEST_CASE("camera: the class channel reads each instance's class id, -1 on the sky") {
  // A ground plane and three boxes (two sharing a mesh) with distinct classes,
  // seen at a slant so that sky, ground and every box are in view.
  Scene scene;
  const MeshId box = scene.add_mesh(make_box({0.5f, 0.5f, 0.5f}), "box");
  scene.add_instance(scene.add_mesh(make_plane(40, 40), "ground"), Eigen::Affine3f::Identity(), 1, 3);
  scene.add_instance(box, test::at(8, -1.5f, 0.5f), 2, 7);
  scene.add_instance(box, test::at(8, 1.5f, 0.5f), 3, 42);
  scene.add_instance(scene.add_mesh(make_uv_sphere(0.6f, 16, 8), "ball"), test::at(6, 0, 0.6f), 4, 1000);
  CameraParams p;
  p.width = 64;
  p.height = 40;
  p.lens.hfov = 1.0;
  p.supersample = 4;  // boundary pixels: class must come from the instance's sample
  Pose pose;
  pose.position = {0, 0, 1.2};
  const Frame f = test::render(scene, p, pose);
  const Channel& inst = test::channel(f, "instance");
  const Channel& cls = test::channel(f, "class");
  CHECK(cls.width == 64);
  CHECK(cls.height == 40);
  CHECK(cls.components == 1);
  CHECK(inst.type() == ElementType::UInt32);  // ids, not floats (engine/frame.hpp)
  CHECK(cls.type() == ElementType::UInt32);
  std::map<int, int> seen;
  for (uint32_t v = 0; v < cls.height; ++v)
    for (uint32_t u = 0; u < cls.width; ++u) {
      const uint32_t i = inst.at<uint32_t>(u, v);
      ++seen[i == kNoId ? -1 : int(i)];
      if (i == kNoId) {
        CHECK(cls.at<uint32_t>(u, v) == kNoId);
      } else {
        CHECK(cls.at<uint32_t>(u, v) == scene.instance(InstanceId(i)).class_id);
      }
    }
  for (int i = -1; i < 4; ++i) CHECK(seen[i] > 8);
}
