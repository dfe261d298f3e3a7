#include "sensorcl/engine/device_worker.hpp"

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

DeviceWorker::DeviceWorker(Device& device, const Scene& scene) : device_(device), scene_(device) {
  scene_.sync_geometry(scene);  // on the caller's thread: errors surface at start
  thread_ = std::thread([this] { run(); });
}

DeviceWorker::~DeviceWorker() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  thread_.join();
  for (auto& t : queue_) {
    FrameOutput stopped;
    stopped.failure = FrameFailure{"sensor manager stopped before the frame was rendered", t.sensor->name()};
    t.result.set_value(std::move(stopped));
  }
}

std::future<FrameOutput> DeviceWorker::submit(RenderTask task) {
  auto fut = task.result.get_future();
  {
    std::lock_guard lock(mutex_);
    queue_.push_back(std::move(task));
  }
  wake_.notify_one();
  return fut;
}

uint64_t DeviceWorker::top_level_uploads() const {
  std::lock_guard lock(mutex_);
  return uploads_;
}

uint64_t DeviceWorker::frames_rendered() const {
  std::lock_guard lock(mutex_);
  return rendered_;
}

void DeviceWorker::fail(RenderTask& task, std::exception_ptr error) {
  const std::string frame = "sensor '" + task.sensor->name() + "' frame " + std::to_string(task.frame);
  FrameOutput failed;
  try {
    std::rethrow_exception(error);
  } catch (const cl::Error& e) {
    const Error described = opencl_error("OpenCL error", e, frame);
    failed.failure = FrameFailure{described.reason(), described.where()};
  } catch (const Error& e) {
    failed.failure = FrameFailure{e.reason(), e.where()};
  } catch (const std::exception& e) {
    failed.failure = FrameFailure{e.what(), frame};
  } catch (...) {
    failed.failure = FrameFailure{"unknown exception", frame};
  }
  task.result.set_value(std::move(failed));
}

void DeviceWorker::run() {
  std::unique_ptr<InFlight> previous;
  for (;;) {
    RenderTask task;
    {
      std::unique_lock lock(mutex_);
      if (queue_.empty() && previous) {
        lock.unlock();  // nothing new to overlap with: finish the frame in flight
        complete(*previous);
        previous.reset();
        lock.lock();
      }
      wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) break;
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    std::unique_ptr<InFlight> current;
    try {
      current = begin(task);
    } catch (...) {
      fail(task, std::current_exception());
    }
    if (previous) complete(*previous);
    previous = std::move(current);
  }
  if (previous) complete(*previous);
}

// Enqueues everything of one frame without waiting for the device.
std::unique_ptr<DeviceWorker::InFlight> DeviceWorker::begin(RenderTask& task) {
  auto f = std::make_unique<InFlight>();
  RayTracedSensor& sensor = *task.sensor;
  const SceneSnapshot& moment = task.scene_motion ? *task.scene_motion : *task.scene_start;
  scene_.use_top_level(moment.key, moment.top);

  RenderContext& ctx = f->ctx;
  ctx.device = &device_;
  ctx.sensor = sensor.id();
  ctx.frame = task.frame;
  ctx.stream = task.stream;
  ctx.start = sensor.frame_start(task.frame);
  ctx.end = sensor.frame_end(task.frame);
  ctx.scene = &scene_;
  ctx.pose_start = task.pose_start;
  ctx.pose_end = task.pose_end;
  ctx.atmosphere = task.atmosphere;

  DeviceFrame dframe;
  sensor.generate(dframe, ctx);
  for (auto& filter : sensor.device_filters()) filter->enqueue(dframe, ctx);

  Frame& frame = f->out.frame;
  frame.sensor = sensor.id();
  frame.sensor_name = sensor.name();
  frame.frame_id = sensor.frame_id();
  frame.sequence = task.frame;
  frame.start = ctx.start;
  frame.end = ctx.end;
  frame.available = sensor.frame_available(task.frame);
  frame.pose_start = task.pose_start;
  frame.pose_end = task.pose_end;
  f->downloads.reserve(dframe.channels.size());
  for (auto& dc : dframe.channels) f->downloads.push_back(enqueue_download(device_.queue(), dc));
  device_.queue().enqueueMarkerWithWaitList(nullptr, &f->downloaded);
  device_.queue().flush();
  f->task = std::move(task);
  return f;
}

// Waits for the frame's download (not for the frame enqueued after it), runs
// the host filters and fulfils the promise.
void DeviceWorker::complete(InFlight& f) {
  try {
    f.downloaded.wait();
    for (auto& d : f.downloads) f.out.frame.channels.push_back(finish_download(std::move(d)));
    f.downloads.clear();
    f.task.sensor->assemble(f.out.frame, f.ctx);
    for (auto& filter : f.task.sensor->host_filters()) {
      filter->apply(f.out.frame, f.ctx);
      if (auto tap = std::dynamic_pointer_cast<Tap>(filter)) f.out.taps.emplace_back(tap->point(), f.out.frame);
    }
    {
      std::lock_guard lock(mutex_);
      ++rendered_;
      uploads_ = scene_.top_level_uploads();
    }
    f.task.result.set_value(std::move(f.out));
  } catch (...) {
    fail(f.task, std::current_exception());
  }
}

}  // namespace sensorcl
