cmake_minimum_required(VERSION 3.20)
project(SensorCL VERSION 0.1 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SENSORCL_WERROR "Treat warnings as errors" OFF)
set(SENSORCL_WARNINGS -Wall -Wextra)
if(SENSORCL_WERROR)
  list(APPEND SENSORCL_WARNINGS -Werror)
endif()

# libFuzzer harnesses (tests/fuzz, scripts/fuzz.sh): everything is built with
# coverage instrumentation, ASan and UBSan; only the harnesses link libFuzzer.
option(SENSORCL_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang only)" OFF)
if(SENSORCL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SENSORCL_FUZZ=ON needs clang: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# OpenCL 1.2 entry points are enough; the C++ bindings target it too so that
# any ICD (PoCL, NVIDIA, AMD, Intel) works.
add_compile_definitions(CL_TARGET_OPENCL_VERSION=120 CL_HPP_TARGET_OPENCL_VERSION=120
                        CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS)

find_package(OpenCL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(Threads REQUIRED)
find_package(doctest REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(embree 3 QUIET)

# --- Kernel sources embedded as C++ strings at build time -------------------
file(GLOB SENSORCL_KERNEL_FILES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/kernels/*.cl ${CMAKE_SOURCE_DIR}/kernels/*.h)
set(SENSORCL_EMBEDDED ${CMAKE_BINARY_DIR}/generated/embedded_kernels.cpp)
string(REPLACE ";" "|" SENSORCL_KERNEL_LIST "${SENSORCL_KERNEL_FILES}")
add_custom_command(
  OUTPUT ${SENSORCL_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SENSORCL_EMBEDDED} "-DFILES=${SENSORCL_KERNEL_LIST}"
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${SENSORCL_KERNEL_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernel sources" VERBATIM)

# --- The library -------------------------------------------------------------
file(GLOB SENSORCL_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/engine/*.cpp ${CMAKE_SOURCE_DIR}/scene/*.cpp
     ${CMAKE_SOURCE_DIR}/sensors/*.cpp)
add_library(sensorcl STATIC ${SENSORCL_SOURCES} ${SENSORCL_EMBEDDED})
target_include_directories(sensorcl PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/engine/include)
target_compile_options(sensorcl PRIVATE ${SENSORCL_WARNINGS})
target_link_libraries(sensorcl PUBLIC OpenCL::OpenCL Eigen3::Eigen Threads::Threads
                      PRIVATE OpenMeshCore OpenEXR::OpenEXR PNG::PNG ${GeographicLib_LIBRARIES})
target_include_directories(sensorcl PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(sensorcl PRIVATE JPEG::JPEG)

function(sensorcl_executable name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${SENSORCL_WARNINGS})
  target_link_libraries(${name} PRIVATE sensorcl)
endfunction()

# --- Samples and tools ---------------------------------------------------------
file(GLOB SENSORCL_SAMPLES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/samples/*.cpp)
foreach(src ${SENSORCL_SAMPLES})
  get_filename_component(name ${src} NAME_WE)
  sensorcl_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE PNG::PNG)
  target_compile_definitions(${name} PRIVATE SENSORCL_HAVE_PNG=1)
endforeach()

# --- Benchmark runner ----------------------------------------------------------
file(GLOB SENSORCL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
if(SENSORCL_BENCH_SOURCES)
  sensorcl_executable(sensorcl-bench ${SENSORCL_BENCH_SOURCES})
  if(embree_FOUND)
    target_link_libraries(sensorcl-bench PRIVATE embree)
    target_compile_definitions(sensorcl-bench PRIVATE SENSORCL_HAVE_EMBREE=1)
  endif()
endif()

# --- Tests ---------------------------------------------------------------------
enable_testing()
file(GLOB SENSORCL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
sensorcl_executable(sensorcl-tests ${SENSORCL_TEST_SOURCES})
target_link_libraries(sensorcl-tests PRIVATE doctest::doctest PNG::PNG JPEG::JPEG)
target_compile_definitions(sensorcl-tests PRIVATE
  SENSORCL_BIN_DIR="${CMAKE_BINARY_DIR}/bin" SENSORCL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
include(${CMAKE_SOURCE_DIR}/cmake/tests.cmake)

if(SENSORCL_FUZZ)
  include(${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz.cmake)
endif()
