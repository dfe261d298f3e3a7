/* Common prelude of every header shared by host C++ and OpenCL C.
 * On the host the OpenCL scalar names map to fixed-width C++ types, so a
 * struct spelled once here has one layout on both sides (the host
 * static_asserts it, tests/test_layout.cpp checks it against each device). */
#ifndef SENSORCL_KERNELS_SHARED_H
#define SENSORCL_KERNELS_SHARED_H

#ifdef __OPENCL_C_VERSION__
#define SCL_NAMESPACE_BEGIN
#define SCL_NAMESPACE_END
#else
#include <cstddef>
#include <cstdint>
#define SCL_NAMESPACE_BEGIN namespace sensorcl {
#define SCL_NAMESPACE_END }
SCL_NAMESPACE_BEGIN
using uint = std::uint32_t;
SCL_NAMESPACE_END
#endif

#endif
