// Scenario files for Python: load_scenario reads one as `sensorcl run`
// does, and a run steps it with the same code (ScenarioRun), so its files
// are the command line's, byte for byte. The package's Simulation.run is a
// generator over _Run: step (GIL released), then hand out the frames that
// step delivered, in delivery order.
#include <deque>

#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "python/src/bindings.hpp"
#include "sensorcl/sensors/scenario/scenario_run.hpp"

namespace sensorcl::python {

namespace {

struct PyScenario {
  std::unique_ptr<Scenario> scenario;
  bool used = false;  // a scenario runs once: its world has advanced
};

// A run and the frames delivered since they were last taken.
struct PyRun {
  std::deque<std::shared_ptr<const Frame>> delivered;
  std::unique_ptr<ScenarioRun> run;
};

nb::dict summary_dict(const ScenarioRunSummary& s) {
  nb::dict d;
  d["out"] = s.out.string();
  d["seed"] = s.seed;
  d["simulated_s"] = s.simulated_s;
  d["wall_s"] = s.wall_s;
  d["real_time_factor"] = s.real_time_factor;
  d["duration_s"] = s.duration_s;
  d["stopped"] = s.stopped;
  nb::dict frames;
  for (const SensorRunSummary& r : s.sensors) frames[r.name.c_str()] = r.frames;
  d["frames"] = frames;
  d["plan"] = s.plan;
  d["text"] = s.describe();
  return d;
}

PyRun* start_run(PyScenario& s, std::optional<double> seconds, std::optional<uint64_t> seed,
                 std::optional<unsigned> devices, std::optional<std::filesystem::path> out, std::optional<bool> files,
                 std::optional<bool> mcap) {
  if (s.used) throw Error("a scenario runs once (its world has advanced): load it again", s.scenario->file.string());
  s.used = true;
  auto run = std::make_unique<PyRun>();
  ScenarioRunOptions options;
  options.seconds = seconds;
  options.seed = seed;
  options.devices = devices;
  options.out = out;
  options.files = files;
  options.mcap = mcap;
  PyRun* r = run.get();
  options.on_shared_frame = [r](const std::shared_ptr<const Frame>& f) { r->delivered.push_back(f); };
  nb::gil_scoped_release release;
  run->run = std::make_unique<ScenarioRun>(*s.scenario, options);
  return run.release();
}

ScenarioRun& live(const PyRun& r) {
  if (!r.run) throw Error("the run is closed", "sensorcl run");
  return *r.run;
}

nb::list take(PyRun& r) {
  nb::list frames;
  for (auto& f : r.delivered) frames.append(PyFrame{std::move(f)});
  r.delivered.clear();
  return frames;
}

}  // namespace

void bind_scenario(nb::module_& m) {
  nb::class_<PyScenario>(m, "_Scenario")
      .def_prop_ro("file", [](const PyScenario& s) { return s.scenario->file; })
      .def_prop_ro("sensors", [](const PyScenario& s) {
        std::vector<std::shared_ptr<Sensor>> out;
        for (const ScenarioSensor& x : s.scenario->sensors) out.push_back(x.sensor);
        return out;
      })
      .def_prop_ro("sensor_types", [](const PyScenario& s) {
        std::vector<std::string> out;
        for (const ScenarioSensor& x : s.scenario->sensors) out.push_back(x.type);
        return out;
      })
      .def_prop_ro("bodies", [](const PyScenario& s) {
        std::vector<std::string> out;
        for (const ScenarioBody& b : s.scenario->bodies) out.push_back(b.name);
        return out;
      })
      .def("body_state", [](const PyScenario& s, const std::string& name) {
        return s.scenario->world.state(s.scenario->body(name).id);
      }, nb::arg("body"), "A body's state now.")
      .def_prop_ro("duration_s", [](const PyScenario& s) { return s.scenario->run.duration_s; })
      .def_prop_ro("step_s", [](const PyScenario& s) { return s.scenario->run.step_s; })
      .def("_start", &start_run, nb::arg("seconds").none(), nb::arg("seed").none(), nb::arg("devices").none(),
           nb::arg("out").none(), nb::arg("files").none(), nb::arg("mcap").none(), nb::keep_alive<0, 1>(),
           nb::rv_policy::take_ownership);

  nb::class_<PyRun>(m, "_Run")
      .def_prop_ro("done", [](const PyRun& r) { return live(r).done(); })
      .def_prop_ro("time", [](const PyRun& r) { return live(r).time(); })
      .def("step", [](PyRun& r) {
        nb::gil_scoped_release release;
        live(r).step();
      })
      .def("take", &take, "The frames delivered since the last take, in delivery order.")
      .def("close", [](PyRun& r) {
        nb::gil_scoped_release release;
        r.run.reset();
      }, "Closes the outputs with what was written (the error path); the run is over.")
      .def("finish", [](PyRun& r) {
        ScenarioRunSummary s;
        {
          nb::gil_scoped_release release;
          s = live(r).finish();
        }
        return summary_dict(s);
      });

  m.def(
      "_load_scenario",
      [](const std::filesystem::path& file, const std::filesystem::path& rig) {
        nb::gil_scoped_release release;
        return new PyScenario{load_scenario(file, rig)};
      },
      nb::arg("file"), nb::arg("rig") = std::filesystem::path{}, nb::rv_policy::take_ownership);
}

}  // namespace sensorcl::python
