// run_scenario: the stepping loop and the per-sensor files
// (sensors/scenario/scenario_run.hpp has the outputs).
#include "sensorcl/sensors/scenario/scenario_run.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>

#include <unistd.h>

#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/radar.hpp"
#include "sensorcl/sensors/radar_clusters.hpp"
#include "sensorcl/sensors/mcap_recorder.hpp"
#include "sensorcl/sensors/pointcloud_io.hpp"

namespace sensorcl {

namespace {

namespace fs = std::filesystem;

template <class... Args>
std::string format(const char* fmt, Args... args) {
  char line[1024];
  std::snprintf(line, sizeof line, fmt, args...);
  return line;
}

std::string frame_stem(uint64_t k) { return format("%06llu", static_cast<unsigned long long>(k)); }

// A text file whose every write is checked (Error naming it).
class TextFile {
public:
  explicit TextFile(fs::path path) : path_(std::move(path)), out_(path_, std::ios::binary | std::ios::trunc) {
    if (!out_) throw Error("cannot open for writing", path_.string());
  }
  void write(const std::string& text) {
    out_ << text;
    if (!out_) throw Error("cannot write", path_.string());
  }
  void close() {
    out_.close();
    if (!out_) throw Error("cannot write", path_.string());
  }

private:
  fs::path path_;
  std::ofstream out_;
};

void make_directory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create directory: " + ec.message(), dir.string());
}

// Creates DIR/<sensor>/ and removes the frame files of an earlier run.
void prepare_sensor_dir(const fs::path& dir) {
  make_directory(dir);
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string ext = entry.path().extension().string(), stem = entry.path().stem().string();
    const bool ours = (ext == ".exr" || ext == ".png" || ext == ".pcd") && stem.size() == 6 &&
                      stem.find_first_not_of("0123456789") == std::string::npos;
    if (ours && entry.is_regular_file()) fs::remove(entry.path(), ec);
    if (ec) throw Error("cannot remove an old frame: " + ec.message(), entry.path().string());
  }
  if (ec) throw Error("cannot list directory: " + ec.message(), dir.string());
}

std::string vec3(std::span<const float> v) { return format("%.9g,%.9g,%.9g", v[0], v[1], v[2]); }

// The per-sensor files and the manifest.
class FileOutputs {
public:
  explicit FileOutputs(fs::path dir) : dir_(std::move(dir)), manifest_(dir_ / "manifest.csv") {
    manifest_.write("sensor,frame,start_s,end_s,available_s,file\n");
  }

  void add(const ScenarioSensor& s) {
    const std::string& name = s.sensor->name();
    if (s.type == "gps" || s.type == "imu" || s.type == "magnetometer" || s.type == "radar") {
      auto& csv = csv_[name] = std::make_unique<TextFile>(dir_ / (name + ".csv"));
      if (s.type == "gps") csv->write("frame,t,latitude_deg,longitude_deg,altitude_m,east_m,north_m,up_m\n");
      if (s.type == "imu") csv->write("t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z\n");
      if (s.type == "magnetometer") csv->write("t,field_x_T,field_y_T,field_z_T\n");
      if (s.type == "radar")
        csv->write(
            "frame,t,range_m,azimuth_deg,elevation_deg,radial_velocity_mps,rcs_dbsm,snr_db,instance,class,object\n");
      return;
    }
    prepare_sensor_dir(dir_ / name);
    if (auto* c = dynamic_cast<const Camera*>(s.sensor.get())) write_camera_info(dir_ / name, c->camera_info(), name);
    if (auto* d = dynamic_cast<const DepthCamera*>(s.sensor.get()))
      write_camera_info(dir_ / name, d->camera_info(), name);
  }

