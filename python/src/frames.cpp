// Frames and access points for Python.
//
// frame[name] is a read-only NumPy array over the channel's own memory, no
// copy: the array's base is a capsule that holds the frame, so it stays valid
// after the access point, the sensor and the manager are gone. Shapes:
//   an image (height > 1)          (height, width, components)
//   a list (height 1)              (width, components), or (width,) for one component
//                                  (an empty list too: width 0)
//   one value or vector (1 x 1)    (components,)
// and "points" of a lidar is a structured array over the same bytes, fields
// x, y, z, intensity, ring, time, return, valid (float32, sensors/lidar.hpp).
// .copy() gives a writable array of one's own.
#include <nanobind/eigen/dense.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "python/src/bindings.hpp"
#include "sensorcl/engine/access_point.hpp"

namespace sensorcl::python {

namespace {

nb::dlpack::dtype dtype_of(ElementType type) {
  switch (type) {
    case ElementType::UInt8: return nb::dtype<uint8_t>();
    case ElementType::UInt16: return nb::dtype<uint16_t>();
    case ElementType::UInt32: return nb::dtype<uint32_t>();
    case ElementType::Float32: return nb::dtype<float>();
    case ElementType::Float64: return nb::dtype<double>();
  }
  throw Error("unknown element type", "sensorcl python");
}

// The lidar's 8 floats per point as named fields (one dtype, made once).
nb::object points_dtype() {
  static nb::object* dtype = [] {
    nb::dict spec;
    nb::list names, formats;
    for (const char* n : {"x", "y", "z", "intensity", "ring", "time", "return", "valid"}) {
      names.append(n);
      formats.append("<f4");
    }
    spec["names"] = names;
    spec["formats"] = formats;
    // Leaked on purpose: a static nb::object would be released after the interpreter.
    return new nb::object(nb::module_::import_("numpy").attr("dtype")(spec));
  }();
  return *dtype;
}

nb::object channel_array(const std::shared_ptr<const Frame>& frame, const Channel& c) {
  auto* keep = new std::shared_ptr<const Frame>(frame);
  nb::capsule owner(keep, [](void* p) noexcept { delete static_cast<std::shared_ptr<const Frame>*>(p); });
  size_t shape[3];
  size_t ndim = 0;
  if (c.height > 1) {
    shape[ndim++] = c.height;
    shape[ndim++] = c.width;
    shape[ndim++] = c.components;
  } else if (c.width != 1 || c.name == "points") {
    shape[ndim++] = c.width;
    if (c.components > 1) shape[ndim++] = c.components;
  } else {
    shape[ndim++] = c.components;
  }
  nb::ndarray<nb::numpy, nb::ro> array(c.data(), ndim, shape, owner, nullptr, dtype_of(c.type()));
  nb::object out = nb::cast(array);
  if (c.name == "points" && c.components == 8 && c.type() == ElementType::Float32)
    out = out.attr("view")(points_dtype()).attr("reshape")(-1);
  return out;
}

const Channel& channel_of(const PyFrame& f, const std::string& name) {
  if (const Channel* c = f.frame->find(name)) return *c;
  std::string names;
  for (const Channel& c : f.frame->channels) names += (names.empty() ? "" : ", ") + c.name;
  throw nb::key_error(("no channel \"" + name + "\" in this frame of '" + f.frame->sensor_name + "' (it has: " +
                       names + ")")
                          .c_str());
}

std::optional<PyFrame> wrap(AccessPoint::FramePtr f) {
  if (!f) return std::nullopt;
  return PyFrame{std::move(f)};
}

}  // namespace

nb::object pose_matrix(const Pose& pose) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = pose.orientation.normalized().toRotationMatrix();
  m.topRightCorner<3, 1>() = pose.position;
  return nb::cast(m);
}

