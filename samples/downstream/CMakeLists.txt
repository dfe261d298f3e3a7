# A program that uses an installed SensorCL, as a user's project would:
#
#   cmake -S samples/downstream -B build-app -DCMAKE_PREFIX_PATH=<SensorCL's prefix>
#   cmake --build build-app && build-app/app --out out/app
#
# -DSENSORCL_SHARED=ON links libsensorcl.so, OFF libsensorcl.a; unset, the
# library SensorCL was built to prefer. Nothing else is needed: include
# paths, the C++ standard and dependencies come with SensorCL::sensorcl.
cmake_minimum_required(VERSION 3.20)
project(sensorcl_downstream LANGUAGES CXX)

find_package(SensorCL 0.2 REQUIRED)
add_executable(app main.cpp)
target_link_libraries(app PRIVATE SensorCL::sensorcl)
