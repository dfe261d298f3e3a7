// The MPI mode of `sensorcl run`: sensors/scenario/cli/mpi_ranks.hpp.
//
// One thread per process talks MPI after MPI_Init_thread: rank 0's
// communication thread, and the serving loop of the other ranks. They poll
// (MPI_Iprobe, MPI_Test) and sleep briefly when idle instead of blocking in
// MPI, so a rank with one core leaves it to its device, and a silent peer is
// noticed by its missing heartbeat instead of hanging a blocking call.
#include "sensors/scenario/cli/mpi_ranks.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <future>
#include <map>
#include <mutex>
#include <string_view>
#include <thread>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/noise_stream.hpp"
#include "sensorcl/engine/remote_render.hpp"

namespace sensorcl::mpi {
namespace {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<uint8_t>;

enum Tag : int {
  kHello = 1,  // rank r -> 0: the scenario's fingerprint, then one device label per line
  kFatal,      // rank r -> 0: why it cannot serve
  kSnapshot,   // 0 -> r: encode_snapshot
  kDrop,       // 0 -> r: keys of snapshots no request will name again
  kRequest,    // 0 -> r: task id, device index, encode_request
  kResult,     // r -> 0: task id, encode_output
  kHeartbeat,  // both ways, empty
  kStop,       // 0 -> r: the run is over
};

constexpr double kHeartbeatS = 1.0;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// What both ends must agree on to render the same frames: the geometry and
// the rig, in the manager's sensor order.
std::string fingerprint(const Scenario& s) {
  const auto& triangles = s.scene.geometry().triangles;
  const std::string_view bytes(reinterpret_cast<const char*>(triangles.data()), triangles.size() * sizeof(triangles[0]));
  std::string f = std::to_string(s.scene.instance_count()) + " instances, geometry " +
                  std::to_string(fnv1a64(bytes)) + ", sensors";
  for (const ScenarioSensor& sensor : s.sensors) f += " " + sensor.sensor->name();
  return f;
}

template <class T>
void append(Bytes& b, const T& v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  b.insert(b.end(), p, p + sizeof(T));
}

template <class T>
T read_at(const Bytes& b, size_t at) {
  if (b.size() < at + sizeof(T)) throw Error("a message is truncated", "MPI");
  T v;
  std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}

std::string as_text(const Bytes& b) { return {b.begin(), b.end()}; }
Bytes as_bytes(const std::string& s) { return {s.begin(), s.end()}; }

struct Message {
  int peer = 0, tag = 0;
  Bytes bytes;
};

// Non-blocking sends that keep their buffers until MPI is done with them.
class Sender {
public:
  void post(Message m) {
    in_flight_.push_back({std::move(m), MPI_REQUEST_NULL});
    Posted& p = in_flight_.back();
    MPI_Isend(p.message.bytes.data(), static_cast<int>(p.message.bytes.size()), MPI_BYTE, p.message.peer,
              p.message.tag, MPI_COMM_WORLD, &p.request);
  }
  void progress() {
    for (auto it = in_flight_.begin(); it != in_flight_.end();) {
      int done = 0;
      MPI_Test(&it->request, &done, MPI_STATUS_IGNORE);
      it = done ? in_flight_.erase(it) : std::next(it);
    }
  }
  bool idle() const { return in_flight_.empty(); }
  // For a job about to be aborted: sends to a rank that hangs may never
  // complete, and MPI may still read their buffers, so they are left alive.
  void abandon() {
    if (!in_flight_.empty()) static_cast<void>(new std::deque<Posted>(std::move(in_flight_)));
  }

private:
  struct Posted {
    Message message;
    MPI_Request request;
  };
  std::deque<Posted> in_flight_;  // a deque keeps each element (and its MPI_Request) in place
};

// The next message from `source` (MPI_ANY_SOURCE: anyone), if one has come.
bool try_receive(int source, Message& m) {
  int ready = 0;
  MPI_Status status;
  MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &ready, &status);
  if (!ready) return false;
  int count = 0;
  MPI_Get_count(&status, MPI_BYTE, &count);
  m.peer = status.MPI_SOURCE;
  m.tag = status.MPI_TAG;
  m.bytes.resize(static_cast<size_t>(count));
  MPI_Recv(m.bytes.data(), count, MPI_BYTE, m.peer, m.tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return true;
}

// Sleeps a little longer each idle round, up to 2 ms: quick answers while
// frames flow, no spinning while a device renders.
class Backoff {
public:
  void busy() { wait_us_ = 20; }
  void idle() {
    std::this_thread::sleep_for(std::chrono::microseconds(wait_us_));
    wait_us_ = std::min(wait_us_ * 2, 2000);
  }

private:
  int wait_us_ = 20;
};

std::string rank_name(int r) { return "rank " + std::to_string(r); }

std::string silent_for(double timeout_s) {
  char text[64];
  std::snprintf(text, sizeof text, "sent nothing for %g s (--rank-timeout)", timeout_s);
  return text;
}

}  // namespace

std::string Traffic::describe() const {
  char line[512];
  std::snprintf(line, sizeof line,
                "mpi: %d ranks; to ranks: %llu scene updates (%llu bytes, %.0f per update), %llu requests (%llu "
                "bytes); from ranks: %llu frames (%llu bytes)\n",
                ranks, static_cast<unsigned long long>(scene_updates), static_cast<unsigned long long>(snapshot_bytes),
                scene_updates ? double(snapshot_bytes) / double(scene_updates) : 0.0,
                static_cast<unsigned long long>(requests), static_cast<unsigned long long>(request_bytes),
                static_cast<unsigned long long>(frames), static_cast<unsigned long long>(frame_bytes));
  return line;
}

Session::Session() {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_MULTIPLE, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  if (provided < MPI_THREAD_SERIALIZED) {
    std::fprintf(stderr, "sensorcl: this MPI library cannot be called from a second thread (MPI_THREAD_SERIALIZED)\n");
    abort(1);
  }
}

Session::~Session() { MPI_Finalize(); }

void Session::abort(int code) {
  std::fflush(stdout);
  std::fflush(stderr);
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

// ---------------------------------------------------------------- rank 0 --

class Ranks {
public:
  Ranks(int size, const Scenario& scenario, double timeout_s);
  ~Ranks();

  const std::vector<std::string>& labels() const { return labels_; }
  std::future<FrameOutput> submit(size_t device, RenderTask task);
  uint64_t frames_rendered(size_t device) const;
  uint64_t scene_updates(size_t device) const;
  Traffic stop();

private:
  struct Peer {
    Clock::time_point last_heard = Clock::now(), last_sent = Clock::now();
    std::map<uint64_t, std::weak_ptr<const SceneSnapshot>> sent;  // snapshots it holds
    std::string lost;                                             // why it is gone; empty: alive
  };
  struct Waiting {
    std::promise<FrameOutput> promise;
    const Sensor* sensor;
    size_t device;
  };
  struct Device {
    int rank;
    uint32_t index;  // on that rank
    uint64_t frames = 0, scene_updates = 0;
  };

  void loop();
  void handle(const Message& m);
  void lose(int rank, const std::string& reason);  // under mutex_
  void queue(int rank, Tag tag, Bytes bytes);      // under mutex_

  double timeout_s_;
  std::vector<std::string> labels_;
  mutable std::mutex mutex_;
  std::vector<Device> devices_;
  std::vector<Peer> peers_;  // by rank (0 unused)
  std::deque<Message> outbox_;
  std::map<uint64_t, Waiting> waiting_;  // by task id
  uint64_t next_task_ = 0;
  Traffic traffic_;
  bool stopping_ = false;
  bool abandoning_ = false;  // stopping after a failure: no waiting for sends
  std::thread thread_;
};

namespace {

class RemoteQueue : public RenderQueue {
public:
  RemoteQueue(std::shared_ptr<Ranks> ranks, size_t device) : ranks_(std::move(ranks)), device_(device) {}
  std::future<FrameOutput> submit(RenderTask task) override { return ranks_->submit(device_, std::move(task)); }
  uint64_t top_level_uploads() const override { return ranks_->scene_updates(device_); }
  uint64_t frames_rendered() const override { return ranks_->frames_rendered(device_); }

private:
  std::shared_ptr<Ranks> ranks_;
  size_t device_;
};

class RanksAsDevices : public RemoteDevices {
public:
  explicit RanksAsDevices(std::shared_ptr<Ranks> ranks) : ranks_(std::move(ranks)) {}
  std::vector<std::string> labels() const override { return ranks_->labels(); }
  std::unique_ptr<RenderQueue> open(size_t index) override { return std::make_unique<RemoteQueue>(ranks_, index); }

private:
  std::shared_ptr<Ranks> ranks_;
};

}  // namespace

// Waits for every rank's hello (on the caller's thread), then starts the
// communication thread.
Ranks::Ranks(int size, const Scenario& scenario, double timeout_s) : timeout_s_(timeout_s), peers_(size_t(size)) {
  traffic_.ranks = size;
  const std::string expected = fingerprint(scenario);
  for (int r = 1; r < size; ++r) {
    const Clock::time_point start = Clock::now();
    Message m;
    Backoff backoff;
    while (!try_receive(r, m)) {
      if (seconds_since(start) > timeout_s_)
        throw Error(silent_for(timeout_s_) + " since rank 0 started: no hello", rank_name(r));
      backoff.idle();
    }
    if (m.tag == kFatal) throw Error(as_text(m.bytes), rank_name(r));
    if (m.tag != kHello) throw Error("spoke before its hello (tag " + std::to_string(m.tag) + ")", rank_name(r));
    const std::string hello = as_text(m.bytes);
    const size_t eol = hello.find('\n');
    if (hello.substr(0, eol) != expected)
      throw Error("loaded another scenario (" + hello.substr(0, eol) + ") than rank 0 (" + expected + ")",
                  rank_name(r));
    uint32_t index = 0;
    for (size_t at = eol; at != std::string::npos;) {
      const size_t next = hello.find('\n', at + 1);
      labels_.push_back(rank_name(r) + " " + hello.substr(at + 1, next == std::string::npos ? next : next - at - 1));
      devices_.push_back({r, index++});
      at = next;
    }
    peers_[size_t(r)].last_heard = Clock::now();
  }
  thread_ = std::thread([this] { loop(); });
}

Ranks::~Ranks() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = abandoning_ = true;
    for (int r = 1; r < int(peers_.size()); ++r)
      if (peers_[size_t(r)].lost.empty()) lose(r, "the run ended before its frames came back");
  }
  if (thread_.joinable()) thread_.join();
}

