#pragma once
// SensorCL's public header: scenes and meshes, worlds (SensorCL's own
// dynamics or an ExternalWorld fed from yours), the sensor manager, every
// sensor with its parameters and presets, frames, access points, and the
// readers and writers of sensor files. It names no OpenCL type; device
// filters, custom ray-traced sensors and the raw ray caster need
// <sensorcl/opencl.hpp> as well.
//
//   Scene scene;                               // meshes + instances
//   build_reference_scene(scene, 1);
//   World world;                               // bodies and their motion
//   BodyId car = world.add_vehicle(start, BicycleParams{});
//   DeviceSet devices = DeviceSet::open();     // every OpenCL device
//   SensorManager manager(scene, world, devices, {.seed = 7});
//   manager.add_sensor(lidar);
//   for (...) { world.step(0.01); manager.update(); }
//   while (auto frame = lidar->output().pop()) { ... }
//
// samples/downstream/main.cpp is a complete program.
#include "sensorcl/version.hpp"

#include "sensorcl/engine/access_point.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/engine/filter.hpp"
#include "sensorcl/engine/frame.hpp"
#include "sensorcl/engine/noise_stream.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/asset.hpp"
#include "sensorcl/scene/mesh.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/atmosphere.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/lens.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/magnetometer.hpp"
#include "sensorcl/sensors/pointcloud_io.hpp"
#include "sensorcl/sensors/radar.hpp"
#include "sensorcl/sensors/radar_clusters.hpp"
