// libFuzzer harness of the scenario and rig reader (sensors/scenario:
// validate_file, which reads a rig alone or loads a whole scenario: JSON,
// scene, bodies, sensors and presets, each sensor's validate()).
//
// Inputs that name the reference scene ("reference" as a key) are skipped:
// building its 200 m terrain and 200 trees takes over 10 s under the
// fuzzer's instrumentation, and its only input is a seed (test_scene and
// test_scenario cover it). scripts/fuzz.sh gives seeds with a box instead.
//
// The input is written as scenarios/input.json in the scratch directory,
// beside a link rigs -> the source tree's rigs/, so the seeds' relative rig
// paths ("../rigs/reference.json") resolve as they do in the repository.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "sensorcl/sensors/scenario/scenario.hpp"
#include "tests/fuzz/fuzz_input.hpp"

namespace {

void link_rigs() {
  const auto link = sensorcl::fuzz::scratch_dir() / "rigs";
  std::error_code ec;
  if (!std::filesystem::exists(link, ec))
    std::filesystem::create_directory_symlink(std::filesystem::path(SENSORCL_SOURCE_DIR) / "rigs", link, ec);
  std::filesystem::create_directories(sensorcl::fuzz::scratch_dir() / "scenarios");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool ready = (link_rigs(), true);
  (void)ready;
  if (std::string_view(reinterpret_cast<const char*>(data), size).find("\"reference\"") != std::string_view::npos)
    return -1;  // not added to the corpus
  return sensorcl::fuzz::read_input("scenarios/input.json", data, size,
                                    [](const auto& path) { (void)sensorcl::validate_file(path); });
}
