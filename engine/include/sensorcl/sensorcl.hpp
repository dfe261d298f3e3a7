#pragma once
// SensorCL's public header: everything a user of the library needs, nothing
// of its internals (program cache, embedded sources, BVH builder).
//
//   DeviceSet devices = DeviceSet::open();        // every OpenCL device
//   Scene scene;                                   // meshes + instances
//   scene.add_instance(scene.add_mesh(load_mesh("car.obj"), "car"));
//   DeviceScene on_device(devices[0]);
//   on_device.sync(scene);                         // uploads what changed
//   std::vector<Hit> hits = RayCaster(devices[0]).cast(on_device, rays);
//
// Sensors on moving bodies go through the SensorManager (engine/sensor_manager.hpp).
#include "engine/access_point.hpp"
#include "engine/device_scene.hpp"
#include "engine/device_set.hpp"
#include "engine/error.hpp"
#include "engine/dynamics.hpp"
#include "engine/filter.hpp"
#include "engine/image_io.hpp"
#include "engine/noise_stream.hpp"
#include "engine/raycaster.hpp"
#include "engine/sensor.hpp"
#include "engine/sensor_manager.hpp"
#include "kernels/scene_types.h"
#include "scene/mesh.hpp"
#include "scene/mesh_io.hpp"
#include "scene/procedural.hpp"
#include "scene/scene.hpp"
#include "sensors/depth_camera.hpp"
#include "sensors/gps.hpp"
#include "sensors/imu.hpp"
#include "sensors/camera.hpp"
#include "sensors/camera_filters.hpp"
#include "sensors/lens.hpp"
#include "sensors/lidar.hpp"
#include "sensors/magnetometer.hpp"
