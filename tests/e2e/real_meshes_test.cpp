// Every mesh of the shared folder resampled at 10k and 100k cells (500k in
// e2e_real_meshes_500k_test, the same source built with MI_REAL_MESH_CELLS=5e5): the output is
// closed, manifold and consistently oriented, lies on the input's side of a cell diagonal, and
// its reconstructed triangles are free of self-intersections by both rules of `mimesh check`.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/pipeline.h"
#include "mi/self_intersection.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"

namespace mi {
namespace {

std::vector<std::string> sharedMeshes() {
  std::vector<std::string> names;
  if (const auto dir = test::sharedMeshDir())
    for (const auto& entry : std::filesystem::directory_iterator(*dir))
      if (entry.path().extension() == ".ply") names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  if (names.empty()) names.push_back("");  // one skipped case when the folder is absent
  return names;
}

struct Case {
  std::string name;
  double cells;
};

class RealMesh : public ::testing::TestWithParam<Case> {};

TEST_P(RealMesh, OutputIsClosedManifoldOriented) {
  MI_REQUIRE_SHARED_MESH(path, GetParam().name);
  IndexedMesh input;
  ASSERT_TRUE(ooc::readMesh(path, input).isOk());
  GridOptions options;
  options.value = GetParam().cells;
  MemoryMeshSink sink;
  ResampleStats stats;
  const IndexedMeshView view(input);
  const Status status = resampleInMemory(view, options, 3, sink, stats);
  ASSERT_TRUE(status.isOk()) << status.toString();
  const TopologyReport in = analyzeTopology(input), out = analyzeTopology(sink.mesh);
  RecordProperty("input", test::describeTopology(in));
  RecordProperty("output", test::describeTopology(out));
  EXPECT_EQ(stats.reconstruct.holes.open_edges, 0u);
  if (sink.mesh.triangles.empty()) return;  // no inside at this grid: an empty, valid output
  // Consistently oriented, not necessarily outward: an input oriented inward everywhere
  // (cgal_boeing) or with no volume (cgal_degtri_sliding) gives a closed shell all the same.
  EXPECT_TRUE(out.closed && out.manifold && out.oriented) << test::describeTopology(out);
  EXPECT_LE(test::maxDistanceToSurface(sink.mesh, input), stats.grid.cellDiagonal()) << GetParam().name;

  // The cells' triangles (the hole-closing ones come last) meet only where they share a vertex,
  // and no two vertices share a position. Closing triangles are left out: hole patches can
  // still cross the surface (docs/defects.md, "Self-intersections").
  IndexedMesh cells = sink.mesh;
  cells.triangles.resize(sink.mesh.triangles.size() - stats.reconstruct.holes.triangles);
  EXPECT_TRUE(test::isFreeOfSelfIntersections(cells));
}

// Reads the mesh at `path` and resamples it in memory at `cells` cells, 3 slabs.
void resampleFile(const std::string& path, double cells, MemoryMeshSink& sink, ResampleStats& stats) {
  IndexedMesh input;
  ASSERT_TRUE(ooc::readMesh(path, input).isOk());
  GridOptions options;
  options.value = cells;
  const IndexedMeshView view(input);
  ASSERT_TRUE(resampleInMemory(view, options, 3, sink, stats).isOk());
}

// cgal_boeing is an open CAD soup of 122 parts: the default rule seals the lines that cross
// its parts an even number of times by parity, so every closed component faces outward.
TEST(RealMeshOrientation, OpenCadSoupComponentsFaceOutward) {
  MI_REQUIRE_SHARED_MESH(path, "cgal_boeing.ply");
  MemoryMeshSink sink;
  ResampleStats stats;
  ASSERT_NO_FATAL_FAILURE(resampleFile(path, 1e5, sink, stats));
  const std::vector<double> volumes = test::componentVolumes(sink.mesh);
  ASSERT_FALSE(volumes.empty());
  for (double v : volumes) EXPECT_GT(v, 0) << volumes.size() << " components";
}

// Meshes whose hole patches met the surface at 10k cells on main at 8e12a85 (strict pairs in
// memory / in the written file: acj_teapot 6/6, assimp_regr01 0/42, assimp_wuson 2/2,
// cgal_mech_holes_shark 4/4, od_lionstatue 2/2, od_plane_holes 67/67) and meet nothing now, as
// computed and with the coordinates rounded to floats as a binary PLY holds them.
TEST(RealMeshHolePatches, MeetNothingAsComputedAndAsWritten) {
  constexpr double kCells[] = {MI_REAL_MESH_CELLS};
  if (kCells[0] != 1e4) GTEST_SKIP() << "run by e2e_real_meshes_test";
  for (const char* name : {"acj_teapot.ply", "assimp_regr01.ply", "assimp_wuson.ply", "cgal_mech_holes_shark.ply",
                           "od_lionstatue.ply", "od_plane_holes.ply"}) {
    SCOPED_TRACE(name);
    MI_REQUIRE_SHARED_MESH(path, name);
    MemoryMeshSink sink;
    ResampleStats stats;
    ASSERT_NO_FATAL_FAILURE(resampleFile(path, 1e4, sink, stats));
    EXPECT_GT(stats.reconstruct.holes.loops, 0u);
    EXPECT_TRUE(analyzeTopology(sink.mesh).closed);
    EXPECT_EQ(findSelfIntersections(sink.mesh, VertexSharing::kIndex, 0).pairs, 0u);
    IndexedMesh written = sink.mesh;
    for (Vec3d& v : written.positions) v = {double(float(v.x)), double(float(v.y)), double(float(v.z))};
    EXPECT_EQ(findSelfIntersections(written, VertexSharing::kIndex, 0).pairs, 0u);
  }
}

std::vector<Case> cases() {
  std::vector<Case> all;
  for (const std::string& name : sharedMeshes())
    for (double cells : {MI_REAL_MESH_CELLS}) all.push_back({name, cells});
  return all;
}

INSTANTIATE_TEST_SUITE_P(Shared, RealMesh, ::testing::ValuesIn(cases()), [](const auto& info) {
  std::string id = info.param.name.empty() ? "absent" : info.param.name.substr(0, info.param.name.size() - 4);
  std::replace_if(
      id.begin(), id.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return id + "_" + std::to_string(int(info.param.cells / 1000)) + "k";
});

}  // namespace
}  // namespace mi
