#include "sensorcl/engine/access_point.hpp"

namespace sensorcl {

void AccessPoint::set_history(size_t n) {
  std::lock_guard lock(mutex_);
  history_ = n;
  while (history_ && queue_.size() > history_) queue_.pop_front();
}

void AccessPoint::set_retain(bool retain) {
  std::lock_guard lock(mutex_);
  retain_ = retain;
  if (!retain_) {
    queue_.clear();
    newest_.reset();
  }
}

void AccessPoint::on_frame(std::function<void(const Frame&)> callback) {
  if (!callback) return on_shared_frame({});
  on_shared_frame([callback = std::move(callback)](const FramePtr& f) { callback(*f); });
}

void AccessPoint::on_shared_frame(std::function<void(const FramePtr&)> callback) {
  std::lock_guard lock(mutex_);
  callback_ = std::move(callback);
}

std::optional<Frame> AccessPoint::newest() const {
  if (FramePtr f = newest_shared()) return *f;
  return std::nullopt;
}

std::optional<Frame> AccessPoint::pop() {
  if (FramePtr f = pop_shared()) return *f;
  return std::nullopt;
}

AccessPoint::FramePtr AccessPoint::newest_shared() const {
  std::lock_guard lock(mutex_);
  return newest_;
}

AccessPoint::FramePtr AccessPoint::pop_shared() {
  std::lock_guard lock(mutex_);
  if (queue_.empty()) return nullptr;
  FramePtr f = std::move(queue_.front());
  queue_.pop_front();
  return f;
}

size_t AccessPoint::pending() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

uint64_t AccessPoint::delivered() const {
  std::lock_guard lock(mutex_);
  return delivered_;
}

void AccessPoint::deliver(Frame frame) {
  std::function<void(const FramePtr&)> cb;
  auto shared = std::make_shared<const Frame>(std::move(frame));
  {
    std::lock_guard lock(mutex_);
    if (retain_) {
      newest_ = shared;
      queue_.push_back(shared);
      while (history_ && queue_.size() > history_) queue_.pop_front();
    }
    ++delivered_;
    cb = callback_;
  }
  if (cb) cb(shared);  // outside the lock: a callback may read this access point
}

}  // namespace sensorcl
