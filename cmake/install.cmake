# cmake --install: include/sensorcl/... (the public headers, under the
# sensorcl/ prefix as in the build tree), lib/libsensorcl.{a,so},
# lib/cmake/SensorCL (SensorCLConfig.cmake, its version file, the targets
# SensorCL::sensorcl_static, SensorCL::sensorcl_shared and SensorCL::sensorcl)
# and lib/pkgconfig/sensorcl.pc.
include(CMakePackageConfigHelpers)

# Headers the public ones never include: the engine's insides and the tools'
# helpers. Everything else under engine/, scene/, sensors/ and kernels/ is
# installed (tests/test_install_layout.cpp checks that no installed header
# includes one of these).
set(SENSORCL_INTERNAL_HEADERS
  engine/device_worker.hpp engine/remote_render.hpp engine/channel_transfer.hpp engine/kernel_sources.hpp scene/pose_window.hpp
  engine/base/text_encoding.hpp engine/base/cli.hpp engine/base/plot.hpp scene/bvh.hpp scene/mesh_io_detail.hpp scene/asset_detail.hpp scene/asset_wire.hpp
  sensors/scenario/json_reader.hpp sensors/scenario/scenario_readers.hpp)
foreach(dir engine engine/base scene sensors sensors/scenario kernels)
  file(GLOB headers RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/${dir}/*.hpp ${PROJECT_SOURCE_DIR}/${dir}/*.h)
  list(REMOVE_ITEM headers ${SENSORCL_INTERNAL_HEADERS})
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sensorcl/${dir} COMPONENT devel)
endforeach()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/engine/include/sensorcl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT devel)
install(FILES ${SENSORCL_VERSION_INCLUDE}/sensorcl/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sensorcl COMPONENT devel)

set(SENSORCL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/SensorCL)
foreach(kind static shared)
  install(TARGETS sensorcl_${kind} EXPORT SensorCL_${kind}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime)
  install(EXPORT SensorCL_${kind} NAMESPACE SensorCL:: FILE SensorCL_${kind}.cmake
          DESTINATION ${SENSORCL_CMAKE_DIR} COMPONENT devel)
endforeach()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/SensorCLConfig.cmake.in
  ${PROJECT_BINARY_DIR}/SensorCLConfig.cmake INSTALL_DESTINATION ${SENSORCL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/SensorCLConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/SensorCLConfig.cmake ${PROJECT_BINARY_DIR}/SensorCLConfigVersion.cmake
        DESTINATION ${SENSORCL_CMAKE_DIR} COMPONENT devel)

configure_file(${PROJECT_SOURCE_DIR}/cmake/sensorcl.pc.in ${PROJECT_BINARY_DIR}/sensorcl.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/sensorcl.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT devel)
