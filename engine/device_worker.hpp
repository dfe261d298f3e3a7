#pragma once
// One thread per device: takes render tasks in submission order, makes the
// task's scene moment current (uploading its top level only when it is not
// resident), enqueues the sensor's generating kernel, device filters and the
// download, and fulfils the task's promise after the host filters. Two frames
// are in flight: the host filters of one run while the device renders the
// next.
#include <condition_variable>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/channel_transfer.hpp"
#include "sensorcl/engine/sensor.hpp"

namespace sensorcl {

// The instance transforms of one moment, with the top level built for them.
struct SceneSnapshot {
  uint64_t key = 0;  // unique per snapshot within a manager
  double time = 0;
  TopLevelPack top;
};

// Why a frame failed, as plain strings: the worker turns its exception into
// this, and the manager throws a fresh Error from it on the caller's thread,
// so no exception object is shared between threads (their reference counts
// live in the uninstrumented C++ runtime, where ThreadSanitizer cannot see
// them).
struct FrameFailure {
  std::string reason;
  std::string where;
};

// What a finished frame delivers: the final frame and the taps' copies, or
// the failure.
struct FrameOutput {
  Frame frame;
  std::vector<std::pair<std::shared_ptr<AccessPoint>, Frame>> taps;
  std::optional<FrameFailure> failure;
};

struct RenderTask {
  RayTracedSensor* sensor = nullptr;
  uint64_t frame = 0;
  uint64_t stream = 0;  // the sensor's noise stream
  Pose pose_start, pose_end;
  std::shared_ptr<const SceneSnapshot> scene_start, scene_end;
  std::shared_ptr<const SceneSnapshot> scene_motion;  // instances moving over the window, or null
  Atmosphere atmosphere;  // the scene's at submission (read on the manager's thread)
  std::promise<FrameOutput> result;
};

// Where the manager sends a device's frames: a DeviceWorker, or a transport's
// queue to a device of another process (engine/remote_render.hpp). Futures
// are fulfilled in submission order; a failure is a FrameOutput::failure.
class RenderQueue {
public:
  virtual ~RenderQueue() = default;
  virtual std::future<FrameOutput> submit(RenderTask task) = 0;
  virtual uint64_t top_level_uploads() const = 0;
  virtual uint64_t frames_rendered() const = 0;
};

class DeviceWorker : public RenderQueue {
public:
  DeviceWorker(Device& device, const Scene& scene);
  ~DeviceWorker() override;  // unfinished tasks fail with an Error; the thread is joined
  DeviceWorker(const DeviceWorker&) = delete;
  DeviceWorker& operator=(const DeviceWorker&) = delete;

  std::future<FrameOutput> submit(RenderTask task) override;
  uint64_t top_level_uploads() const override;
  uint64_t frames_rendered() const override;
  Device& device() const { return device_; }

private:
  struct InFlight {
    RenderTask task;
    RenderContext ctx;
    FrameOutput out;
    std::vector<ChannelDownload> downloads;  // become out.frame.channels once read
    cl::Event downloaded;                    // marker after the frame's reads
  };
  void run();
  std::unique_ptr<InFlight> begin(RenderTask& task);  // moves from task on success
  void complete(InFlight& frame);
  void fail(RenderTask& task, std::exception_ptr error);

  Device& device_;
  DeviceScene scene_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<RenderTask> queue_;
  bool stopping_ = false;
  uint64_t rendered_ = 0;
  uint64_t uploads_ = 0;
  std::thread thread_;
};

}  // namespace sensorcl
