// The facade of mi/mimesh.h against the pipeline it wraps: the same bytes whatever the entry
// (arrays of any type, a file under a budget, a pyramid), clear errors, closed solids.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "mi/mesh_topology.h"
#include "mi/mimesh.h"
#include "support/mesh_checks.h"
#include "support/resample_run.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

IndexedMesh toIndexed(const Mesh& m) {
  IndexedMesh out;
  for (size_t i = 0; i < m.vertexCount(); ++i)
    out.positions.push_back({m.vertices[3 * i], m.vertices[3 * i + 1], m.vertices[3 * i + 2]});
  for (size_t t = 0; t < m.triangleCount(); ++t)
    out.triangles.push_back({m.indices[3 * t], m.indices[3 * t + 1], m.indices[3 * t + 2]});
  return out;
}

MeshRef refOf(const IndexedMesh& m) {
  return meshRef(&m.positions[0].x, m.positions.size(), &m.triangles[0][0], 3 * m.triangles.size());
}

ResampleOptions cellsOptions(double cells) {
  ResampleOptions o;
  o.cells = cells;
  return o;
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(Facade, InMemoryIsThePipelineRun) {
  const IndexedMesh input = test::torus({0.1, 0.2, 0.3}, 1.0, 0.35, 48, 24);
  Mesh out;
  ResampleReport report;
  ASSERT_TRUE(resample(refOf(input), cellsOptions(30000), out, &report).isOk());
  const IndexedMesh got = toIndexed(out);
  test::expectIdenticalMeshes(got, test::resampleCells(input, 30000).mesh);
  test::expectWatertightManifoldOriented(got);
  EXPECT_EQ(analyzeTopology(got).genus, 1);
  EXPECT_EQ(report.input_triangles, input.triangles.size());
  EXPECT_EQ(report.output_triangles, out.triangleCount());
  EXPECT_EQ(report.output_vertices, out.vertexCount());
  EXPECT_GE(report.intercepts_found, report.intercepts_kept);
}

TEST(Facade, AnyVertexAndIndexTypeGivesTheSameBytes) {
  // Coordinates exact in float, so float and double inputs are the same surface.
  const IndexedMesh input = test::subdividedBox({-1, -0.5, -0.25}, {1, 0.5, 0.75}, 4);
  ASSERT_LT(input.positions.size(), 65536u);
  std::vector<float> xyz;
  for (const Vec3d& p : input.positions) xyz.insert(xyz.end(), {float(p.x), float(p.y), float(p.z)});
  std::vector<uint16_t> i16;
  std::vector<int64_t> i64;
  for (const TriangleIndices& t : input.triangles)
    for (uint32_t v : t) {
      i16.push_back(uint16_t(v));
      i64.push_back(int64_t(v));
    }
  Mesh reference, from16, from64;
  ASSERT_TRUE(resample(refOf(input), cellsOptions(20000), reference).isOk());
  ASSERT_TRUE(
      resample(meshRef(xyz.data(), xyz.size() / 3, i16.data(), i16.size()), cellsOptions(20000), from16).isOk());
  ASSERT_TRUE(
      resample(meshRef(xyz.data(), xyz.size() / 3, i64.data(), i64.size()), cellsOptions(20000), from64).isOk());
  EXPECT_EQ(from16.vertices, reference.vertices);
  EXPECT_EQ(from16.indices, reference.indices);
  EXPECT_EQ(from64.vertices, reference.vertices);
  EXPECT_EQ(from64.indices, reference.indices);
}

TEST(Facade, BadArraysAndOptionsAreInvalidArguments) {
  const IndexedMesh input = test::box({0, 0, 0}, {1, 1, 1});
  std::vector<int32_t> idx;
  for (const TriangleIndices& t : input.triangles)
    for (uint32_t v : t) idx.push_back(int32_t(v));
  const double* xyz = &input.positions[0].x;
  Mesh out;
  idx[7] = 8;  // triangle 2 points past the 8 vertices
  Status s = resample(meshRef(xyz, 8, idx.data(), idx.size()), {}, out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("triangle 2"), std::string::npos) << s.message();
  idx[7] = -1;
  EXPECT_EQ(resample(meshRef(xyz, 8, idx.data(), idx.size()), {}, out).code(), StatusCode::kInvalidArgument);
  idx[7] = 0;
  EXPECT_EQ(resample(meshRef(xyz, 8, idx.data(), idx.size() - 1), {}, out).code(), StatusCode::kInvalidArgument);
  ResampleOptions bad;
  bad.cells = -1;
  EXPECT_EQ(resample(refOf(input), bad, out).code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.grid_shift = {0, 1.5, 0};
  EXPECT_EQ(resample(refOf(input), bad, out).code(), StatusCode::kInvalidArgument);
  std::vector<double> nan_xyz(&input.positions[0].x, &input.positions[0].x + 24);
  nan_xyz[4] = std::nan("");
  EXPECT_NE(resample(meshRef(nan_xyz.data(), 8, idx.data(), idx.size()), {}, out).code(), StatusCode::kOk);
}

TEST(Facade, FileUnderASmallBudgetEqualsInMemory) {
  const IndexedMesh input = test::icosphere({0, 0, 0}, 1.0, 4);
  const std::string dir = test::tempDir();
  const std::string in = dir + "/facade_in.ply", out = dir + "/facade_out.ply", back = dir + "/facade_back.ply";
  ASSERT_TRUE(writeMesh(in, refOf(input)).isOk());
  ResampleOptions options = cellsOptions(200000);
  options.max_ram_bytes = (48 + test::kSanitizerBudgetMiB) << 20;
  options.tmp_dir = dir;
  std::vector<std::string> stages;
  options.progress = [&](const Progress& p) {
    if (stages.empty() || stages.back() != p.stage) stages.push_back(p.stage);
  };
  ResampleReport report;
  const Status s = resampleFile(in, out, options, &report);
  ASSERT_TRUE(s.isOk()) << s.toString();
  ASSERT_FALSE(stages.empty());
  EXPECT_EQ(stages.back(), "done");

  Mesh read_in, in_memory;
  ASSERT_TRUE(readMesh(in, read_in).isOk());
  ASSERT_TRUE(resample(meshRef(read_in), cellsOptions(200000), in_memory).isOk());
  ASSERT_TRUE(writeMesh(back, meshRef(in_memory)).isOk());
  EXPECT_EQ(readBytes(out), readBytes(back));
  EXPECT_EQ(report.output_triangles, in_memory.triangleCount());
}

TEST(Facade, FileErrorsNameTheFileAndLeaveNoOutput) {
  const std::string dir = test::tempDir();
  const std::string bad = dir + "/facade_bad.ply", out = dir + "/facade_bad_out.ply";
  std::ofstream(bad) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n";
  const Status s = resampleFile(bad, out, {});
  EXPECT_FALSE(s.isOk());
  EXPECT_NE(s.message().find("facade_bad.ply"), std::string::npos) << s.message();
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(resampleFile(bad, dir + "/out.xyz", {}).code(), StatusCode::kInvalidArgument);
}

TEST(Facade, LodLevelZeroIsThePlainRunAndLevelsShrink) {
  const IndexedMesh input = test::torus({0, 0, 0}, 1.0, 0.4, 64, 32);
  ResampleOptions options;
  options.resolution = 64;
  std::vector<Mesh> levels;
  ASSERT_TRUE(resampleLods(refOf(input), 3, options, levels).isOk());
  ASSERT_EQ(levels.size(), 3u);
  Mesh plain;
  ASSERT_TRUE(resample(refOf(input), options, plain).isOk());
  EXPECT_EQ(levels[0].vertices, plain.vertices);
  EXPECT_EQ(levels[0].indices, plain.indices);
  for (size_t l = 0; l < levels.size(); ++l) {
    test::expectWatertightManifoldOriented(toIndexed(levels[l]));
    if (l > 0) {
      EXPECT_LT(levels[l].triangleCount(), levels[l - 1].triangleCount());
    }
  }
  EXPECT_EQ(resampleLods(refOf(input), 9, options, levels).code(), StatusCode::kInvalidArgument);
}

TEST(Facade, CsgSolidIsClosedWithTheRightGenusAndVolume) {
  // A plate with two through-holes: genus 2. Its volume is known exactly.
  const Solid plate = Solid::box({-2, -1, 0}, {2, 1, 0.5});
  const Solid hole = Solid::cylinder(0.4, 2).translated({0, 0, 0.25});
  const Solid part = plate - hole.translated({-1, 0, 0}) - hole.translated({1, 0, 0});
  ResampleOptions options;
  options.resolution = 120;
  Mesh out;
  ResampleReport report;
  ASSERT_TRUE(meshSolid(part, options, out, &report).isOk());
  const IndexedMesh mesh = toIndexed(out);
  test::expectWatertightManifoldOriented(mesh);
  EXPECT_EQ(analyzeTopology(mesh).genus, 2);
  double volume = 0;  // divergence theorem over the outward triangles
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Triangle tri = mesh.triangle(t);
    volume += dot(tri[0], cross(tri[1], tri[2])) / 6;
  }
  const double exact = 4 * 2 * 0.5 - 2 * M_PI * 0.4 * 0.4 * 0.5;
  EXPECT_NEAR(volume, exact, 0.02 * exact);
  EXPECT_EQ(report.output_triangles, out.triangleCount());
}

TEST(Facade, CsgErrorsNameTheNode) {
  Mesh out;
  Status s = meshSolid(Solid::box({0, 0, 0}, {1, 1, 1}) | Solid::sphere({0, 0, 0}, -1), {}, out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("solid/1"), std::string::npos) << s.message();
  s = meshSolid(Solid::implicit("x*x + y*y + z*z - 1"), {}, out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("unbounded"), std::string::npos) << s.message();
  s = meshSolid(Solid::implicit("x*x + (") & Solid::box({0, 0, 0}, {1, 1, 1}), {}, out);
  EXPECT_FALSE(s.isOk());
  EXPECT_NE(s.message().find("solid/0"), std::string::npos) << s.message();
  s = meshSolid(Solid::box({0, 0, 0}, {1, 1, 1}).scaled({1, 0, 1}), {}, out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
}

TEST(Facade, ACancelledRunFailsAndLeavesNoFile) {
  const IndexedMesh input = test::icosphere({0, 0, 0}, 1.0, 3);
  const std::string dir = test::tempDir();
  const std::string in = dir + "/facade_cancel_in.ply", out = dir + "/facade_cancel_out.ply";
  ASSERT_TRUE(writeMesh(in, refOf(input)).isOk());
  std::atomic<bool> cancel{false};
  ResampleOptions options = cellsOptions(100000);
  options.cancel = &cancel;
  options.progress = [&](const Progress&) { cancel = true; };
  EXPECT_EQ(resampleFile(in, out, options).code(), StatusCode::kCancelled);
  EXPECT_FALSE(std::filesystem::exists(out));
  Mesh mesh;
  cancel = true;  // set before the run
  EXPECT_EQ(resample(refOf(input), options, mesh).code(), StatusCode::kCancelled);
  EXPECT_EQ(meshSolid(Solid::sphere({0, 0, 0}, 1), options, mesh).code(), StatusCode::kCancelled);
}

TEST(Facade, VersionIsTheBuildVersion) { EXPECT_STREQ(libraryVersion(), MIMESH_VERSION); }

// One rule for --max-ram, max_ram_bytes and Python's max_ram: binary suffixes, fractions.
TEST(Facade, ParsesByteSizesByTheCommandLineRule) {
  uint64_t bytes = 0;
  ASSERT_TRUE(parseByteSize("256M", bytes).isOk());
  EXPECT_EQ(bytes, uint64_t(256) << 20);
  ASSERT_TRUE(parseByteSize("1.5g", bytes).isOk());
  EXPECT_EQ(bytes, uint64_t(3) << 29);
  ASSERT_TRUE(parseByteSize("4KiB", bytes).isOk());
  EXPECT_EQ(bytes, uint64_t(4096));
  for (const char* bad : {"", "12Q", "0", "-1M", "1e99G"}) {
    const Status s = parseByteSize(bad, bytes);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find(std::string("'") + bad + "'"), std::string::npos) << s.message();
  }
}

}  // namespace
}  // namespace mi
