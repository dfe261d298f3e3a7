# One ctest entry per test file (doctest's --source-file filter), so ctest -j
# runs files in parallel while each process builds its kernels only once.
# Test cases in the doctest suite "multi-device" run in a separate entry on
# four single-core PoCL devices (ctest label device-sweep).
set(SENSORCL_MULTI_DEVICE_ENV "POCL_DEVICES=pthread pthread pthread pthread" "POCL_MAX_PTHREAD_COUNT=1")
foreach(src ${SENSORCL_TEST_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  get_filename_component(file ${src} NAME)
  if(stem STREQUAL "main")
    continue()
  endif()
  add_test(NAME ${stem}
           COMMAND sensorcl-tests "--source-file=*${file}" --test-suite-exclude=multi-device)
  set_tests_properties(${stem} PROPERTIES TIMEOUT 600)
endforeach()
add_test(NAME multi_device COMMAND sensorcl-tests --test-suite=multi-device)
set_tests_properties(multi_device PROPERTIES LABELS "device-sweep")
set_tests_properties(multi_device PROPERTIES TIMEOUT 600 ENVIRONMENT "${SENSORCL_MULTI_DEVICE_ENV}")
# Every benchmark study's --quick run (tests/test_bench.cpp).
set_tests_properties(test_bench PROPERTIES LABELS "bench-smoke")
# Install into a temporary prefix and build samples/downstream against it,
# static and shared (tests/package_test.sh).
add_test(NAME package COMMAND bash ${PROJECT_SOURCE_DIR}/tests/package_test.sh
         ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/package-test)
set_tests_properties(package PROPERTIES LABELS "package" TIMEOUT 900)
# Each of report Table 1.1's rigs runs for one simulated second (label rigs;
# about a minute each on two cores).
file(GLOB SENSORCL_TABLE_RIGS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/rigs/table-1.1/*.json)
foreach(rig ${SENSORCL_TABLE_RIGS})
  get_filename_component(company ${rig} NAME_WE)
  add_test(NAME rig_${company} COMMAND bash ${PROJECT_SOURCE_DIR}/tests/rig_run_test.sh
           ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${rig} ${PROJECT_BINARY_DIR}/rig-test-${company})
  set_tests_properties(rig_${company} PROPERTIES LABELS "rigs" TIMEOUT 900)
endforeach()
# MCAP recordings read by the official Python reader (mcap, mcap-ros2-support
# in a venv under the build tree): tests/mcap_python_test.sh records a run
# with mcap_record_sample (tests/tools/: not part of sensorcl-tests) and
# decodes every message with tests/mcap_read_test.py. Exit 77 (skipped) when
# python3 -m venv or the packages are unavailable.
sensorcl_executable(mcap_record_sample ${PROJECT_SOURCE_DIR}/tests/tools/mcap_record_sample.cpp)
add_test(NAME mcap_python COMMAND bash ${PROJECT_SOURCE_DIR}/tests/mcap_python_test.sh
         ${PROJECT_BINARY_DIR}/bin ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap_python PROPERTIES LABELS "python" SKIP_RETURN_CODE 77 TIMEOUT 600)

# Debian's assimp-testmodels through SensorCL and through Assimp alone: triangle counts and
# rays against the brute-force reference, per model (tests/assimp_models_test.sh writes the
# table to assimp-models/table.md). Exit 77 (skipped) when the package cannot be had.
sensorcl_executable(asset_compare ${PROJECT_SOURCE_DIR}/tests/tools/asset_compare.cpp)
target_include_directories(asset_compare PRIVATE ${SENSORCL_ASSIMP_INCLUDE_DIR})
target_link_libraries(asset_compare PRIVATE ${SENSORCL_ASSIMP_LIBRARY})
add_test(NAME assimp_models COMMAND bash ${PROJECT_SOURCE_DIR}/tests/assimp_models_test.sh
         ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/assimp-models)
set_tests_properties(assimp_models PROPERTIES LABELS "assets" SKIP_RETURN_CODE 77 TIMEOUT 900)

# The Python package: `pip install .` into a fresh venv, then pytest on
# python/tests (tests/python_test.sh). Exit 77 (skipped) without venv or PyPI.
add_test(NAME python_package COMMAND bash ${PROJECT_SOURCE_DIR}/tests/python_test.sh
         ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(python_package PROPERTIES LABELS "python" SKIP_RETURN_CODE 77 TIMEOUT 1800)

# The MPI mode of sensorcl run (tests/mpi_test.sh, label mpi): byte identity
# on 1, 2 and 3 ranks, and a killed or stopped rank failing the run. Exit 77
# (skipped, with the reason) without mpirun or without MPI in this build.
if(MPI_CXX_FOUND)
  foreach(part identity faults)
    add_test(NAME mpi_${part} COMMAND bash ${PROJECT_SOURCE_DIR}/tests/mpi_test.sh
             ${PROJECT_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/mpi-test-${part} ${part})
    set_tests_properties(mpi_${part} PROPERTIES LABELS "mpi" SKIP_RETURN_CODE 77 TIMEOUT 600)
  endforeach()
else()
  add_test(NAME mpi_identity COMMAND bash -c "echo 'mpi_test: skipped: sensorcl was built without MPI (SENSORCL_MPI)'; exit 77")
  set_tests_properties(mpi_identity PROPERTIES LABELS "mpi" SKIP_RETURN_CODE 77)
endif()