  void write(const ScenarioSensor& s, const Frame& f) {
    const std::string& name = s.sensor->name();
    std::string file;
    if (s.type == "lidar") {
      file = name + "/" + frame_stem(f.sequence) + ".pcd";
      write_pcd(dir_ / file, lidar_points(f), true);
    } else if (s.type == "camera") {
      file = write_image(name, f);
    } else if (s.type == "depth_camera") {
      const Channel& range = f.channel("range");
      file = name + "/" + frame_stem(f.sequence) + ".exr";
      write_exr(dir_ / file, range);
      if (s.preview_every > 0 && f.sequence % s.preview_every == 0) {
        const auto* d = dynamic_cast<const DepthCamera*>(s.sensor.get());
        const float max_range = d ? static_cast<float>(d->params().max_range) : 200.0f;
        write_png(dir_ / name / (frame_stem(f.sequence) + ".png"), range_to_gray8(range, max_range), range.width,
                  range.height, 1);
      }
    } else {
      write_row(s, f);
      file = name + ".csv";
    }
    manifest_.write(format("%s,%llu,%.6f,%.6f,%.6f,%s\n", name.c_str(), static_cast<unsigned long long>(f.sequence),
                           f.start, f.end, f.available, file.c_str()));
  }

  void close() {
    manifest_.close();
    for (auto& [name, csv] : csv_) csv->close();
  }

private:
  // An 8-bit image as PNG ("rgba8" without alpha, or a 1-component uint8
  // channel), else "color" as EXR.
  std::string write_image(const std::string& name, const Frame& f) {
    const std::string stem = name + "/" + frame_stem(f.sequence);
    if (const Channel* rgba = f.find("rgba8")) {
      const std::span<const uint8_t> bytes = rgba->values<uint8_t>();
      std::vector<uint8_t> rgb(size_t(rgba->width) * rgba->height * 3);
      for (size_t i = 0, n = rgb.size() / 3; i < n; ++i)
        for (size_t c = 0; c < 3; ++c) rgb[3 * i + c] = bytes[4 * i + c];
      write_png(dir_ / (stem + ".png"), rgb, rgba->width, rgba->height, 3);
      return stem + ".png";
    }
    write_exr(dir_ / (stem + ".exr"), f.channel("color"));
    return stem + ".exr";
  }

  void write_row(const ScenarioSensor& s, const Frame& f) {
    TextFile& csv = *csv_.at(s.sensor->name());
    if (s.type == "gps") {
      const std::span<const float> enu = f.channel("enu").floats();
      csv.write(format("%llu,%.6f,%.9f,%.9f,%.4f,%.4f,%.4f,%.4f\n", static_cast<unsigned long long>(f.sequence),
                       gps_value(f, "time"), gps_value(f, "latitude"), gps_value(f, "longitude"),
                       gps_value(f, "altitude"), enu[0], enu[1], enu[2]));
    } else if (s.type == "radar") {
      write_radar_rows(csv, s.sensor->name(), f);
    } else if (s.type == "imu") {
      csv.write(format("%.6f,%s,%s\n", f.start, vec3(f.channel("accel").floats()).c_str(),
                       vec3(f.channel("gyro").floats()).c_str()));
    } else {
      csv.write(format("%.6f,%s\n", f.start, vec3(f.channel("field").floats()).c_str()));
    }
  }