void Ranks::queue(int rank, Tag tag, Bytes bytes) { outbox_.push_back({rank, tag, std::move(bytes)}); }

std::future<FrameOutput> Ranks::submit(size_t device, RenderTask task) {
  std::lock_guard lock(mutex_);
  Device& d = devices_.at(device);
  Peer& peer = peers_[size_t(d.rank)];
  if (!peer.lost.empty()) {
    FrameOutput failed;
    failed.failure = FrameFailure{peer.lost, rank_name(d.rank)};
    task.result.set_value(std::move(failed));
    return task.result.get_future();
  }
  // Snapshots the rank holds but rank 0 no longer does: no request names them again.
  Bytes dropped;
  for (auto it = peer.sent.begin(); it != peer.sent.end();) {
    if (!it->second.expired()) {
      ++it;
      continue;
    }
    append(dropped, it->first);
    it = peer.sent.erase(it);
  }
  if (!dropped.empty()) queue(d.rank, kDrop, std::move(dropped));
  for (const auto* snap : {&task.scene_start, &task.scene_end, &task.scene_motion}) {
    if (!*snap || peer.sent.count((*snap)->key)) continue;
    Bytes packet = encode_snapshot(**snap);
    peer.sent.emplace((*snap)->key, *snap);
    ++traffic_.scene_updates, ++d.scene_updates;
    traffic_.snapshot_bytes += packet.size();
    queue(d.rank, kSnapshot, std::move(packet));
  }
  const uint64_t id = next_task_++;
  Bytes request;
  append(request, id);
  append(request, d.index);
  const Bytes body = encode_request(task);
  request.insert(request.end(), body.begin(), body.end());
  ++traffic_.requests;
  traffic_.request_bytes += request.size();
  queue(d.rank, kRequest, std::move(request));
  auto future = task.result.get_future();
  waiting_.emplace(id, Waiting{std::move(task.result), task.sensor, device});
  return future;
}

