#pragma once
// The one place that includes the Khronos C++ bindings, with the version
// macros the whole project uses (set by CMake as well, repeated for tools
// that compile a header alone).
#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#ifndef CL_HPP_TARGET_OPENCL_VERSION
#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#endif
#ifndef CL_HPP_ENABLE_EXCEPTIONS
#define CL_HPP_ENABLE_EXCEPTIONS
#endif
#include <CL/opencl.hpp>

#include <string>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

// The OpenCL error code's name ("CL_INVALID_BUFFER_SIZE" for -61), or
// "unknown OpenCL error N". The one translation of codes in the project.
SENSORCL_API std::string opencl_error_name(cl_int code);
// "clCreateBuffer failed: CL_INVALID_BUFFER_SIZE (-61)".
SENSORCL_API std::string describe(const cl::Error& e);
// Sets a kernel's arguments first, first + 1, ... to `args` in order:
// buffers, or plain values and structs (copied by value, sizeof each), so a
// launch lists its arguments once instead of numbering a setArg per argument.
template <class... Args>
void set_kernel_args(cl::Kernel& kernel, cl_uint first, const Args&... args) {
  cl_uint index = first;
  (kernel.setArg(index++, args), ...);
}

// A sensorcl::Error "<what>: <describe(e)>" at `where`, for rethrowing.
SENSORCL_API Error opencl_error(const std::string& what, const cl::Error& e, const std::string& where);

}  // namespace sensorcl