  // One row per detection (sensors/radar.hpp), ids and object -1 where
  // unknown; with a radar_clusters filter, <name>_objects.csv one row per
  // object (sensors/radar_clusters.hpp), opened at its first frame.
  void write_radar_rows(TextFile& csv, const std::string& name, const Frame& f) {
    constexpr double kDeg = 180.0 / M_PI;
    const auto id = [](uint32_t v) { return v == kNoId ? -1LL : static_cast<long long>(v); };
    const Channel* cluster = f.find("cluster");
    for (const RadarDetection& d : radar_detections(f)) {
      const uint32_t object = cluster && d.element < cluster->size() ? cluster->values<uint32_t>()[d.element] : kNoId;
      csv.write(format("%llu,%.6f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%lld,%lld,%lld\n",
                       static_cast<unsigned long long>(f.sequence), f.start, d.range, d.azimuth * kDeg,
                       d.elevation * kDeg, d.radial_velocity, d.rcs_dbsm, d.snr_db, id(d.instance), id(d.class_id),
                       id(object)));
    }
    if (!f.find("objects")) return;
    auto& objects = csv_[name + "_objects"];
    if (!objects) {
      objects = std::make_unique<TextFile>(dir_ / (name + "_objects.csv"));
      objects->write("frame,t,object,x_m,y_m,z_m,range_m,azimuth_deg,radial_velocity_mps,rcs_dbsm,extent_m,members,"
                     "instance\n");
    }
    const auto list = radar_objects(f);
    for (size_t i = 0; i < list.size(); ++i) {
      const RadarObject& o = list[i];
      objects->write(format("%llu,%.6f,%zu,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%u,%lld\n",
                            static_cast<unsigned long long>(f.sequence), f.start, i, o.x, o.y, o.z, o.range,
                            o.azimuth * kDeg, o.radial_velocity, o.rcs_dbsm, o.extent, o.members, id(o.instance)));
    }
  }

  fs::path dir_;
  TextFile manifest_;
  std::map<std::string, std::unique_ptr<TextFile>> csv_;
};

ProgressCallback progress_printer(double total_seconds) {
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  return [total_seconds, terminal](const Progress& p) {
    const double share = total_seconds > 0 ? std::min(1.0, p.simulated_time / total_seconds) : 1.0;
    if (terminal) {
      const int filled = static_cast<int>(share * 30);
      std::fprintf(stderr, "\rsensorcl: [%s%s] %5.1f%% %.2f / %.2f s, %llu frames, real-time factor %.2f%s",
                   std::string(filled, '#').c_str(), std::string(30 - filled, ' ').c_str(), 100 * share,
                   p.simulated_time, total_seconds, static_cast<unsigned long long>(p.frames_delivered),
                   p.real_time_factor(), p.final ? "\n" : "");
    } else {
      std::fprintf(stderr, "sensorcl: %.2f of %.2f s simulated, %llu frames, %.1f s wall, real-time factor %.2f\n",
                   p.simulated_time, total_seconds, static_cast<unsigned long long>(p.frames_delivered),
                   p.wall_seconds, p.real_time_factor());
    }
    std::fflush(stderr);
  };
}

std::string body_name(const Scenario& s, BodyId id) {
  for (const ScenarioBody& b : s.bodies)
    if (b.id == id) return b.name;
  return "world";
}

}  // namespace

std::string ScenarioRunSummary::describe() const {
  std::string s = format("sensorcl: %.2f s simulated in %.2f s wall, real-time factor %.3g, seed %llu\n",
                         simulated_s, wall_s, real_time_factor, static_cast<unsigned long long>(seed));
  if (stopped)
    s += format("stopped early, at %g of %g simulated s: the frames due until then are all written\n", simulated_s,
                duration_s);
  s += "frames per sensor:\n";
  for (const SensorRunSummary& r : sensors)
    s += format("  %-16s %-13s %7.2f Hz %8llu frames\n", r.name.c_str(), r.type.c_str(), r.rate_hz,
                static_cast<unsigned long long>(r.frames));
  s += "devices:\n";
  for (const DeviceReport& d : devices)
    s += format("  %s: %llu frames rendered, %llu scene updates\n", d.device.c_str(),
                static_cast<unsigned long long>(d.frames_rendered), static_cast<unsigned long long>(d.scene_updates));
  s += "plan:\n" + plan;
  if (!mcap_messages.empty()) {
    uint64_t total = 0;
    for (const auto& [topic, n] : mcap_messages) total += n;
    s += format("mcap: %llu messages on %zu topics in %s\n", static_cast<unsigned long long>(total),
                mcap_messages.size(), (out / "run.mcap").string().c_str());
  }
  s += "outputs in " + out.string() + "\n";
  return s;
}

