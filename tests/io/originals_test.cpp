// The small third-party files kept in their original formats (shared/data/original), checked
// against the vertex/triangle counts of shared/data/MANIFEST.md.
#include <gtest/gtest.h>

#include <filesystem>

#include "io_test_util.h"
#include "mi/ooc/mesh_reader.h"
#include "support/test_env.h"

namespace mi::test {
namespace {

/// The `original` folder beside the shared meshes folder; nullopt when absent.
std::optional<std::string> originalsDir() {
  const auto meshes = sharedMeshDir();
  if (!meshes) return std::nullopt;
  const std::filesystem::path dir = std::filesystem::path(*meshes).parent_path() / "original";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return std::nullopt;
  return dir.string();
}

struct Original {
  const char* file;
  size_t vertices;
  size_t triangles;
};

constexpr Original kOriginals[] = {
    {"stanford_bun_zipper_res4.ply", 453, 948},
    {"assimp_Spider_ascii.stl", 722, 1368},
    {"assimp_Spider_binary.stl", 722, 1368},
    {"assimp_spider.obj", 762, 1368},
    {"assimp_cube_ascii_quads.ply", 8, 12},
    {"assimp_cube_binary.ply", 8, 12},
    {"acj_suzanne.obj", 507, 968},
    {"cgal_elephant-with-holes.off", 2798, 4463},
    {"cgal_cube_quad.off", 8, 12},
    {"cgal_mesh_with_colors.off", 8, 6},
    {"cgal_colored_tetra.ply", 4, 4},
    {"admesh_block_uppercase.stl", 8, 12},
    {"openscad_issue1580-zero-area-triangle.stl", 9, 14},
    {"of_flange.stl.gz", 3228, 6468},
};

TEST(Originals, CountsMatchTheManifest) {
  const auto dir = originalsDir();
  if (!dir) GTEST_SKIP() << "shared/data/original not found";
  for (const Original& original : kOriginals) {
    SCOPED_TRACE(original.file);
    const std::string path = *dir + "/" + original.file;
    if (!std::filesystem::exists(path)) continue;
    ooc::ReadReport report;
    const IndexedMesh mesh = readOk(path, &report);
    EXPECT_EQ(mesh.positions.size(), original.vertices);
    EXPECT_EQ(mesh.triangles.size(), original.triangles);
  }
}

}  // namespace
}  // namespace mi::test
