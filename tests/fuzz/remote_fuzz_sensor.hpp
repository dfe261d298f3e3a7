#pragma once
// The sensor whose frames fuzz_remote decodes and fuzz_corpus encodes: a
// depth camera with one tap, so outputs carry a tap's copy.
#include <memory>

#include "sensorcl/sensors/depth_camera.hpp"

inline sensorcl::DepthCamera& remote_fuzz_sensor() {
  using namespace sensorcl;
  static const std::shared_ptr<DepthCamera> camera = [] {
    auto c = std::make_shared<DepthCamera>("fuzz", Mount{}, SensorTiming{}, DepthCameraParams{});
    c->add_access_point("raw");
    return c;
  }();
  return *camera;
}
