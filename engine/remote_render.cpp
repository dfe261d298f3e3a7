#include "sensorcl/engine/remote_render.hpp"

#include <cstring>
#include <type_traits>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

constexpr const char* kWhere = "remote render message";

class Writer {
public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void put_bytes(const void* data, size_t n) {
    put<uint64_t>(n);
    const auto* p = static_cast<const uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + n);
  }
  void put_string(const std::string& s) { put_bytes(s.data(), s.size()); }
  template <class T>
  void put_vector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put_bytes(v.data(), v.size() * sizeof(T));
  }
  void put_pose(const Pose& p) {
    for (int i = 0; i < 3; ++i) put(p.position[i]);
    put(p.orientation.w()), put(p.orientation.x()), put(p.orientation.y()), put(p.orientation.z());
  }
  std::vector<uint8_t> bytes;
};

class Reader {
public:
  explicit Reader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  std::span<const uint8_t> get_bytes() {
    const uint64_t n = get<uint64_t>();
    if (n > bytes_.size() - at_) throw Error("a length runs past the end", kWhere);
    return {take(n), n};
  }
  std::string get_string() {
    const auto b = get_bytes();
    return {reinterpret_cast<const char*>(b.data()), b.size()};
  }
  template <class T>
  std::vector<T> get_vector() {
    const auto b = get_bytes();
    if (b.size() % sizeof(T) != 0) throw Error("an array's length is not a whole number of records", kWhere);
    std::vector<T> v(b.size() / sizeof(T));
    if (!b.empty()) std::memcpy(v.data(), b.data(), b.size());
    return v;
  }
  Pose get_pose() {
    Pose p;
    for (int i = 0; i < 3; ++i) p.position[i] = get<double>();
    const double w = get<double>(), x = get<double>(), y = get<double>(), z = get<double>();
    p.orientation = Eigen::Quaterniond(w, x, y, z);
    return p;
  }
  void finish() const {
    if (at_ != bytes_.size()) throw Error(std::to_string(bytes_.size() - at_) + " bytes left over", kWhere);
  }

private:
  const uint8_t* take(size_t n) {
    if (n > bytes_.size() - at_) throw Error("truncated", kWhere);
    const uint8_t* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  std::span<const uint8_t> bytes_;
  size_t at_ = 0;
};

void put_atmosphere(Writer& w, const Atmosphere& a) {
  w.put(a.fog_visibility), w.put(a.rain_rate), w.put(a.snow_rate);
  for (int i = 0; i < 3; ++i) w.put(a.fog_color[i]);
}

Atmosphere get_atmosphere(Reader& r) {
  Atmosphere a;
  a.fog_visibility = r.get<double>(), a.rain_rate = r.get<double>(), a.snow_rate = r.get<double>();
  for (int i = 0; i < 3; ++i) a.fog_color[i] = r.get<float>();
  return a;
}

void put_frame(Writer& w, const Frame& f) {
  w.put(f.sensor), w.put_string(f.sensor_name), w.put_string(f.frame_id);
  w.put(f.sequence), w.put(f.start), w.put(f.end), w.put(f.available);
  w.put_pose(f.pose_start), w.put_pose(f.pose_end);
  w.put<uint64_t>(f.channels.size());
  for (const Channel& c : f.channels) {
    w.put_string(c.name), w.put_string(c.unit);
    w.put(c.width), w.put(c.height), w.put(c.components), w.put(c.type());
    w.put_bytes(c.data(), c.byte_size());
  }
}

Frame get_frame(Reader& r) {
  Frame f;
  f.sensor = r.get<SensorId>(), f.sensor_name = r.get_string(), f.frame_id = r.get_string();
  f.sequence = r.get<uint64_t>(), f.start = r.get<double>(), f.end = r.get<double>(), f.available = r.get<double>();
  f.pose_start = r.get_pose(), f.pose_end = r.get_pose();
  const uint64_t channels = r.get<uint64_t>();
  for (uint64_t i = 0; i < channels; ++i) {
    std::string name = r.get_string(), unit = r.get_string();
    const auto width = r.get<uint32_t>(), height = r.get<uint32_t>(), components = r.get<uint32_t>();
    const auto type = r.get<ElementType>();
    if (static_cast<unsigned>(type) > static_cast<unsigned>(ElementType::Float64))
      throw Error("channel '" + name + "' has an unknown element type", kWhere);
    const auto values = r.get_bytes();
    // The shape's byte count, checked for wrapping: a wrapped product could
    // match a short message and then allocate the unwrapped shape.
    size_t count = 0, bytes = 0;
    if (__builtin_mul_overflow(size_t(width) * height, size_t(components), &count) ||
        __builtin_mul_overflow(count, element_size(type), &bytes) || bytes != values.size())
      throw Error("channel '" + name + "' holds " + std::to_string(values.size()) + " bytes for its shape", kWhere);
    Channel c(std::move(name), type, width, height, components, std::move(unit));
    if (!values.empty()) std::memcpy(c.data(), values.data(), values.size());
    f.channels.push_back(std::move(c));
  }
  return f;
}

}  // namespace

