// External dereferencing: an indexed PLY whose vertex array takes more than a quarter of the
// budget is rewritten as coordinate triples in several vertex-block passes, and the run gives
// the bytes of the run that keeps the vertex array resident.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "mi/mesh_sink.h"
#include "mi/ooc/budget_resample.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/mesh_writer.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::ooc {
namespace {

GridOptions cells(double n) {
  GridOptions g;
  g.value = n;
  return g;
}

// Spill directories (mimesh-<pid>-<n>) left in `dir`.
size_t filesIn(const std::string& dir) {
  size_t n = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) n += e.is_directory() ? 1 : 0;
  return n;
}

// Budgets here are on top of the test process itself, which holds the test meshes.
uint64_t budgetBeyondProcess(uint64_t bytes) {
  return estimateProcessBytes(tbb::this_task_arena::max_concurrency()) + bytes;
}

TEST(ExternalDereference, VertexBlocksGiveTheCornersOfTheIndexedFaces) {
  const std::string dir = test::tempDir();
  const std::string input = dir + "/sphere.ply", stl = dir + "/faces.stl";
  const IndexedMesh sphere = test::shuffleFaces(test::icosphere({0, 0, 0}, 1.0, 8), 3);
  ASSERT_TRUE(writeMesh(input, sphere, OutputFormat::kPlyBinary).isOk());
  std::unique_ptr<MappedMesh> ply, faces;
  ASSERT_TRUE(MappedMesh::open(input, ply).isOk());
  DereferenceStats stats;
  ASSERT_TRUE(dereferenceToStl(*ply, uint64_t(1) << 20, stl, stats).isOk());
  EXPECT_EQ(stats.passes, int((sphere.positions.size() * 12 + (1 << 20) - 1) >> 20));
  ASSERT_TRUE(MappedMesh::open(stl, faces).isOk());
  ASSERT_EQ(faces->triangleCount(), sphere.triangles.size());
  std::vector<Triangle> a(sphere.triangles.size()), b(sphere.triangles.size());
  ply->triangles(0, a.size(), a.data());
  faces->triangles(0, b.size(), b.data());
  for (size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c)
      ASSERT_TRUE(a[i][c].x == b[i][c].x && a[i][c].y == b[i][c].y && a[i][c].z == b[i][c].z) << "face " << i;
}

TEST(ExternalDereference, SmallBudgetDereferencesAndGivesTheSameMesh) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  const std::string input = dir + "/sphere.ply", shuffled = dir + "/shuffled.ply";
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 8);  // 655362 vertices: 7.5 MiB
  ASSERT_TRUE(writeMesh(input, sphere, OutputFormat::kPlyBinary).isOk());
  ASSERT_TRUE(writeMesh(shuffled, test::shuffleFaces(sphere, 7), OutputFormat::kPlyBinary).isOk());
  BudgetOptions options;
  options.tmp_dir = dir;
  options.max_ram_bytes = uint64_t(1) << 30;
  BudgetStats resident_stats, stats;
  MemoryMeshSink resident, dereferenced, dereferenced_shuffled;
  ASSERT_TRUE(resampleFileWithinBudget(input, cells(2e6), options, resident, resident_stats).isOk());
  EXPECT_EQ(resident_stats.dereference.passes, 0);

  options.max_ram_bytes = budgetBeyondProcess(uint64_t(28) << 20);
  const Status status = resampleFileWithinBudget(input, cells(2e6), options, dereferenced, stats);
  ASSERT_TRUE(status.isOk()) << status.toString();
  EXPECT_GE(stats.dereference.passes, 1);
  test::expectIdenticalMeshes(dereferenced.mesh, resident.mesh);
  EXPECT_TRUE(test::isWatertightManifoldOriented(dereferenced.mesh));

  ASSERT_TRUE(resampleFileWithinBudget(shuffled, cells(2e6), options, dereferenced_shuffled, stats).isOk());
  EXPECT_GE(stats.dereference.passes, 1);
  test::expectIdenticalMeshes(dereferenced_shuffled.mesh, resident.mesh);
  EXPECT_EQ(filesIn(dir), 0u) << "spill directory left behind";
}

TEST(ExternalDereference, BadVertexIndexNamesTheFaceAndLeavesNoFiles) {
  const std::string dir = test::tempDir();
  const std::string input = dir + "/bad.ply";
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 8);
  ASSERT_TRUE(writeMesh(input, sphere, OutputFormat::kPlyBinary).isOk());
  // Face 1000's first index points past the vertex array (faces are 13 bytes at the end).
  const uint64_t size = std::filesystem::file_size(input);
  const uint64_t at = size - (sphere.triangles.size() - 1000) * 13 + 1;
  {
    std::fstream f(input, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(at));
    const uint32_t bad = 0x7fffffff;
    f.write(reinterpret_cast<const char*>(&bad), 4);
  }
  BudgetOptions options;
  options.tmp_dir = dir;
  options.max_ram_bytes = budgetBeyondProcess(uint64_t(28) << 20);
  BudgetStats stats;
  MemoryMeshSink sink;
  const Status status = resampleFileWithinBudget(input, cells(2e6), options, sink, stats);
  ASSERT_EQ(status.code(), StatusCode::kParseError) << status.toString();
  EXPECT_NE(status.message().find(input), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("face 1000"), std::string::npos) << status.message();
  EXPECT_EQ(filesIn(dir), 0u) << "spill directory left behind";
}

}  // namespace
}  // namespace mi::ooc