void bind_frames(nb::module_& m) {
  nb::class_<PyFrame>(m, "Frame",
                      "A sensor frame: its stamps, its poses and its channels by name (frame[\"points\"]).")
      .def_prop_ro("sensor", [](const PyFrame& f) { return f.frame->sensor_name; }, "The sensor's name.")
      .def_prop_ro("sensor_id", [](const PyFrame& f) { return f.frame->sensor; })
      .def_prop_ro("frame_id", [](const PyFrame& f) { return f.frame->frame_id; }, "TF frame id.")
      .def_prop_ro("sequence", [](const PyFrame& f) { return f.frame->sequence; }, "Frame index k.")
      .def_prop_ro("start", [](const PyFrame& f) { return f.frame->start; }, "Collection window start, s.")
      .def_prop_ro("end", [](const PyFrame& f) { return f.frame->end; }, "Collection window end, s.")
      .def_prop_ro("available", [](const PyFrame& f) { return f.frame->available; },
                   "When the user may see it (end + lag), s.")
      .def_prop_ro("pose_start", [](const PyFrame& f) { return pose_matrix(f.frame->pose_start); },
                   "Sensor-to-world at start, 4x4.")
      .def_prop_ro("pose_end", [](const PyFrame& f) { return pose_matrix(f.frame->pose_end); },
                   "Sensor-to-world at end, 4x4.")
      .def("pose_at", [](const PyFrame& f, double s) { return pose_matrix(f.frame->pose_at(s)); }, nb::arg("f"),
           "Sensor-to-world at fraction f of the window, 4x4.")
      .def("keys", [](const PyFrame& f) {
        std::vector<std::string> names;
        for (const Channel& c : f.frame->channels) names.push_back(c.name);
        return names;
      }, "The channel names.")
      .def("unit", [](const PyFrame& f, const std::string& name) { return channel_of(f, name).unit; },
           nb::arg("channel"), "A channel's unit (\"m\", \"1\", or one per component, comma-separated).")
      .def("__contains__", [](const PyFrame& f, const std::string& name) { return f.frame->find(name) != nullptr; })
      .def("__getitem__",
           [](const PyFrame& f, const std::string& name) { return channel_array(f.frame, channel_of(f, name)); },
           nb::arg("channel"), "The channel as a read-only array over the frame's memory.")
      .def("__len__", [](const PyFrame& f) { return f.frame->channels.size(); })
      .def("__repr__", [](const PyFrame& f) {
        return "<sensorcl.Frame " + f.frame->sensor_name + " #" + std::to_string(f.frame->sequence) + " at " +
               std::to_string(f.frame->start) + " s>";
      });

  nb::class_<AccessPoint>(m, "AccessPoint",
                          "Where a sensor's frames arrive: pop() them in order, read newest, or set a callback.")
      .def_prop_ro("name", &AccessPoint::name)
      .def("pop", [](AccessPoint& a) { return wrap(a.pop_shared()); },
           "The oldest frame not yet popped, or None.")
      .def_prop_ro("newest", [](const AccessPoint& a) { return wrap(a.newest_shared()); },
                   "The newest frame delivered, or None.")
      .def_prop_ro("pending", &AccessPoint::pending, "Frames kept and not yet popped.")
      .def_prop_ro("delivered", &AccessPoint::delivered, "Frames delivered so far.")
      .def("set_history", &AccessPoint::set_history, nb::arg("frames"),
           "Keep only the newest N frames (0: every frame until popped).")
      .def("set_retain", &AccessPoint::set_retain, nb::arg("retain"),
           "False: frames go to the callback only.")
      .def(
          "on_frame",
          [](AccessPoint& a, std::optional<nb::callable> fn) {
            if (!fn) return a.on_shared_frame({});
            PyCallable call(std::move(*fn));
            a.on_shared_frame([call](const AccessPoint::FramePtr& f) { call(PyFrame{f}); });
          },
          nb::arg("callback").none(),
          "Calls callback(frame) for every frame, in order, on the thread that calls update() (with the GIL). "
          "An exception it raises stops that update() and comes out of it. None removes it.");
}

}  // namespace sensorcl::python
