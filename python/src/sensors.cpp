// Devices, sensors and the sensor manager for Python. Sensors are built from
// the same entries as a rig file's (sensor_from_json): the package's
// sensorcl.lidar(...), camera(...) ... turn keyword arguments into one, so
// parameters, presets and their checks are written once, in the scenario
// readers.
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "python/src/bindings.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"

namespace sensorcl::python {

namespace {

// The manager with the device set it opened itself (when not given one).
struct PyManager {
  std::shared_ptr<DeviceSet> devices;
  std::unique_ptr<SensorManager> manager;
};

DeviceSet open_devices(const std::string& kind, std::vector<int> indices, unsigned max_devices, int packet_width) {
  DeviceSelector selector;
  selector.kind = parse_device_kind(kind);
  selector.indices = std::move(indices);
  selector.max_devices = max_devices;
  selector.packet_width = packet_width;
  nb::gil_scoped_release release;
  return DeviceSet::open(selector);
}

nb::dict device_info(const DeviceInfo& d) {
  nb::dict info;
  info["platform"] = d.platform;
  info["name"] = d.name;
  info["version"] = d.version;
  info["kind"] = std::string(to_string(d.kind));
  info["compute_units"] = d.compute_units;
  info["global_memory"] = d.global_memory;
  return info;
}

void bind_devices(nb::module_& m) {
  m.def("enumerate_devices", [] {
    nb::list out;
    for (const DeviceInfo& d : DeviceSet::enumerate()) out.append(device_info(d));
    return out;
  }, "Every OpenCL device of every platform, as dicts.");
  nb::class_<DeviceSet>(m, "DeviceSet", "Opened OpenCL devices: one context and queue each.")
      .def_static("open", &open_devices, nb::kw_only(), nb::arg("kind") = "any",
                  nb::arg("indices") = std::vector<int>{}, nb::arg("max_devices") = 0u, nb::arg("packet_width") = 0,
                  "Opens the devices of kind (any, cpu, gpu, accelerator): all, the given indices among them, or "
                  "the first max_devices. sensorcl.Error when none matches.")
      .def("__len__", &DeviceSet::size)
      .def_prop_ro("names", [](DeviceSet& s) {
        std::vector<std::string> names;
        for (size_t i = 0; i < s.size(); ++i) names.push_back(s[i].label());
        return names;
      });
}

void bind_sensor(nb::module_& m) {
  nb::class_<Sensor>(m, "Sensor", "A sensor: its mount, timing, filters and output access point.")
      .def_prop_ro("name", &Sensor::name)
      .def_prop_ro("frame_id", &Sensor::frame_id)
      .def_prop_ro("id", &Sensor::id)
      .def_prop_ro("body", [](const Sensor& s) { return s.mount().body; })
      .def_prop_ro("mount_pose", [](const Sensor& s) { return s.mount().pose; }, "Sensor-to-body.")
      .def_prop_ro("rate_hz", [](const Sensor& s) { return s.timing().rate; })
      .def_prop_ro("lag_s", [](const Sensor& s) { return s.timing().lag; })
      .def_prop_ro("window_s", [](const Sensor& s) { return s.timing().window; })
      .def_prop_ro("offset_s", [](const Sensor& s) { return s.timing().offset; })
      .def_prop_ro("output", &Sensor::output_ptr, "The access point at the end of the filter chain.")
      .def("add_access_point", &Sensor::add_access_point, nb::arg("name"),
           "An access point at the current end of the filter chain (frames before later filters).")
      .def(
          "_add_filter_json",
          [](Sensor& s, const std::string& json) { s.add_filter(filter_from_json(json, s.name() + " filter")); },
          nb::arg("entry"));

  m.def(
      "_sensor_from_json",
      [](const std::string& json, BodyId body, const std::string& where) {
        ScenarioSensor s = sensor_from_json(json, body, where);
        return s.sensor;
      },
      nb::arg("entry"), nb::arg("body"), nb::arg("where"));
  m.def("preset_names", &preset_names, "The sensor presets' names.");
  m.def("preset_json", &preset_json, nb::arg("name"), "A preset's keys as JSON text.");
}

void bind_manager(nb::module_& m) {
  nb::class_<PyManager>(m, "SensorManager",
                        "Sensors on bodies, scheduled over the devices, rendered while the world steps on.")
      .def(
          "__init__",
          [](PyManager* self, const Scene& scene, const WorldView& world, DeviceSet* devices,
             uint64_t seed, const std::string& name) {
            std::shared_ptr<DeviceSet> own;
            DeviceSet* set = devices;
            if (!set) {
              nb::gil_scoped_release release;
              own = std::make_shared<DeviceSet>(DeviceSet::open());
              set = own.get();
            }
            ManagerOptions options{.seed = seed, .name = name};
            new (self) PyManager{own, std::make_unique<SensorManager>(scene, world, *set, options)};
          },
          nb::arg("scene"), nb::arg("world"), nb::arg("devices").none() = nb::none(), nb::kw_only(),
          nb::arg("seed") = 1, nb::arg("name") = "",
          // The manager reads the scene, the world and the devices until it is gone.
          nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>(), nb::keep_alive<1, 4>(),
          "devices None opens every OpenCL device.")
      .def(
          "add_sensor", [](PyManager& p, std::shared_ptr<Sensor> s) { return p.manager->add_sensor(std::move(s)); },
          nb::arg("sensor"), "Before the first update(); returns its id.")
      .def(
          "attach_instance",
          [](PyManager& p, InstanceId instance, BodyId body, const Pose& offset) {
            p.manager->attach_instance(instance, body, offset);
          },
          nb::arg("instance"), nb::arg("body"), nb::arg("offset") = Pose{},
          "The scene instance moves with the body (instance-to-body offset).")
      .def(
          "update", [](PyManager& p) { p.manager->update(); }, nb::call_guard<nb::gil_scoped_release>(),
          "After every world step: submits the frames whose windows closed and delivers those now available.")
      .def(
          "flush", [](PyManager& p) { p.manager->flush(); }, nb::call_guard<nb::gil_scoped_release>(),
          "Waits for every submitted frame and delivers those already due.")
      .def_prop_ro("time", [](const PyManager& p) { return p.manager->time(); })
      .def("plan", [](PyManager& p) { return p.manager->plan().describe(); }, "The device plan, as text.")
      .def("report", [](const PyManager& p) {
        nb::list out;
        for (const DeviceReport& r : p.manager->report()) {
          nb::dict d;
          d["device"] = r.device;
          d["frames_rendered"] = r.frames_rendered;
          d["scene_updates"] = r.scene_updates;
          out.append(d);
        }
        return out;
      });
}

}  // namespace

void bind_sensors(nb::module_& m) {
  bind_devices(m);
  bind_sensor(m);
  bind_manager(m);
}

}  // namespace sensorcl::python
