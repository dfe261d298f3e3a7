#pragma once
// Where users read a sensor's frames: the newest one, or every frame in order
// (pop() or a callback). Nothing is dropped unless a bounded history is set
// or retention is switched off (set_retain(false): callback only).
// Frames arrive only from SensorManager::update(), at their availability time.
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/frame.hpp"

namespace sensorcl {

class SENSORCL_API AccessPoint {
public:
  // Delivered frames are shared, never copied: between the queue, `newest`
  // and whoever keeps one (the Python module's arrays point into it).
  using FramePtr = std::shared_ptr<const Frame>;

  explicit AccessPoint(std::string name = "output", size_t history = 0)
      : name_(std::move(name)), history_(history) {}

  const std::string& name() const { return name_; }
  // 0: keep every frame until popped; N: keep only the newest N.
  void set_history(size_t n);
  // false: frames are counted (delivered()) and passed to the callback but not
  // kept, so newest() and pop() return nothing and pending() is 0; what was
  // kept is dropped. For consumers that read every frame in the callback or
  // none at all (benchmarks): 256 HD cameras would otherwise hold 29 MB each
  // even at history 1. true (the default) keeps frames as set_history says.
  void set_retain(bool retain);
  // Called on the thread that calls SensorManager::update(), in frame order.
  void on_frame(std::function<void(const Frame&)> callback);
  // As on_frame, with the shared frame, to keep without a copy. One callback
  // per access point: either call replaces the other.
  void on_shared_frame(std::function<void(const FramePtr&)> callback);

  std::optional<Frame> newest() const;
  std::optional<Frame> pop();  // oldest frame not yet popped
  // As newest() and pop(), without copying the frame; null when there is none.
  FramePtr newest_shared() const;
  FramePtr pop_shared();
  size_t pending() const;
  uint64_t delivered() const;

  void deliver(Frame frame);  // used by the manager

private:
  std::string name_;
  size_t history_;
  bool retain_ = true;
  mutable std::mutex mutex_;
  std::deque<FramePtr> queue_;
  FramePtr newest_;
  uint64_t delivered_ = 0;
  std::function<void(const FramePtr&)> callback_;
};

}  // namespace sensorcl
