#pragma once
// Ray casting on one device: closest hit and occlusion over rays given on the
// host (tools, tests, benchmarks) or already in device buffers (sensors).
//
// Rays are traced in packets of device.packet_width() consecutive rays, so
// their order matters for speed (never for results): pass coherent orders, or
// set sort_for_coherence to have arbitrary rays reordered and the results put
// back in input order.
#include <cstdint>
#include <vector>

#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/kernels/scene_types.h"

namespace sensorcl {

struct CastOptions {
  bool sort_for_coherence = false;
};

class RayCaster {
public:
  // packet_width 0: the device's preferred width (choose_packet_width).
  explicit RayCaster(Device& device, int packet_width = 0);
  int packet_width() const { return packet_; }

  std::vector<Hit> cast(const DeviceScene& scene, const std::vector<Ray>& rays,
                        const CastOptions& options = {});
  std::vector<int> occluded(const DeviceScene& scene, const std::vector<Ray>& rays,
                            const CastOptions& options = {});

  // Device-buffer form: enqueues and returns without waiting.
  cl::Event cast(const DeviceScene& scene, const cl::Buffer& rays, uint32_t count, const cl::Buffer& hits);
  cl::Event occluded(const DeviceScene& scene, const cl::Buffer& rays, uint32_t count,
                     const cl::Buffer& flags);

  Device& device() const { return *device_; }

private:
  template <class Out>
  std::vector<Out> run(const DeviceScene& scene, const std::vector<Ray>& rays, bool any_hit,
                       const CastOptions& options);
  cl::Event launch(cl::Kernel& kernel, const char* name, const DeviceScene& scene,
                   const cl::Buffer& rays, uint32_t count, const cl::Buffer& out);

  Device* device_;
  int packet_;
  cl::Kernel closest_;
  cl::Kernel any_;
};

// The image tile one packet traces (kernels/raycast.h, SCL_TILE_W/H).
struct PacketTile {
  int w, h;
};
PacketTile packet_tile(int packet_width);
// Launch shape for `work_items` packets: small explicit work-groups on CPUs
// (PoCL otherwise picks huge ones, leaving a few groups for many cores).
cl::NDRange packet_local_range(int packet_width);
cl::NDRange packet_global_range(size_t work_items, int packet_width);

// A permutation that groups rays of similar origin and direction (Morton
// order within direction octants), for packet tracing of incoherent rays.
std::vector<uint32_t> coherent_order(const std::vector<Ray>& rays);

}  // namespace sensorcl
