// sensorcl._sensorcl: the C++ API for Python (python/sensorcl/__init__.py is
// the package users import; it adds the sensor constructors and the scenario
// generator on top).
//
// Threads and the GIL: everything that renders or waits for devices
// (SensorManager.update and flush, a scenario's step, opening devices)
// releases the GIL; Python callbacks take it back for their call only.
// Errors: sensorcl::Error becomes sensorcl.Error (a RuntimeError) with the
// C++ message, and its parts as .reason and .where.
#include <Python.h>

#include <nanobind/stl/string.h>

#include "python/src/bindings.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/version.hpp"

namespace sensorcl::python {

PyCallable::PyCallable(nb::callable fn)
    : fn_(new nb::callable(std::move(fn)), [](nb::callable* p) {
        if (!Py_IsInitialized()) return;  // interpreter gone: leak rather than crash at exit
        nb::gil_scoped_acquire gil;
        delete p;
      }) {}

namespace {

PyObject* g_error_type = nullptr;

void translate_error(const std::exception_ptr& p, void*) {
  try {
    std::rethrow_exception(p);
  } catch (const Error& e) {
    nb::object error = nb::borrow(g_error_type)(nb::str(e.what()));
    error.attr("reason") = nb::str(e.reason().c_str());
    error.attr("where") = nb::str(e.where().c_str());
    PyErr_SetObject(g_error_type, error.ptr());
  }
}

}  // namespace

}  // namespace sensorcl::python

NB_MODULE(_sensorcl, m) {
  using namespace sensorcl::python;
  m.doc() = "SensorCL: ray-traced sensor simulation on OpenCL devices (C++ core)";
  // A callback held by an access point that refers back to its sensor (a
  // module-level lambda, say) is a cycle through C++ that Python's collector
  // cannot see: it lives until exit, where nanobind would report it as a leak.
  nb::set_leak_warnings(false);
  g_error_type = PyErr_NewExceptionWithDoc("sensorcl.Error", "An error of SensorCL: what went wrong and where.",
                                           PyExc_RuntimeError, nullptr);
  m.attr("Error") = nb::borrow(g_error_type);
  nb::register_exception_translator(translate_error);
  m.def("version", [] { return std::string(sensorcl::version()); }, "SensorCL's version, \"major.minor.patch\".");
  bind_frames(m);
  bind_scene(m);
  bind_world(m);
  bind_sensors(m);
  bind_scenario(m);
}
