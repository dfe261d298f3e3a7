#pragma once
// Devices of other processes: how the sensor manager renders on them (the
// MPI mode of `sensorcl run`, sensors/scenario/cli/mpi_ranks.cpp) and the
// messages a transport carries between the two ends.
//
// The manager plans over its DeviceSet's devices followed by
// RemoteDevices::labels(), and submits each remote device's frames to the
// RenderQueue that RemoteDevices::open() gives. Three messages cross:
//   snapshot  a scene moment: its key, time and top level (instance
//             transforms and BVH, with the motion records of a window). The
//             state packet: sent once to each process that renders at that
//             moment, before the first request that names it;
//   request   a render task without its promise: sensor id, frame, noise
//             stream, the sensor's poses at the window's ends, the
//             atmosphere, and the keys of its snapshots;
//   output    the finished frame (stamps, poses, channels) with the taps'
//             copies by the index of their host filter, or the failure.
// The far end loaded the same scenario, so it holds the same scene and rig
// with the same sensor ids; a RenderServer renders there on DeviceWorkers.
// Every draw comes from the request's stream, so the bytes are those of a
// local render. Both ends run one build: values go in host byte order, and
// decoders check every length (a malformed message throws sensorcl::Error).
#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "sensorcl/engine/device_worker.hpp"

namespace sensorcl {

constexpr uint64_t kNoSnapshot = ~0ull;

struct RenderRequest {
  SensorId sensor = 0;
  uint64_t frame = 0;
  uint64_t stream = 0;
  Pose pose_start, pose_end;
  Atmosphere atmosphere;
  uint64_t scene_start = kNoSnapshot, scene_end = kNoSnapshot, scene_motion = kNoSnapshot;
};

std::vector<uint8_t> encode_snapshot(const SceneSnapshot& snapshot);
std::shared_ptr<const SceneSnapshot> decode_snapshot(std::span<const uint8_t> bytes);
// The task's snapshots are named by key; the transport sends them first.
std::vector<uint8_t> encode_request(const RenderTask& task);
RenderRequest decode_request(std::span<const uint8_t> bytes);
// `sensor` is the frame's sensor at the encoding end: it numbers the taps.
std::vector<uint8_t> encode_output(const FrameOutput& output, const Sensor& sensor);
// At the decoding end: `sensor`'s own taps receive the copies.
FrameOutput decode_output(std::span<const uint8_t> bytes, const Sensor& sensor);

// Devices that follow the local ones in the manager's plan.
class RemoteDevices {
public:
  virtual ~RemoteDevices() = default;
  // One per device, fixed for the manager's life (it reads them once, at construction).
  virtual std::vector<std::string> labels() const = 0;
  // A queue on remote device `index` (0 is the first after the local ones).
  virtual std::unique_ptr<RenderQueue> open(size_t index) = 0;
};

// The far end: renders requests on its own devices with its copy of the
// scene and rig. Sensors are indexed by id (the manager's order).
class RenderServer {
public:
  RenderServer(const Scene& scene, std::vector<std::shared_ptr<Sensor>> sensors, DeviceSet& devices);
  ~RenderServer();

  std::vector<std::string> device_labels() const;
  void add_snapshot(std::span<const uint8_t> bytes);
  void drop_snapshot(uint64_t key);
  size_t snapshots_held() const { return snapshots_.size(); }
  // Error for an unknown device, sensor or snapshot key.
  std::future<FrameOutput> submit(size_t device, const RenderRequest& request);
  const Sensor& sensor(SensorId id) const;

private:
  std::shared_ptr<const SceneSnapshot> snapshot(uint64_t key, const char* which) const;

  const Scene& scene_;
  std::vector<std::shared_ptr<Sensor>> sensors_;
  DeviceSet& devices_;
  std::map<uint64_t, std::shared_ptr<const SceneSnapshot>> snapshots_;
  std::vector<std::unique_ptr<DeviceWorker>> workers_;  // opened at their first request; last: destroyed first
};

}  // namespace sensorcl
