#pragma once
// SENSORCL_API marks what the library exports. It is built with hidden
// symbol visibility (-fvisibility=hidden), so only classes and functions of
// the public headers that carry this mark are visible to users of
// libsensorcl.so; everything else stays internal to the library.
#if defined(_WIN32)
#error "SensorCL is built for Linux (ELF visibility); Windows needs dllexport/dllimport here"
#elif defined(__GNUC__) || defined(__clang__)
#define SENSORCL_API __attribute__((visibility("default")))
#else
#define SENSORCL_API
#endif
