#pragma once
// The device level of SensorCL, for code that runs its own kernels: a
// DeviceFilter (enqueue on ctx.device->queue()), a custom RayTracedSensor
// (generate() fills a DeviceFrame), or rays cast straight at a scene copy.
// Brings the Khronos OpenCL C++ bindings (OpenCL 1.2, exceptions on).
//
//   DeviceScene on_device(devices[0]);
//   on_device.sync(scene);                         // uploads what changed
//   std::vector<Hit> hits = RayCaster(devices[0]).cast(on_device, rays);
//
// samples/custom_sensor.cpp shows a device filter with its own kernel.
#include "sensorcl/sensorcl.hpp"

#include "sensorcl/engine/opencl.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/raycaster.hpp"
