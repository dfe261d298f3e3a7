#pragma once
// The one place that includes the Khronos C++ bindings, with the version
// macros the whole project uses (set by CMake as well, repeated for tools
// that compile a header alone).
#ifndef CL_HPP_TARGET_OPENCL_VERSION
#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#endif
#ifndef CL_HPP_ENABLE_EXCEPTIONS
#define CL_HPP_ENABLE_EXCEPTIONS
#endif
#include <CL/opencl.hpp>

#include <string>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

// The OpenCL error code's name ("CL_INVALID_BUFFER_SIZE" for -61), or
// "unknown OpenCL error N". The one translation of codes in the project.
std::string opencl_error_name(cl_int code);
// "clCreateBuffer failed: CL_INVALID_BUFFER_SIZE (-61)".
std::string describe(const cl::Error& e);
// A sensorcl::Error "<what>: <describe(e)>" at `where`, for rethrowing.
Error opencl_error(const std::string& what, const cl::Error& e, const std::string& where);

}  // namespace sensorcl