std::vector<uint8_t> encode_snapshot(const SceneSnapshot& s) {
  Writer w;
  w.put(s.key), w.put(s.time);
  w.put_vector(s.top.nodes), w.put_vector(s.top.instances), w.put_vector(s.top.shading), w.put_vector(s.top.motions);
  return std::move(w.bytes);
}

std::shared_ptr<const SceneSnapshot> decode_snapshot(std::span<const uint8_t> bytes) {
  Reader r(bytes);
  auto s = std::make_shared<SceneSnapshot>();
  s->key = r.get<uint64_t>(), s->time = r.get<double>();
  s->top.nodes = r.get_vector<BvhNode>();
  s->top.instances = r.get_vector<DeviceInstance>();
  s->top.shading = r.get_vector<DeviceInstanceShading>();
  s->top.motions = r.get_vector<PoseWindow>();
  r.finish();
  if (s->top.shading.size() != s->top.instances.size()) throw Error("snapshot: shading and instances differ in count", kWhere);
  return s;
}

std::vector<uint8_t> encode_request(const RenderTask& t) {
  const auto key = [](const std::shared_ptr<const SceneSnapshot>& s) { return s ? s->key : kNoSnapshot; };
  Writer w;
  w.put(t.sensor->id()), w.put(t.frame), w.put(t.stream);
  w.put_pose(t.pose_start), w.put_pose(t.pose_end);
  put_atmosphere(w, t.atmosphere);
  w.put(key(t.scene_start)), w.put(key(t.scene_end)), w.put(key(t.scene_motion));
  return std::move(w.bytes);
}

RenderRequest decode_request(std::span<const uint8_t> bytes) {
  Reader r(bytes);
  RenderRequest q;
  q.sensor = r.get<SensorId>(), q.frame = r.get<uint64_t>(), q.stream = r.get<uint64_t>();
  q.pose_start = r.get_pose(), q.pose_end = r.get_pose();
  q.atmosphere = get_atmosphere(r);
  q.scene_start = r.get<uint64_t>(), q.scene_end = r.get<uint64_t>(), q.scene_motion = r.get<uint64_t>();
  r.finish();
  return q;
}

std::vector<uint8_t> encode_output(const FrameOutput& out, const Sensor& sensor) {
  Writer w;
  w.put<uint8_t>(out.failure ? 1 : 0);
  if (out.failure) {
    w.put_string(out.failure->reason), w.put_string(out.failure->where);
    return std::move(w.bytes);
  }
  put_frame(w, out.frame);
  w.put<uint64_t>(out.taps.size());
  const auto& filters = sensor.host_filters();
  for (const auto& [point, frame] : out.taps) {
    uint32_t index = 0;
    while (index < filters.size()) {
      auto tap = std::dynamic_pointer_cast<Tap>(filters[index]);
      if (tap && tap->point() == point) break;
      ++index;
    }
    if (index == filters.size()) throw Error("a tap that is not one of the sensor's host filters", sensor.name());
    w.put(index);
    put_frame(w, frame);
  }
  return std::move(w.bytes);
}

