#pragma once
// The Python module's parts (one file each: frames, scene, world, sensors,
// scenario) and what they share: poses, Python callables held by C++, and
// frames as Python objects.
#include <array>
#include <memory>

#include <nanobind/nanobind.h>
#include <nanobind/stl/array.h>

#include "sensorcl/engine/base/pose.hpp"
#include "sensorcl/engine/frame.hpp"

namespace sensorcl::python {

namespace nb = nanobind;

void bind_frames(nb::module_& m);
void bind_scene(nb::module_& m);
void bind_world(nb::module_& m);
void bind_sensors(nb::module_& m);
void bind_scenario(nb::module_& m);

// A delivered frame as Python sees it. Arrays of its channels point into the
// frame, which they keep alive (engine/access_point.hpp: frames are shared).
struct PyFrame {
  std::shared_ptr<const Frame> frame;
};

// A Python callable that C++ may copy and destroy on any thread: copies share
// one reference, and the last one drops it with the GIL held.
class PyCallable {
public:
  explicit PyCallable(nb::callable fn);
  // Calls it with the GIL held, its result dropped there too (a decref
  // without the GIL would crash); a Python exception propagates as
  // nb::python_error.
  template <class... Args>
  void operator()(Args&&... args) const {
    nb::gil_scoped_acquire gil;
    (*fn_)(std::forward<Args>(args)...);
  }
  // The same, its result cast to R under the GIL.
  template <class R, class... Args>
  R call_as(Args&&... args) const {
    nb::gil_scoped_acquire gil;
    return nb::cast<R>((*fn_)(std::forward<Args>(args)...));
  }

private:
  std::shared_ptr<nb::callable> fn_;
};

// Pose <-> 4x4 homogeneous matrix (float64, row-major).
nb::object pose_matrix(const Pose& pose);

// Vector arguments: any sequence of numbers (a tuple, a list, an array), as
// NumPy users pass them; Eigen's caster takes arrays only.
using Vec3 = std::array<double, 3>;
inline Eigen::Vector3d vec(const Vec3& v) { return {v[0], v[1], v[2]}; }
inline Eigen::Vector3f vecf(const Vec3& v) { return vec(v).cast<float>(); }

}  // namespace sensorcl::python
