# libFuzzer harnesses (SENSORCL_FUZZ=ON, clang; scripts/fuzz.sh builds and
# runs them): one per reader, and fuzz_corpus, which writes their seed corpus.
foreach(ext obj ply stl off gltf glb dae fbx 3ds)
  sensorcl_executable(fuzz_${ext} ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_mesh.cpp)
  target_compile_definitions(fuzz_${ext} PRIVATE SENSORCL_FUZZ_EXTENSION=".${ext}")
  target_link_options(fuzz_${ext} PRIVATE -fsanitize=fuzzer)
endforeach()
foreach(reader texture pcd plypoints exr assetwire remote)
  sensorcl_executable(fuzz_${reader} ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_${reader}.cpp)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
# Scenario and rig files; the seeds are the repository's own (scripts/fuzz.sh).
sensorcl_executable(fuzz_scenario ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_scenario.cpp)
target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer)
target_compile_definitions(fuzz_scenario PRIVATE SENSORCL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
sensorcl_executable(fuzz_corpus ${PROJECT_SOURCE_DIR}/tests/fuzz/make_corpus.cpp)
target_link_libraries(fuzz_corpus PRIVATE JPEG::JPEG PNG::PNG)