FrameOutput decode_output(std::span<const uint8_t> bytes, const Sensor& sensor) {
  Reader r(bytes);
  FrameOutput out;
  if (r.get<uint8_t>() != 0) {
    FrameFailure failure;
    failure.reason = r.get_string();
    failure.where = r.get_string();
    out.failure = std::move(failure);
    r.finish();
    return out;
  }
  out.frame = get_frame(r);
  const uint64_t taps = r.get<uint64_t>();
  const auto& filters = sensor.host_filters();
  for (uint64_t i = 0; i < taps; ++i) {
    const auto index = r.get<uint32_t>();
    auto tap = index < filters.size() ? std::dynamic_pointer_cast<Tap>(filters[index]) : nullptr;
    if (!tap) throw Error("tap " + std::to_string(index) + " is not a tap of sensor '" + sensor.name() + "'", kWhere);
    out.taps.emplace_back(tap->point(), get_frame(r));
  }
  r.finish();
  return out;
}

RenderServer::RenderServer(const Scene& scene, std::vector<std::shared_ptr<Sensor>> sensors, DeviceSet& devices)
    : scene_(scene), sensors_(std::move(sensors)), devices_(devices), workers_(devices.size()) {}

RenderServer::~RenderServer() { workers_.clear(); }

std::vector<std::string> RenderServer::device_labels() const {
  std::vector<std::string> labels;
  for (size_t d = 0; d < devices_.size(); ++d) labels.push_back(devices_[d].label());
  return labels;
}

void RenderServer::add_snapshot(std::span<const uint8_t> bytes) {
  auto s = decode_snapshot(bytes);
  snapshots_[s->key] = std::move(s);
}

void RenderServer::drop_snapshot(uint64_t key) { snapshots_.erase(key); }

const Sensor& RenderServer::sensor(SensorId id) const {
  if (id >= sensors_.size()) throw Error("no sensor " + std::to_string(id), "RenderServer");
  return *sensors_[id];
}

std::shared_ptr<const SceneSnapshot> RenderServer::snapshot(uint64_t key, const char* which) const {
  if (key == kNoSnapshot) return nullptr;
  auto it = snapshots_.find(key);
  if (it == snapshots_.end())
    throw Error(std::string("the request's ") + which + " snapshot " + std::to_string(key) + " was never sent",
                "RenderServer");
  return it->second;
}

std::future<FrameOutput> RenderServer::submit(size_t device, const RenderRequest& q) {
  if (device >= workers_.size()) throw Error("no device " + std::to_string(device), "RenderServer");
  auto* sensor = q.sensor < sensors_.size() ? dynamic_cast<RayTracedSensor*>(sensors_[q.sensor].get()) : nullptr;
  if (!sensor) throw Error("sensor " + std::to_string(q.sensor) + " is not a ray-traced sensor here", "RenderServer");
  RenderTask task;
  task.sensor = sensor;
  task.frame = q.frame;
  task.stream = q.stream;
  task.pose_start = q.pose_start;
  task.pose_end = q.pose_end;
  task.atmosphere = q.atmosphere;
  task.scene_start = snapshot(q.scene_start, "start");
  task.scene_end = snapshot(q.scene_end, "end");
  task.scene_motion = snapshot(q.scene_motion, "motion");
  if (!task.scene_start) throw Error("a request without its start snapshot", "RenderServer");
  if (!workers_[device]) workers_[device] = std::make_unique<DeviceWorker>(devices_[device], scene_);
  return workers_[device]->submit(std::move(task));
}

}  // namespace sensorcl