uint64_t Ranks::frames_rendered(size_t device) const {
  std::lock_guard lock(mutex_);
  return devices_.at(device).frames;
}

uint64_t Ranks::scene_updates(size_t device) const {
  std::lock_guard lock(mutex_);
  return devices_.at(device).scene_updates;
}

// Fails every frame waiting on `rank`; later requests to it fail at once.
void Ranks::lose(int rank, const std::string& reason) {
  peers_[size_t(rank)].lost = reason;
  for (auto it = waiting_.begin(); it != waiting_.end();) {
    if (devices_[it->second.device].rank != rank) {
      ++it;
      continue;
    }
    FrameOutput failed;
    failed.failure = FrameFailure{reason, rank_name(rank)};
    it->second.promise.set_value(std::move(failed));
    it = waiting_.erase(it);
  }
}

void Ranks::handle(const Message& m) {
  std::lock_guard lock(mutex_);
  Peer& peer = peers_.at(size_t(m.peer));
  peer.last_heard = Clock::now();
  if (m.tag == kHeartbeat) return;
  if (m.tag == kFatal) return lose(m.peer, as_text(m.bytes));
  if (m.tag != kResult) return lose(m.peer, "sent a message rank 0 does not expect (tag " + std::to_string(m.tag) + ")");
  const auto id = read_at<uint64_t>(m.bytes, 0);
  auto it = waiting_.find(id);
  if (it == waiting_.end()) return lose(m.peer, "returned a frame that was never asked of it");
  FrameOutput out;
  try {
    out = decode_output(std::span<const uint8_t>(m.bytes).subspan(sizeof(uint64_t)), *it->second.sensor);
  } catch (const Error& e) {
    out.failure = FrameFailure{e.reason(), e.where() + " from " + rank_name(m.peer)};
  }
  if (out.failure && out.failure->where.find("rank ") == std::string::npos) out.failure->where += " on " + rank_name(m.peer);
  ++devices_[it->second.device].frames;
  ++traffic_.frames;
  traffic_.frame_bytes += m.bytes.size();
  it->second.promise.set_value(std::move(out));
  waiting_.erase(it);
}

