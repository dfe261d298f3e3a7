// reference_scene: writes the reference benchmark scene (terrain and trees,
// deterministic from --seed) as one binary PLY, so other tools and ray casters
// can use the same geometry.
#include <filesystem>
#include <iostream>

#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/procedural.hpp"

using namespace sensorcl;

int main(int argc, char** argv) {
  cli::CommandLine cl("reference_scene", "Writes the reference benchmark scene as DIR/reference_scene.ply.");
  std::string out = "out/reference_scene";
  uint64_t seed = 1;
  cl.option("--out", "DIR", "output directory (default out/reference_scene)", &out);
  cl.option("--seed", "N", "scene seed (default 1)", &seed, cli::kAnySeed);
  cl.parse(argc, argv);
  return cl.run([&] {
    cli::output_directory(out);
    Scene scene;
    const ReferenceSceneInfo info = build_reference_scene(scene, seed);
    const Mesh flat = scene.flatten();
    const auto file = std::filesystem::path(out) / "reference_scene.ply";
    write_ply(flat, file);
    std::cout << "reference_scene: " << flat.triangle_count() << " triangles (" << info.terrain_triangles
              << " terrain, " << info.tree_triangles << " trees), " << info.instance_count << " instances -> "
              << file.string() << "\n";
    return 0;
  });
}
