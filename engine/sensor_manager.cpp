#include "sensorcl/engine/sensor_manager.hpp"

#include "sensorcl/engine/device_worker.hpp"
#include "sensorcl/engine/remote_render.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <set>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/engine/noise_stream.hpp"

namespace sensorcl {
namespace {

// Dynamics time is a sum of steps; frame times are offset + k / rate. Within
// this tolerance they are the same moment.
constexpr double kTimeEps = 1e-9;

Eigen::Affine3f to_affine(const Pose& p) {
  Eigen::Affine3d a = Eigen::Translation3d(p.position) * p.orientation;
  return a.cast<float>();
}

// A WorldView is user code: a NaN there would turn every frame into "no
// return", a zero quaternion into a silent identity. Refuse both, by body.
BodyState checked_state(const WorldView& world, BodyId body) {
  BodyState s = world.state(body);
  check_state(s, "SensorManager::update: body " + std::to_string(body) + " of the WorldView at t = " +
                     std::to_string(world.time()) + " s");
  return s;
}

}  // namespace

struct SensorManager::Pending {
  double available;
  SensorId sensor;
  uint64_t frame;
  std::future<FrameOutput> result;
};

SensorManager::SensorManager(const Scene& scene, const WorldView& world, DeviceSet& devices, ManagerOptions options)
    : scene_(scene), world_(world), devices_(devices), options_(options),
      pending_(std::make_unique<std::deque<Pending>>()), last_time_(world.time()) {
  if (options_.remote_devices) remote_labels_ = options_.remote_devices->labels();
  if (device_count() == 0) throw Error("the device set is empty", "SensorManager");
  if (options.max_frames_per_update == 0) throw Error("max_frames_per_update must be at least 1", "SensorManager");
  if (!(options.progress_interval >= 0) || !std::isfinite(options.progress_interval))
    throw Error("progress_interval must be finite and >= 0 (seconds)", "SensorManager");
  // Frame 0 starts now: keep every body's state of this moment, before the
  // first step moves them (which bodies matter is known only at start()).
  initial_.time = world.time();
  for (BodyId b = 0; b < world.body_count(); ++b)
    initial_.states.push_back(world.has_body(b) ? world.state(b) : BodyState{});
}

SensorManager::~SensorManager() {
  workers_.clear();  // no frame is rendered any more: the sensors are free for another manager
  for (auto& s : sensors_) {
    s->manager_ = nullptr;
    s->running_ = false;
  }
}

SensorId SensorManager::add_sensor(std::shared_ptr<Sensor> sensor) {
  if (!sensor) throw Error("null sensor", "SensorManager::add_sensor");
  if (started_)
    throw Error("sensor '" + sensor->name() + "' added after the first update(); add every sensor before",
                "SensorManager::add_sensor");
  const std::string where = "sensor '" + sensor->name() + "'";
  if (sensor->manager_)
    throw Error(sensor->manager_ == this ? "added twice to the same manager" : "already added to another manager",
                where);
  for (const auto& s : sensors_) {
    if (s->name() == sensor->name())
      throw Error("another sensor of this manager has the same name; names key the noise and must be unique", where);
  }
  if (sensor->name().empty()) throw Error("a sensor needs a name: it keys the sensor's noise", "SensorManager::add_sensor");
  sensor->validate();
  if (!world_.has_body(sensor->mount().body))
    throw Error("mounted on body " + std::to_string(sensor->mount().body) + ", which is not in the world", where);
  sensor->id_ = static_cast<SensorId>(sensors_.size());
  sensor->noise_stream_ = noise_stream(options_.seed, options_.name, sensor->name());
  sensor->manager_ = this;
  sensors_.push_back(std::move(sensor));
  plan_ready_ = false;
  return sensors_.back()->id_;
}

void SensorManager::attach_instance(InstanceId instance, BodyId body, const Pose& offset) {
  const std::string where = "SensorManager::attach_instance";
  if (started_) throw Error("instances are attached before the first update()", where);
  if (instance >= scene_.instance_count()) throw Error("no instance " + std::to_string(instance), where);
  if (!world_.has_body(body)) throw Error("no body " + std::to_string(body) + " in the world", where);
  attachments_.push_back({instance, body, offset});
}

Sensor& SensorManager::sensor(SensorId id) const {
  if (id >= sensors_.size()) throw Error("no sensor " + std::to_string(id), "SensorManager::sensor");
  return *sensors_[id];
}

const Plan& SensorManager::plan() {
  if (!plan_ready_) {
    std::vector<SensorLoad> loads;
    for (const auto& s : sensors_)
      if (auto* rt = dynamic_cast<RayTracedSensor*>(s.get()))
        loads.push_back({s->id(), s->timing().rate, s->timing().offset, double(rt->rays_per_frame())});
    plan_ = make_plan(loads, device_count());
    plan_ready_ = true;
  }
  return plan_;
}

void SensorManager::start() {
  for (const auto& s : sensors_) s->running_ = true;
  std::set<BodyId> bodies;
  for (const auto& s : sensors_) bodies.insert(s->mount().body);
  for (const auto& a : attachments_) bodies.insert(a.body);
  tracked_.assign(bodies.begin(), bodies.end());
  for (BodyId b : tracked_)
    if (b < initial_.states.size())
      check_state(initial_.states[b], "SensorManager: body " + std::to_string(b) + " of the WorldView at t = " +
                                          std::to_string(initial_.time) + " s (the manager's creation)");
  static_transforms_ = scene_.transforms();
  plan();
  if (log_enabled(LogLevel::Info)) log_plan();
  std::set<size_t> used;
  for (const auto& g : plan_.groups) used.insert(g.device);
  workers_.resize(device_count());
  for (size_t d : used) {
    if (d < devices_.size()) workers_[d] = std::make_unique<DeviceWorker>(devices_[d], scene_);
    else workers_[d] = options_.remote_devices->open(d - devices_.size());
  }
  // The first frame of each sensor is the first that starts at or after the
  // manager's creation.
  next_frame_.assign(sensors_.size(), 0);
  for (const auto& s : sensors_) {
    const double k = std::ceil((last_time_ - s->timing().offset) * s->timing().rate - 1e-6);
    next_frame_[s->id()] = k > 0 ? static_cast<uint64_t>(k) : 0;
  }
  if (initial_.time < world_.time()) {
    Sample first{initial_.time, {}};
    for (BodyId b : tracked_) first.states.push_back(b < initial_.states.size() ? initial_.states[b] : world_.state(b));
    history_.push_back(std::move(first));
  }
  initial_ = {};
  started_ = true;
}

void SensorManager::check_frames_due(double now) const {
  for (const auto& s : sensors_) {
    const double first = s->frame_end(next_frame_[s->id()]);
    if (first > now + kTimeEps) continue;
    const double due = std::floor((now - first) * s->timing().rate) + 1;
    if (due > double(options_.max_frames_per_update))
      throw Error("the clock jumped from " + std::to_string(last_time_) + " s to " + std::to_string(now) +
                      " s: sensor '" + s->name() + "' would owe " + std::to_string(uint64_t(std::min(due, 1e19))) +
                      " frames, more than " +
                      "max_frames_per_update = " + std::to_string(options_.max_frames_per_update) +
                      " (step the world in smaller steps, or raise the bound)",
                  "SensorManager::update");
  }
}

void SensorManager::record_sample() {
  Sample s{world_.time(), {}};
  s.states.reserve(tracked_.size());
  for (BodyId b : tracked_) s.states.push_back(checked_state(world_, b));
  if (!history_.empty() && history_.back().time == s.time) history_.back() = std::move(s);
  else history_.push_back(std::move(s));
}

size_t SensorManager::tracked_index(BodyId body) const {
  return static_cast<size_t>(std::lower_bound(tracked_.begin(), tracked_.end(), body) - tracked_.begin());
}

// Linear in time between the two recorded steps around t (slerp for
// orientation), so results do not depend on where step boundaries fall.
BodyState SensorManager::state_at(BodyId body, double t) const {
  const size_t i = tracked_index(body);
  auto after = std::lower_bound(history_.begin(), history_.end(), t,
                                [](const Sample& s, double v) { return s.time < v; });
  if (after == history_.begin()) return history_.front().states[i];
  if (after == history_.end()) return history_.back().states[i];
  const Sample& b = *after;
  const Sample& a = *(after - 1);
  const double s = (t - a.time) / (b.time - a.time);
  return interpolate(a.states[i], b.states[i], s);
}

std::shared_ptr<const SceneSnapshot> SensorManager::snapshot_at(double t) {
  // Nothing attached to a body: one top level serves every moment, and each
  // device uploads it once.
  if (attachments_.empty()) {
    if (!static_snapshot_) {
      auto snap = std::make_shared<SceneSnapshot>();
      snap->key = next_snapshot_key_++;
      snap->top = scene_.build_top_level(static_transforms_);
      static_snapshot_ = snap;
    }
    return static_snapshot_;
  }
  if (auto it = snapshots_.find(t); it != snapshots_.end()) return it->second;
  auto snap = std::make_shared<SceneSnapshot>();
  snap->key = next_snapshot_key_++;
  snap->time = t;
  snap->top = scene_.build_top_level(transforms_at(t));
  snapshots_.emplace(t, snap);
  return snap;
}

std::vector<Eigen::Affine3f> SensorManager::transforms_at(double t) const {
  std::vector<Eigen::Affine3f> xfs = static_transforms_;
  for (const auto& a : attachments_) xfs[a.instance] = to_affine(compose(state_at(a.body, t).pose, a.offset));
  return xfs;
}

// Instances moving over [t0, t1], for sensors that sample the whole window;
// null when nothing moves (nothing attached, or an instantaneous window).
std::shared_ptr<const SceneSnapshot> SensorManager::motion_snapshot(double t0, double t1) {
  if (attachments_.empty() || !(t1 > t0)) return nullptr;
  if (auto it = motion_snapshots_.find({t0, t1}); it != motion_snapshots_.end()) return it->second;
  auto snap = std::make_shared<SceneSnapshot>();
  snap->key = next_snapshot_key_++;
  snap->time = t0;
  snap->top = scene_.build_motion_top_level(transforms_at(t0), transforms_at(t1));
  motion_snapshots_.emplace(std::make_pair(t0, t1), snap);
  return snap;
}

void SensorManager::submit_due_frames() {
  const double now = world_.time();
  for (const auto& sp : sensors_) {
    Sensor& s = *sp;
    uint64_t& k = next_frame_[s.id()];
    for (; s.frame_end(k) <= now + kTimeEps; ++k) {
      const double t0 = s.frame_start(k), t1 = s.frame_end(k);
      // Sensor-to-world: the mount body's interpolated pose composed with the mount.
      const auto sensor_pose_at = [&](double t) { return compose(state_at(s.mount().body, t).pose, s.mount().pose); };
      Pending p{s.frame_available(k), s.id(), k, {}};
      if (auto* rt = dynamic_cast<RayTracedSensor*>(&s)) {
        RenderTask task;
        task.sensor = rt;
        task.frame = k;
        task.stream = s.noise_stream();
        task.pose_start = sensor_pose_at(t0);
        task.pose_end = sensor_pose_at(t1);
        task.scene_start = snapshot_at(t0);
        task.scene_end = snapshot_at(t1);
        if (rt->samples_window()) task.scene_motion = motion_snapshot(t0, t1);
        task.atmosphere = scene_.atmosphere();
        p.result = workers_[plan_.device_of(s.id())]->submit(std::move(task));
      } else {
        auto& ls = static_cast<LockstepSensor&>(s);
        std::promise<FrameOutput> ready;
        p.result = ready.get_future();
        try {
          FrameOutput out;
          FilterContext ctx{nullptr, s.id(), k, s.noise_stream(), t0, t1};
          out.frame = ls.make_frame(k, ctx);
          out.frame.sensor = s.id();
          out.frame.sensor_name = s.name();
          out.frame.frame_id = s.frame_id();
          out.frame.sequence = k;
          out.frame.start = t0;
          out.frame.end = t1;
          out.frame.available = p.available;
          out.frame.pose_start = sensor_pose_at(t0);
          out.frame.pose_end = sensor_pose_at(t1);
          for (auto& f : s.host_filters()) {
            f->apply(out.frame, ctx);
            if (auto tap = std::dynamic_pointer_cast<Tap>(f)) out.taps.emplace_back(tap->point(), out.frame);
          }
          ready.set_value(std::move(out));
        } catch (...) {
          ready.set_exception(std::current_exception());
        }
      }
      pending_->push_back(std::move(p));
    }
  }
  // Delivery order: by availability, then sensor, then frame - fixed by the rig.
  std::stable_sort(pending_->begin(), pending_->end(), [](const Pending& a, const Pending& b) {
    return std::tie(a.available, a.sensor, a.frame) < std::tie(b.available, b.sensor, b.frame);
  });
}

void SensorManager::deliver(Pending& p) {
  FrameOutput out;
  try {
    out = p.result.get();
  } catch (const Error&) {  // a lockstep sensor's, thrown on this thread
    throw;
  } catch (const std::exception& e) {
    throw Error(e.what(), "sensor '" + sensors_[p.sensor]->name() + "' frame " + std::to_string(p.frame));
  }
  if (out.failure) throw Error(out.failure->reason, out.failure->where);
  // Every access point gets its frame even if a callback throws (a Python
  // controller's exception, say); the first exception then comes out.
  std::exception_ptr first;
  const auto deliver_to = [&first](AccessPoint& point, Frame frame) {
    try {
      point.deliver(std::move(frame));
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  };
  for (auto& [point, frame] : out.taps) deliver_to(*point, std::move(frame));
  deliver_to(sensors_[p.sensor]->output(), std::move(out.frame));
  if (first) std::rethrow_exception(first);
}

void SensorManager::deliver_due_frames(double now, bool wait_all) {
  while (!pending_->empty() && (pending_->front().available <= now + kTimeEps)) {
    Pending p = std::move(pending_->front());
    pending_->pop_front();  // a failed frame is dropped; the ones before it were delivered
    deliver(p);
  }
  if (wait_all)
    for (auto& p : *pending_) p.result.wait();
}

void SensorManager::prune_history() {
  double oldest = world_.time();
  for (const auto& s : sensors_) oldest = std::min(oldest, s->frame_start(next_frame_[s->id()]));
  // Keep the last sample at or before `oldest`: interpolation needs it.
  while (history_.size() > 1 && history_[1].time <= oldest) history_.pop_front();
  while (!snapshots_.empty() && snapshots_.begin()->first < oldest - kTimeEps) snapshots_.erase(snapshots_.begin());
  while (!motion_snapshots_.empty() && motion_snapshots_.begin()->first.first < oldest - kTimeEps)
    motion_snapshots_.erase(motion_snapshots_.begin());
}

void SensorManager::update() {
  const double now = world_.time();
  if (now < last_time_)
    throw Error("time went backwards: " + std::to_string(now) + " s after " + std::to_string(last_time_) + " s",
                "SensorManager::update");
  if (!started_) start();
  check_frames_due(now);
  last_time_ = now;
  record_sample();
  for (const auto& s : sensors_)
    if (auto* ls = dynamic_cast<LockstepSensor*>(s.get())) ls->on_step(now, history_.back().states[tracked_index(s->mount().body)], world_);
  submit_due_frames();
  prune_history();
  deliver_due_frames(now, false);
  progress_clock_.count_update(now);
  report_progress(false);
}

void SensorManager::flush() {
  if (!started_) return;
  deliver_due_frames(last_time_, true);
  report_progress(true);
}

// The plan as a user reads it: sensor ids with their names, then describe().
void SensorManager::log_plan() const {
  std::string sensors;
  for (const auto& s : sensors_) sensors += (sensors.empty() ? "" : ", ") + std::to_string(s->id()) + " " + s->name();
  log_info("SensorManager", options_.name.empty() ? "" : " '" + options_.name + "'", ": sensors ", sensors, " on ",
           device_count(), " device(s), plan:\n", plan_.describe());
}

void SensorManager::report_progress(bool final) {
  if (!options_.progress || !progress_clock_.due(options_.progress_interval, final)) return;
  Progress p = progress_clock_.snapshot(last_time_);
  for (const auto& s : sensors_) p.frames_delivered += s->output().delivered();
  p.frames_in_flight = pending_->size();
  p.final = final;
  options_.progress(p);
}

size_t SensorManager::device_count() const {
  return devices_.size() + remote_labels_.size();
}

std::string SensorManager::device_label(size_t d) const {
  return d < devices_.size() ? devices_[d].label() : remote_labels_.at(d - devices_.size());
}

std::vector<DeviceReport> SensorManager::report() const {
  std::vector<DeviceReport> out;
  for (size_t d = 0; d < device_count(); ++d) {
    DeviceReport r{device_label(d), 0, 0};
    if (d < workers_.size() && workers_[d]) {
      r.frames_rendered = workers_[d]->frames_rendered();
      r.scene_updates = workers_[d]->top_level_uploads();
    }
    out.push_back(r);
  }
  return out;
}

}  // namespace sensorcl
