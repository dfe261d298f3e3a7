#include "sensorcl/engine/sensor.hpp"

#include <cmath>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

Sensor::Sensor(std::string name, Mount mount, SensorTiming timing)
    : name_(std::move(name)), mount_(mount), timing_(timing),
      output_(std::make_shared<AccessPoint>("output")) {}

void Sensor::validate() const {
  const auto& t = timing_;
  const std::string where = "sensor '" + name_ + "'";
  if (!(t.rate > 0) || !std::isfinite(t.rate)) throw Error("update rate must be > 0 Hz", where);
  if (!(t.lag >= 0) || !std::isfinite(t.lag)) throw Error("lag must be >= 0 s", where);
  if (!(t.window >= 0) || !std::isfinite(t.window)) throw Error("collection window must be >= 0 s", where);
  if (t.window > 1.0 / t.rate * (1 + 1e-12))
    throw Error("collection window " + std::to_string(t.window) + " s is longer than the period " +
                    std::to_string(1.0 / t.rate) + " s",
                where);
  if (!std::isfinite(t.offset)) throw Error("start offset must be finite", where);
  check_pose(mount_.pose, where + " mount");
}

void Sensor::check_chain_open(const char* what) const {
  if (running_)
    throw Error(std::string(what) + " after its manager's first update(): the filter chain is fixed by then",
                "sensor '" + name_ + "'");
}

Sensor& Sensor::add_filter(std::shared_ptr<Filter> filter) {
  check_chain_open("a filter added");
  if (!filter) throw Error("null filter", "sensor '" + name_ + "'");
  if (auto d = std::dynamic_pointer_cast<DeviceFilter>(filter)) {
    if (!host_filters_.empty())
      throw Error("device filter '" + d->name() + "' added after a host filter: device filters come first",
                  "sensor '" + name_ + "'");
    if (!device_filters_.empty())
      if (auto fused = device_filters_.back()->fused_with(*d)) {
        device_filters_.back() = std::move(fused);
        return *this;
      }
    device_filters_.push_back(std::move(d));
  } else if (auto h = std::dynamic_pointer_cast<HostFilter>(filter)) {
    host_filters_.push_back(std::move(h));
  } else {
    throw Error("filter '" + filter->name() + "' is neither a device nor a host filter", "sensor '" + name_ + "'");
  }
  return *this;
}

std::shared_ptr<AccessPoint> Sensor::add_access_point(const std::string& name) {
  check_chain_open("an access point added");
  auto tap = std::make_shared<Tap>(name);
  host_filters_.push_back(tap);
  return tap->point();
}

}  // namespace sensorcl
