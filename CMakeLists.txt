cmake_minimum_required(VERSION 3.20)
project(SensorCL VERSION 0.2.0 LANGUAGES C CXX
        DESCRIPTION "Sensor simulation for autonomous vehicles on any OpenCL device")

# Built on its own, SensorCL builds its tests, benchmarks and samples; under
# add_subdirectory() only the library (each option can be set either way).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(SENSORCL_TOP_LEVEL ON)
else()
  set(SENSORCL_TOP_LEVEL OFF)
endif()
option(SENSORCL_BUILD_TESTS "Build the test suite (needs doctest)" ${SENSORCL_TOP_LEVEL})
option(SENSORCL_BUILD_BENCH "Build the benchmark runner (Embree optional)" ${SENSORCL_TOP_LEVEL})
option(SENSORCL_BUILD_SAMPLES "Build the samples and tools" ${SENSORCL_TOP_LEVEL})
option(SENSORCL_WERROR "Treat warnings as errors" OFF)
# The Python module (cmake/python.cmake; needs nanobind): on when
# scikit-build-core builds the package (`pip install .`, pyproject.toml).
if(DEFINED SKBUILD)
  set(SENSORCL_PYTHON_DEFAULT ON)
else()
  set(SENSORCL_PYTHON_DEFAULT OFF)
endif()
option(SENSORCL_BUILD_PYTHON "Build the Python module sensorcl._sensorcl" ${SENSORCL_PYTHON_DEFAULT})
# Both libsensorcl.a and libsensorcl.so are built from one set of objects;
# this picks which one the target `sensorcl` (SensorCL::sensorcl) is.
option(BUILD_SHARED_LIBS "SensorCL::sensorcl is the shared library" OFF)

# SensorCL's own targets: standard C++20 (the library also states
# cxx_std_20 as a usage requirement for its users).
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

if(SENSORCL_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if(SENSORCL_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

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

find_package(OpenCL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(Threads REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

include(${PROJECT_SOURCE_DIR}/cmake/library.cmake)

# The executables parse their command lines with CLI11 (header-only, through
# engine/base/cli.hpp); the library does not use it.
find_package(CLI11 2.1 CONFIG REQUIRED)

function(sensorcl_executable name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${SENSORCL_WARNINGS})
  # Tools, tests and benchmarks see the engine's internals: the static
  # library (every symbol) and the source root for their own headers.
  target_link_libraries(${name} PRIVATE sensorcl_static CLI11::CLI11)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

if(SENSORCL_BUILD_SAMPLES)
  file(GLOB SENSORCL_SAMPLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/samples/*.cpp)
  foreach(src ${SENSORCL_SAMPLES})
    get_filename_component(name ${src} NAME_WE)
    sensorcl_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE PNG::PNG nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE SENSORCL_HAVE_PNG=1)
  endforeach()
endif()

# The command line (sensors/scenario/cli/main.cpp): sensorcl run | validate | presets.
# (target sensorcl-cli: `sensorcl` names the library; the program is bin/sensorcl).
sensorcl_executable(sensorcl-cli ${PROJECT_SOURCE_DIR}/sensors/scenario/cli/main.cpp)
set_target_properties(sensorcl-cli PROPERTIES OUTPUT_NAME sensorcl)
# Its MPI mode (sensors/scenario/cli/mpi_ranks.hpp): `mpirun -np N sensorcl run ...`.
# AUTO: with MPI where Open MPI's headers are installed (libopenmpi-dev).
set(SENSORCL_MPI AUTO CACHE STRING "MPI mode of sensorcl run: ON, OFF or AUTO")
set_property(CACHE SENSORCL_MPI PROPERTY STRINGS ON OFF AUTO)
if(NOT SENSORCL_MPI STREQUAL "OFF")
  if(SENSORCL_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
  else()
    find_package(MPI QUIET COMPONENTS CXX)
  endif()
endif()
if(MPI_CXX_FOUND)
  target_sources(sensorcl-cli PRIVATE ${PROJECT_SOURCE_DIR}/sensors/scenario/cli/mpi_ranks.cpp)
  target_link_libraries(sensorcl-cli PRIVATE MPI::MPI_CXX)
  # The C API only: the deprecated C++ bindings are not used.
  target_compile_definitions(sensorcl-cli PRIVATE SENSORCL_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()
message(STATUS "SensorCL: MPI mode of sensorcl run: ${MPI_CXX_FOUND}")

# The model importer (scene/importer/main.cpp): import_asset runs it as a child process for
# the formats read through Assimp. Part of the library's runtime, so installed with it.
sensorcl_executable(sensorcl-import ${PROJECT_SOURCE_DIR}/scene/importer/main.cpp)
target_include_directories(sensorcl-import PRIVATE ${SENSORCL_ASSIMP_INCLUDE_DIR})
install(TARGETS sensorcl-import RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR} COMPONENT runtime)

if(SENSORCL_BUILD_BENCH)
  find_package(embree 3 QUIET)
  file(GLOB SENSORCL_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  sensorcl_executable(sensorcl-bench ${SENSORCL_BENCH_SOURCES})
  if(embree_FOUND)
    target_link_libraries(sensorcl-bench PRIVATE embree)
    target_compile_definitions(sensorcl-bench PRIVATE SENSORCL_HAVE_EMBREE=1)
  endif()
endif()

if(SENSORCL_BUILD_TESTS)
  find_package(doctest REQUIRED)
  enable_testing()
  file(GLOB SENSORCL_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*.cpp)
  sensorcl_executable(sensorcl-tests ${SENSORCL_TEST_SOURCES})
  target_link_libraries(sensorcl-tests PRIVATE doctest::doctest PNG::PNG JPEG::JPEG nlohmann_json::nlohmann_json)
  target_compile_definitions(sensorcl-tests PRIVATE
    SENSORCL_BIN_DIR="${PROJECT_BINARY_DIR}/bin" SENSORCL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  include(${PROJECT_SOURCE_DIR}/cmake/tests.cmake)
  if(SENSORCL_FUZZ)
    include(${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz.cmake)
  endif()
endif()

include(${PROJECT_SOURCE_DIR}/cmake/install.cmake)
if(SENSORCL_BUILD_PYTHON)
  include(${PROJECT_SOURCE_DIR}/cmake/python.cmake)
endif()
