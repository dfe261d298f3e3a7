# The library: one set of position-independent objects with hidden symbol
# visibility (the public API is marked SENSORCL_API), linked into both
# libsensorcl.a (sensorcl_static) and libsensorcl.so (sensorcl_shared).
# `sensorcl` and `SensorCL::sensorcl` name the one BUILD_SHARED_LIBS picks.
#
# Headers are reached as <sensorcl/...> in the build tree exactly as in an
# installed tree: generated/include/sensorcl is a link to the source root
# (sensorcl/engine/frame.hpp is engine/frame.hpp), engine/include holds the
# umbrella headers, generated/include holds version.hpp.

# --- Kernel sources embedded as C++ strings at build time -------------------
file(GLOB SENSORCL_KERNEL_FILES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/kernels/*.cl ${PROJECT_SOURCE_DIR}/kernels/*.h)
set(SENSORCL_GENERATED ${PROJECT_BINARY_DIR}/generated)
set(SENSORCL_EMBEDDED ${SENSORCL_GENERATED}/embedded_kernels.cpp)
string(REPLACE ";" "|" SENSORCL_KERNEL_LIST "${SENSORCL_KERNEL_FILES}")
add_custom_command(
  OUTPUT ${SENSORCL_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SENSORCL_EMBEDDED} "-DFILES=${SENSORCL_KERNEL_LIST}"
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${SENSORCL_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernel sources" VERBATIM)

# --- The git commit built, for sweeps and benchmark reports ------------------
# A target, not a command with an OUTPUT: it runs at every build (the commit
# moves without any file CMake knows of changing) and rewrites the file only
# when the commit does (cmake/source_commit.cmake).
set(SENSORCL_COMMIT_SOURCE ${SENSORCL_GENERATED}/source_commit.cpp)
add_custom_target(sensorcl_source_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${SENSORCL_COMMIT_SOURCE}
          -P ${PROJECT_SOURCE_DIR}/cmake/source_commit.cmake
  BYPRODUCTS ${SENSORCL_COMMIT_SOURCE}
  COMMENT "Recording the source commit" VERBATIM)

# --- <sensorcl/...> in the build tree ----------------------------------------
file(MAKE_DIRECTORY ${SENSORCL_GENERATED}/include)
file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${SENSORCL_GENERATED}/include/sensorcl SYMBOLIC)
set(SENSORCL_VERSION_INCLUDE ${SENSORCL_GENERATED}/version)
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${SENSORCL_VERSION_INCLUDE}/sensorcl/version.hpp @ONLY)

# --- zstd: MCAP chunk compression (engine/base/mcap_writer.cpp) ------------------
# Found as a library file, as GeographicLib is: a private dependency whose
# absolute path the static package's link interface carries, so
# SensorCLConfig.cmake has nothing to find for it (sensorcl.pc lists libzstd).
find_path(SENSORCL_ZSTD_INCLUDE_DIR zstd.h REQUIRED)
find_library(SENSORCL_ZSTD_LIBRARY zstd REQUIRED)

# --- Assimp: model formats OpenMesh lacks (scene/asset_assimp.cpp) ------------------
# Private and found as a library file, like zstd.
find_path(SENSORCL_ASSIMP_INCLUDE_DIR assimp/Importer.hpp REQUIRED)
find_library(SENSORCL_ASSIMP_LIBRARY assimp REQUIRED)

# --- Objects ------------------------------------------------------------------
file(GLOB SENSORCL_SOURCES CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/engine/base/*.cpp ${PROJECT_SOURCE_DIR}/engine/*.cpp
     ${PROJECT_SOURCE_DIR}/scene/*.cpp ${PROJECT_SOURCE_DIR}/sensors/*.cpp
     ${PROJECT_SOURCE_DIR}/sensors/scenario/*.cpp)
add_library(sensorcl_objects OBJECT ${SENSORCL_SOURCES} ${SENSORCL_EMBEDDED} ${SENSORCL_COMMIT_SOURCE})
add_dependencies(sensorcl_objects sensorcl_source_commit)
set_target_properties(sensorcl_objects PROPERTIES
  POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_options(sensorcl_objects PRIVATE ${SENSORCL_WARNINGS})
target_include_directories(sensorcl_objects PRIVATE ${GeographicLib_INCLUDE_DIRS} ${SENSORCL_ZSTD_INCLUDE_DIR}
  ${SENSORCL_ASSIMP_INCLUDE_DIR})
# nlohmann-json is header-only and used by the scenario readers alone: the
# objects see it, the exported libraries do not depend on it.
target_link_libraries(sensorcl_objects PRIVATE nlohmann_json::nlohmann_json)
# Where import_asset looks for the importer process after $SENSORCL_IMPORTER and the
# library's own folder (scene/asset_importer.cpp).
include(GNUInstallDirs)
set_source_files_properties(${PROJECT_SOURCE_DIR}/scene/asset_importer.cpp PROPERTIES COMPILE_DEFINITIONS
  "SENSORCL_IMPORTER_BUILD_PATH=\"${PROJECT_BINARY_DIR}/bin/sensorcl-import\";SENSORCL_IMPORTER_INSTALL_PATH=\"${CMAKE_INSTALL_FULL_LIBEXECDIR}/sensorcl-import\"")

# Usage requirements shared by the objects and both libraries. OpenCL and
# Eigen are public (they appear in <sensorcl/opencl.hpp> and in poses); the
# rest is private: the shared library hides it, the static one lists it as
# link-only.
function(sensorcl_usage target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${SENSORCL_GENERATED}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/engine/include>
    $<BUILD_INTERFACE:${SENSORCL_VERSION_INCLUDE}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC OpenCL::OpenCL Eigen3::Eigen Threads::Threads
    PRIVATE OpenMeshCore OpenEXR::OpenEXR PNG::PNG JPEG::JPEG ${GeographicLib_LIBRARIES} ${SENSORCL_ZSTD_LIBRARY}
    ${SENSORCL_ASSIMP_LIBRARY})
endfunction()
include(GNUInstallDirs)
sensorcl_usage(sensorcl_objects)

add_library(sensorcl_static STATIC $<TARGET_OBJECTS:sensorcl_objects>)
add_library(sensorcl_shared SHARED $<TARGET_OBJECTS:sensorcl_objects>)
foreach(kind static shared)
  sensorcl_usage(sensorcl_${kind})
  set_target_properties(sensorcl_${kind} PROPERTIES OUTPUT_NAME sensorcl EXPORT_NAME sensorcl_${kind}
    ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
  add_library(SensorCL::sensorcl_${kind} ALIAS sensorcl_${kind})
endforeach()
set_target_properties(sensorcl_shared PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
if(BUILD_SHARED_LIBS)
  set(SENSORCL_DEFAULT_KIND shared)
else()
  set(SENSORCL_DEFAULT_KIND static)
endif()
add_library(sensorcl ALIAS sensorcl_${SENSORCL_DEFAULT_KIND})
add_library(SensorCL::sensorcl ALIAS sensorcl_${SENSORCL_DEFAULT_KIND})