namespace {

ScenarioRunSettings resolved_settings(const Scenario& scenario, const ScenarioRunOptions& options) {
  ScenarioRunSettings run = scenario.run;
  if (options.seconds) run.duration_s = *options.seconds;
  if (options.seed) run.seed = *options.seed;
  if (options.devices) run.devices = *options.devices;
  if (options.out) run.out = *options.out;
  if (options.files) run.write_files = *options.files;
  if (options.mcap) run.write_mcap = *options.mcap;
  if (!(run.duration_s > 0) || !(run.step_s > 0)) throw Error("duration and step must be > 0", "run");
  return run;
}

DeviceSet open_devices(unsigned count) {
  DeviceSelector selector;
  selector.max_devices = count;
  DeviceSet devices = DeviceSet::open(selector);
  if (count > 0 && devices.size() < count)
    throw Error(std::to_string(count) + " devices requested but only " + std::to_string(devices.size()) +
                    " OpenCL device(s) found (several PoCL CPU devices: POCL_DEVICES=\"pthread pthread\")",
                "devices");
  return devices;
}

}  // namespace

// The scenario's sensors outlive a run (they belong to the scenario): on every
// way out, a constructor that throws included, their callbacks must let go
// of the run's recorders.
struct CallbackRelease {
  Scenario& scenario;
  ~CallbackRelease() {
    for (const ScenarioSensor& s : scenario.sensors) s.sensor->output().on_shared_frame({});
  }
};

// Members in construction order: the recorders outlive the manager, whose
// callbacks use them.
struct ScenarioRun::Impl {
  Scenario& scenario;
  CallbackRelease release;
  ScenarioRunOptions options;
  ScenarioRunSettings run;
  std::chrono::steady_clock::time_point t_start = std::chrono::steady_clock::now(), t_sim;
  DeviceSet devices;
  std::unique_ptr<FileOutputs> files;
  std::unique_ptr<McapRecorder> mcap;
  std::unique_ptr<SensorManager> manager;
  long long steps = 0, taken = 0;
  bool finished = false;

  Impl(Scenario& s, const ScenarioRunOptions& o)
      : scenario(s), release{s}, options(o), run(resolved_settings(s, o)), devices(open_devices(run.devices)) {
    make_directory(run.out);
    if (run.write_files) files = std::make_unique<FileOutputs>(run.out);
    if (run.write_mcap) {
      McapRecorderOptions mcap_options;
      mcap_options.compression = run.mcap_compression == McapCompression::Zstd ? "zstd" : "";
      mcap_options.image_format = run.mcap_images;
      mcap = std::make_unique<McapRecorder>(run.out / "run.mcap", mcap_options);
    }
    ManagerOptions manager_options{.seed = run.seed};
    manager_options.remote_devices = options.remote_devices;
    if (options.progress) manager_options.progress = progress_printer(duration());
    manager = std::make_unique<SensorManager>(scenario.scene, scenario.world, devices, manager_options);
    for (const ScenarioAttachment& a : scenario.attachments) manager->attach_instance(a.instance, a.body, a.offset);
    for (const ScenarioSensor& s : scenario.sensors) add_sensor(s);
    steps = std::llround(run.duration_s / run.step_s);
    t_sim = std::chrono::steady_clock::now();
    record_tf();
    manager->update();
  }

  double duration() const { return std::floor(run.duration_s / run.step_s + 0.5) * run.step_s; }

  void add_sensor(const ScenarioSensor& s) {
    if (files && s.files) files->add(s);
    if (mcap && s.mcap) mcap->add_sensor(*s.sensor, body_name(scenario, s.sensor->mount().body));
    s.sensor->output().set_history(1);
    s.sensor->output().on_shared_frame([this, &s](const std::shared_ptr<const Frame>& f) {
      if (files && s.files) files->write(s, *f);
      if (mcap && s.mcap) mcap->record(*f);
      if (options.on_frame) options.on_frame(*f);
      if (options.on_shared_frame) options.on_shared_frame(f);
    });
    manager->add_sensor(s.sensor);
  }