void Ranks::loop() {
  Sender sender;
  Backoff backoff;
  bool stop_sent = false;
  for (;;) {
    bool busy = false;
    std::deque<Message> posting;
    {
      std::lock_guard lock(mutex_);
      posting.swap(outbox_);
      const Clock::time_point now = Clock::now();
      for (int r = 1; r < int(peers_.size()); ++r) {
        Peer& peer = peers_[size_t(r)];
        if (!peer.lost.empty()) continue;
        if (seconds_since(peer.last_heard) > timeout_s_)
          lose(r, silent_for(timeout_s_) + ": it died or hangs");
        else if (stopping_ && !stop_sent)
          posting.push_back({r, kStop, {}});
        else if (seconds_since(peer.last_sent) > kHeartbeatS)
          posting.push_back({r, kHeartbeat, {}});
      }
      for (const Message& m : posting) peers_[size_t(m.peer)].last_sent = now;
      if (stopping_) stop_sent = true;
    }
    for (Message& m : posting) {
      busy = true;
      sender.post(std::move(m));
    }
    sender.progress();
    Message in;
    while (!stop_sent && try_receive(MPI_ANY_SOURCE, in)) {
      busy = true;
      handle(in);
    }
    if (stop_sent && sender.idle()) return;
    if (stop_sent) {
      std::lock_guard lock(mutex_);
      if (abandoning_) return sender.abandon();
    }
    if (busy) backoff.busy();
    else backoff.idle();
  }
}

Traffic Ranks::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  thread_.join();
  std::lock_guard lock(mutex_);
  return traffic_;
}

std::shared_ptr<Ranks> connect_ranks(Session& session, const Scenario& scenario, double timeout_s) {
  return std::make_shared<Ranks>(session.size(), scenario, timeout_s);
}

std::shared_ptr<RemoteDevices> remote_devices(const std::shared_ptr<Ranks>& ranks) {
  return std::make_shared<RanksAsDevices>(ranks);
}

Traffic stop_ranks(Ranks& ranks) { return ranks.stop(); }

// ------------------------------------------------------------ ranks > 0 --

namespace {

struct Job {
  uint64_t id;
  SensorId sensor;
  std::future<FrameOutput> output;
};

// Rank r's side of a run: it answers rank 0's messages until kStop.
class Server {
public:
  Server(int rank, Scenario& scenario, DeviceSet& devices, double timeout_s)
      : rank_(rank), timeout_s_(timeout_s), ids_(scenario.scene, scenario.world, devices),
        server_(scenario.scene, rig(scenario), devices) {}

