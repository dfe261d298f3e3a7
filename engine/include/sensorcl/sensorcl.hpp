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
#include "sensorcl/engine/access_point.hpp"
#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/engine/filter.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/noise_stream.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/scene_types.h"
#include "sensorcl/scene/mesh.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/lens.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/magnetometer.hpp"
