#pragma once
// Sweeps: the variants of one scenario that `sensorcl sweep` runs, each as
// its own deterministic `sensorcl run` process in its own folder.
//
//   sensorcl sweep SCENARIO.json --seeds A..B [--set KEY=V1|V2 ...] --out DIR
//
// The variants are every seed of A..B crossed with every alternative of
// every --set, seeds outermost: with --seeds 1..2 --set X=a|b they are
// (1, a), (1, b), (2, a), (2, b), numbered from 0 and written to
// DIR/variant-0000 ... Each folder holds
//   scenario.json  the scenario with its settings applied, run.seed set to
//                  the variant's seed and file names (meshes, replay CSVs,
//                  the rig file) made relative to the folder, so the folder
//                  moves with the project tree;
//   variant.json   index, seed, settings, SensorCL's version and the command
//                  that reruns it;
// and, once run, the outputs of `sensorcl run scenario.json --out FOLDER`.
// The command line's --seconds, --devices, --format and --rig are written
// into scenario.json too. DIR/variants.csv lists them. Reruns of a variant are byte-identical except
// plan.txt and run.txt (the device plan and timings).
//
// KEY is a dotted path into the scenario's JSON ("scene.atmosphere.fog_mor_m",
// "rig.sensors.0.params.columns"): a number indexes an array, a missing
// object is created. Each value is JSON ("50", "true", "[1, 2]") or else a
// string ("dual"); "|" separates alternatives.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

struct SENSORCL_API SweepSetting {
  std::string key;
  std::vector<std::string> values;  // the alternatives
};
// "KEY=V1|V2|..." (Error for an empty key or value).
SENSORCL_API SweepSetting parse_sweep_setting(const std::string& text);
// "A..B" (or one number) into the first and last seed (Error if malformed or B < A).
SENSORCL_API std::pair<uint64_t, uint64_t> parse_seed_range(const std::string& text);

struct SENSORCL_API SweepVariant {
  size_t index = 0;
  uint64_t seed = 0;
  std::vector<std::pair<std::string, std::string>> settings;  // key, value
  std::string folder() const;                                 // "variant-0007"
};
SENSORCL_API std::vector<SweepVariant> sweep_variants(uint64_t first_seed, uint64_t last_seed,
                                                      const std::vector<SweepSetting>& settings);

// `run` options of the command line, written into each variant's "run" so
// that the folder's scenario.json alone reruns it.
struct SENSORCL_API SweepRunOptions {
  std::filesystem::path rig;         // replaces the scenario's rig when not empty
  double seconds = 0;                // run.duration_s when > 0
  int64_t devices = -1;              // run.devices when >= 0
  std::vector<std::string> formats;  // run.formats when not empty
};

// Writes DIR/<folder>/scenario.json and variant.json for `variant` of
// `scenario`; returns the folder. Throws sensorcl::Error for an unreadable
// scenario or a key that cannot be set (an index past an array's end, a
// path through a value).
SENSORCL_API std::filesystem::path write_sweep_variant(const std::filesystem::path& scenario,
                                                       const SweepRunOptions& options, const SweepVariant& variant,
                                                       const std::filesystem::path& dir);

}  // namespace sensorcl