  void run(const std::string& hello) {
    sender_.post({0, kHello, as_bytes(hello)});
    Backoff backoff;
    for (bool stopped = false; !(stopped && jobs_.empty() && sender_.idle());) {
      bool busy = false;
      Message m;
      while (!stopped && try_receive(0, m)) {
        busy = true;
        last_heard_ = Clock::now();
        stopped = m.tag == kStop;
        handle(m);
      }
      busy |= send_finished();
      sender_.progress();
      if (seconds_since(last_sent_) > kHeartbeatS) send({0, kHeartbeat, {}});
      if (!stopped && seconds_since(last_heard_) > timeout_s_)
        throw Error("rank 0 " + silent_for(timeout_s_), rank_name(rank_));
      if (busy) backoff.busy();
      else backoff.idle();
    }
  }

private:
  // The scenario's sensors, given their ids by a manager as rank 0's are.
  std::vector<std::shared_ptr<Sensor>> rig(Scenario& scenario) {
    std::vector<std::shared_ptr<Sensor>> sensors;
    for (const ScenarioSensor& s : scenario.sensors) {
      ids_.add_sensor(s.sensor);
      sensors.push_back(s.sensor);
    }
    return sensors;
  }

  void send(Message m) {
    last_sent_ = Clock::now();
    sender_.post(std::move(m));
  }

  void handle(const Message& m) {
    if (m.tag == kSnapshot) return server_.add_snapshot(m.bytes);
    if (m.tag == kDrop) {
      for (size_t at = 0; at + sizeof(uint64_t) <= m.bytes.size(); at += sizeof(uint64_t))
        server_.drop_snapshot(read_at<uint64_t>(m.bytes, at));
      return;
    }
    if (m.tag != kRequest) return;  // heartbeat, stop
    const auto id = read_at<uint64_t>(m.bytes, 0);
    const auto device = read_at<uint32_t>(m.bytes, sizeof(uint64_t));
    const size_t header = sizeof(uint64_t) + sizeof(uint32_t);
    Job job{id, 0, {}};
    try {
      const RenderRequest request = decode_request(std::span<const uint8_t>(m.bytes).subspan(header));
      job.sensor = request.sensor;
      job.output = server_.submit(device, request);
    } catch (const Error& e) {  // this frame fails on rank 0; the rank serves on
      std::promise<FrameOutput> failed;
      failed.set_value(FrameOutput{{}, {}, FrameFailure{e.reason(), e.where()}});
      job.output = failed.get_future();
    }
    jobs_.push_back(std::move(job));
  }

  // Sends each finished frame back; true if any was.
  bool send_finished() {
    bool any = false;
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      if (it->output.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
        ++it;
        continue;
      }
      const FrameOutput out = it->output.get();
      Bytes bytes;
      append(bytes, it->id);
      const Bytes body = encode_output(out, server_.sensor(it->sensor));
      bytes.insert(bytes.end(), body.begin(), body.end());
      send({0, kResult, std::move(bytes)});
      it = jobs_.erase(it);
      any = true;
    }
    return any;
  }

  int rank_;
  double timeout_s_;
  SensorManager ids_;
  RenderServer server_;
  Sender sender_;
  std::deque<Job> jobs_;
  Clock::time_point last_heard_ = Clock::now(), last_sent_ = Clock::now();
};

}  // namespace

void serve(Session& session, Scenario& scenario, const ScenarioRunOptions& options, double timeout_s) {
  const int rank = session.rank();
  std::string hello = fingerprint(scenario);
  try {
    DeviceSelector selector;
    selector.max_devices = options.devices ? *options.devices : scenario.run.devices;
    DeviceSet devices = DeviceSet::open(selector);
    if (selector.max_devices > 0 && devices.size() < selector.max_devices)
      throw Error(std::to_string(selector.max_devices) + " devices requested but only " +
                      std::to_string(devices.size()) + " found",
                  rank_name(rank));
    Server server(rank, scenario, devices, timeout_s);
    for (size_t d = 0; d < devices.size(); ++d) hello.append(1, '\n').append(devices[d].label());
    server.run(hello);
  } catch (const Error& e) {
    // Tell rank 0 why and wait for its stop: rank 0 fails the run, writes
    // what was delivered and ends the job.
    const std::string reason = e.what();
    MPI_Send(reason.data(), static_cast<int>(reason.size()), MPI_BYTE, 0, kFatal, MPI_COMM_WORLD);
    Clock::time_point heard = Clock::now();
    Backoff backoff;
    for (Message m; seconds_since(heard) < timeout_s;) {
      if (!try_receive(0, m)) {
        backoff.idle();
        continue;
      }
      if (m.tag == kStop) break;
      heard = Clock::now();
    }
    throw;
  }
}

}  // namespace sensorcl::mpi
