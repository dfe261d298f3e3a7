#pragma once
// Where users read a sensor's frames: the newest one, or every frame in order
// (pop() or a callback). Nothing is dropped unless a bounded history is set.
// Frames arrive only from SensorManager::update(), at their availability time.
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "engine/frame.hpp"

namespace sensorcl {

class AccessPoint {
public:
  explicit AccessPoint(std::string name = "output", size_t history = 0)
      : name_(std::move(name)), history_(history) {}

  const std::string& name() const { return name_; }
  // 0: keep every frame until popped; N: keep only the newest N.
  void set_history(size_t n);
  // Called on the thread that calls SensorManager::update(), in frame order.
  void on_frame(std::function<void(const Frame&)> callback);

  std::optional<Frame> newest() const;
  std::optional<Frame> pop();  // oldest frame not yet popped
  size_t pending() const;
  uint64_t delivered() const;

  void deliver(Frame frame);  // used by the manager

private:
  // Frames are shared between the queue and `newest`: delivery copies nothing.
  using FramePtr = std::shared_ptr<const Frame>;
  std::string name_;
  size_t history_;
  mutable std::mutex mutex_;
  std::deque<FramePtr> queue_;
  FramePtr newest_;
  uint64_t delivered_ = 0;
  std::function<void(const Frame&)> callback_;
};

}  // namespace sensorcl