  void record_tf() {
    if (!mcap) return;
    std::vector<std::pair<std::string, Pose>> poses;
    for (const ScenarioBody& b : scenario.bodies) poses.emplace_back(b.name, scenario.world.state(b.id).pose);
    mcap->record_tf(scenario.world.time(), poses);
  }

  void step() {
    if (finished || taken >= steps) throw Error("the run has no steps left", "ScenarioRun::step");
    scenario.step(run.step_s);
    record_tf();
    manager->update();
    ++taken;
  }

  ScenarioRunSummary finish();
};

ScenarioRunSummary ScenarioRun::Impl::finish() {
  if (finished) throw Error("the run is finished already", "ScenarioRun::finish");
  finished = true;
  manager->flush();
  const double sim_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_sim).count();

  ScenarioRunSummary summary;
  summary.out = run.out;
  summary.seed = run.seed;
  summary.simulated_s = scenario.world.time();
  summary.duration_s = duration();
  summary.stopped = taken < steps;
  summary.real_time_factor = sim_wall > 0 ? summary.simulated_s / sim_wall : 0.0;
  for (const ScenarioSensor& s : scenario.sensors)
    summary.sensors.push_back({s.sensor->name(), s.type, s.sensor->timing().rate, s.sensor->output().delivered()});
  summary.plan = manager->plan().describe();
  summary.devices = manager->report();
  if (files) files->close();
  if (mcap) {
    mcap->close();
    summary.mcap_messages = mcap->message_counts();
    // The recorder's own counts, for readers to check the file against.
    TextFile topics(run.out / "mcap_topics.csv");
    std::string rows = "topic,messages\n";
    for (const auto& [topic, n] : summary.mcap_messages)
      rows += format("%s,%llu\n", topic.c_str(), static_cast<unsigned long long>(n));
    topics.write(rows);
    topics.close();
  }
  TextFile plan(run.out / "plan.txt");
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::string text = "scenario " + scenario.file.string() + "\nsensors (id name: type, rate, window, lag):\n";
  for (const ScenarioSensor& s : scenario.sensors) {
    const SensorTiming& t = s.sensor->timing();
    text += format("  %u %s: %s, %g Hz, window %g s, lag %g s, on %s\n", s.sensor->id(), s.sensor->name().c_str(),
                   s.type.c_str(), t.rate, t.window, t.lag, body_name(scenario, s.sensor->mount().body).c_str());
  }
  text += "\nplan:\n" + summary.plan + "\nreport:\n";
  for (const DeviceReport& r : summary.devices)
    text += format("%s: %llu frames rendered, %llu scene updates\n", r.device.c_str(),
                   static_cast<unsigned long long>(r.frames_rendered), static_cast<unsigned long long>(r.scene_updates));
  plan.write(text);
  plan.close();
  return summary;
}

ScenarioRun::ScenarioRun(Scenario& scenario, const ScenarioRunOptions& options)
    : impl_(std::make_unique<Impl>(scenario, options)) {}

ScenarioRun::~ScenarioRun() = default;

bool ScenarioRun::done() const { return impl_->finished || impl_->taken >= impl_->steps; }
void ScenarioRun::step() { impl_->step(); }
double ScenarioRun::time() const { return impl_->scenario.world.time(); }
double ScenarioRun::duration() const { return impl_->duration(); }
ScenarioRunSummary ScenarioRun::finish() { return impl_->finish(); }

ScenarioRunSummary run_scenario(Scenario& scenario, const ScenarioRunOptions& options) {
  ScenarioRun run(scenario, options);
  while (!run.done() && !(options.stop && options.stop())) run.step();
  return run.finish();
}

}  // namespace sensorcl
