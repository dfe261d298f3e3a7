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
  std::lock_guard lock(mutex_);
  callback_ = std::move(callback);
}

std::optional<Frame> AccessPoint::newest() const {
  std::lock_guard lock(mutex_);
  if (!newest_) return std::nullopt;
  return *newest_;
}

std::optional<Frame> AccessPoint::pop() {
  std::lock_guard lock(mutex_);
  if (queue_.empty()) return std::nullopt;
  FramePtr f = std::move(queue_.front());
  queue_.pop_front();
  return *f;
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
  std::function<void(const Frame&)> cb;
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
  if (cb) cb(*shared);  // outside the lock: a callback may read this access point
}

}  // namespace sensorcl
