// Indexed PLY beyond the budget: the vertex window serves the faces of a scan-ordered file, the
// bucketed join dereferences the others, and the run gives the bytes of the run that keeps the
// vertex array resident, scan-ordered or shuffled.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>

#include "mi/mesh_sink.h"
#include "mi/ooc/budget_resample.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/windowed_mesh.h"
#include "mi/parallel.h"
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

// A statue from tools/meshgen: patch by patch (scan order), or with its faces shuffled.
std::string statue(const std::string& dir, const std::string& name, const std::string& flags) {
  const std::string path = dir + "/" + name;
  const std::string command =
      std::string(MI_MESHGEN_PATH) + " --statue -n 3000000 " + flags + " " + path + " 2>/dev/null";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  return path;
}

// Adds uchar red, green, blue and a float confidence (7 bytes, unaligned) from each vertex's
// position, so every vertex's payload differs.
IndexedMesh withAttributes(IndexedMesh mesh) {
  for (const char* c : {"red", "green", "blue"}) mesh.attributes.layout.add(c, AttributeType::kUint8);
  mesh.attributes.layout.add("confidence", AttributeType::kFloat32);
  for (const Vec3d& p : mesh.positions) {
    for (double c : {p.x, p.y, p.z}) mesh.attributes.values.push_back(uint8_t(std::lround(127.5 + 127 * c)));
    const float confidence = float(p.x * 3 + p.y * 5 + p.z * 7);
    const auto* bytes = reinterpret_cast<const uint8_t*>(&confidence);
    mesh.attributes.values.insert(mesh.attributes.values.end(), bytes, bytes + sizeof confidence);
  }
  return mesh;
}

// A face as bytes: its corners' coordinates, then their attributes.
std::string faceBytes(const Triangle& t, const uint8_t* attributes, uint32_t stride) {
  std::string bytes(reinterpret_cast<const char*>(&t), sizeof t);
  bytes.append(reinterpret_cast<const char*>(attributes), 3 * size_t(stride));
  return bytes;
}

TEST(WindowedMesh, WindowBlocksAndJoinGiveTheCornersAndAttributesOfTheResidentArray) {
  const std::string dir = test::tempDir();
  // Vertices ring by ring and faces in order of their lowest vertex: consecutive faces reference
  // nearby vertices, as in a scan-ordered file, and the window serves most of them (the others:
  // batches that reach a third ring); shuffled, almost all are deferred.
  IndexedMesh in_order = withAttributes(test::uvSphere({0, 0, 0}, 1.0, 600, 100));
  std::stable_sort(in_order.triangles.begin(), in_order.triangles.end(),
                   [](const TriangleIndices& a, const TriangleIndices& b) {
                     return std::min({a[0], a[1], a[2]}) < std::min({b[0], b[1], b[2]});
                   });
  for (const bool shuffled : {true, false}) {
    SCOPED_TRACE(shuffled ? "shuffled" : "in order");
    const IndexedMesh sphere = shuffled ? test::shuffleFaces(in_order, 3) : in_order;
    const std::string input = dir + (shuffled ? "/shuffled.ply" : "/sphere.ply");
    ASSERT_TRUE(writeMesh(input, sphere, OutputFormat::kPlyBinary).isOk());
    std::unique_ptr<MappedMesh> ply;
    ASSERT_TRUE(MappedMesh::open(input, ply).isOk());
    ASSERT_TRUE(ply->keepAttributes(AttributeSelection()).isOk());
    const uint32_t stride = ply->attributeLayout().stride();
    ASSERT_EQ(stride, 7u);
    std::vector<Triangle> a(sphere.triangles.size());
    std::vector<uint8_t> a_attributes(a.size() * 3 * stride);
    ply->cornerAttributes(0, a.size(), a_attributes.data());
    ply->triangles(0, a.size(), a.data());
    std::vector<std::string> expected;
    for (size_t i = 0; i < a.size(); ++i)
      expected.push_back(faceBytes(a[i], a_attributes.data() + i * 3 * stride, stride));
    std::sort(expected.begin(), expected.end());
    std::unique_ptr<SpillManager> spill;
    ASSERT_TRUE(SpillManager::create(dir, 0, spill).isOk());
    // The workers append to the buckets in any order: one and all threads give the same.
    for (const int threads : {1, tbb::this_task_arena::max_concurrency()}) {
      SCOPED_TRACE(threads);
      const ThreadLimit limit(threads);
      WindowedMesh::Options options;
      options.window_vertices = 300;  // less than the four rings (of 100) a batch of faces may reach
      options.threads = threads;
      options.dereference.ram_bytes = uint64_t(1) << 20;  // several blocks of each kind
      std::unique_ptr<WindowedMesh> view;
      const Status status = WindowedMesh::open(*ply, *spill, options, view);
      ASSERT_TRUE(status.isOk()) << status.toString();
      ASSERT_TRUE(view->attributeLayout() == ply->attributeLayout());

      // Any range at once, attributes first, as the samplers ask for them.
      std::vector<Triangle> b(a.size());
      std::vector<uint8_t> b_attributes(a_attributes.size());
      for (size_t first = 0; first < b.size(); first += 5000) {
        const size_t count = std::min<size_t>(5000, b.size() - first);
        view->cornerAttributes(first, count, b_attributes.data() + first * 3 * stride);
        view->triangles(first, count, b.data() + first);
      }
      for (size_t i = 0; i < a.size(); ++i)
        for (int c = 0; c < 3; ++c)
          ASSERT_TRUE(a[i][c].x == b[i][c].x && a[i][c].y == b[i][c].y && a[i][c].z == b[i][c].z) << "face " << i;
      for (size_t i = 0; i < a.size(); ++i)
        ASSERT_EQ(std::memcmp(a_attributes.data() + i * 3 * stride, b_attributes.data() + i * 3 * stride, 3 * stride),
                  0)
            << "attributes of face " << i;

      // A pass (unaligned ranges, in parallel), then the deferred faces: every face once.
      std::mutex mutex;
      std::vector<std::string> seen;
      forEachRange(0, a.size(), 5000, [&](size_t first, size_t last) {
        std::vector<Triangle> t(last - first);
        std::vector<uint8_t> t_attributes(t.size() * 3 * stride);
        const size_t served = view->passTriangles(first, last - first, t.data(), t_attributes.data());
        std::lock_guard lock(mutex);
        for (size_t i = 0; i < served; ++i)
          seen.push_back(faceBytes(t[i], t_attributes.data() + i * 3 * stride, stride));
      });
      const size_t served = seen.size();
      const Status finished = view->finishPass([&](const FaceBlock& block) {
        ASSERT_NE(block.attributes, nullptr);
        std::lock_guard lock(mutex);
        for (size_t i = 0; i < block.count; ++i)
          seen.push_back(faceBytes(block.triangles[i], block.attributes + i * 3 * stride, stride));
      });
      ASSERT_TRUE(finished.isOk()) << finished.toString();
      std::sort(seen.begin(), seen.end());
      ASSERT_TRUE(seen == expected) << "the pass gave " << seen.size() << " faces of " << expected.size();
      const DereferenceStats stats = view->stats();
      EXPECT_EQ(stats.outlier_faces, a.size() - served);
      if (shuffled) {
        EXPECT_GT(stats.outlier_faces, sphere.triangles.size() * 9 / 10);
        // One thread: blocks of 128 vertices, most faces span two, more than one face block.
        if (threads == 1) {
          EXPECT_GE(stats.face_blocks, 2u);
        }
      } else {
        EXPECT_GT(stats.outlier_faces, 0u);
        EXPECT_LT(stats.outlier_faces, sphere.triangles.size() / 2);  // both paths serve many
      }
      EXPECT_GE(stats.vertex_blocks, 2u);
      // Blocks of 128 or 256 vertices (a power of two up to half the windows together): the
      // faces whose rings straddle two went through the join.
      EXPECT_GT(stats.joined_faces, 0u);
      EXPECT_LT(stats.joined_faces, stats.outlier_faces);
      // 12 bytes per face of a block; the join's references and resolved corners besides.
      EXPECT_EQ(stats.bytes_written,
                (stats.outlier_faces - stats.joined_faces) * 12 + stats.joined_faces * (24 + 3 * (16 + stride)));
    }
  }
}

TEST(WindowedMesh, ScanOrderedAndShuffledStatuesSpillAndGiveTheInMemoryBytes) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  // 1.5M vertices of 15 bytes (x, y, z, red, green, blue): 22 MB, past a quarter of the budget.
  const std::string scan = statue(dir, "statue.ply", ""), shuffled = statue(dir, "shuffled.ply", "--shuffle");
  BudgetOptions options;
  options.tmp_dir = dir;
  options.max_ram_bytes = uint64_t(1) << 30;
  BudgetStats resident_stats, stats;
  MemoryMeshSink resident, windowed, windowed_shuffled;
  ASSERT_TRUE(resampleFileWithinBudget(scan, cells(1e6), options, resident, resident_stats).isOk());
  EXPECT_EQ(resident_stats.dereferenced_vertex_bytes, 0u);
  EXPECT_TRUE(test::isWatertightManifoldOriented(resident.mesh));
  // The colours reach the output (compared byte for byte below, whatever path served a face).
  ASSERT_EQ(resident.mesh.attributes.layout.stride(), 3u);

  options.max_ram_bytes = budgetBeyondProcess(uint64_t(56) << 20);
  options.slabs = 6;  // the intercepts spill too
  Status status = resampleFileWithinBudget(scan, cells(1e6), options, windowed, stats);
  ASSERT_TRUE(status.isOk()) << status.toString();
  EXPECT_GT(stats.dereferenced_vertex_bytes, 0u);
  EXPECT_GT(stats.dereference.bytes_written, 0u);
  // Scan order: only the faces on patch borders reach outside the window.
  EXPECT_GT(stats.dereference.outlier_faces, 0u);
  EXPECT_LT(stats.dereference.outlier_faces, stats.resample.input_triangles / 20);
  EXPECT_TRUE(stats.reader_warnings.empty());
  test::expectIdenticalMeshes(windowed.mesh, resident.mesh);

  options.max_ram_bytes = budgetBeyondProcess(uint64_t(56) << 20);  // the process has grown
  status = resampleFileWithinBudget(shuffled, cells(1e6), options, windowed_shuffled, stats);
  ASSERT_TRUE(status.isOk()) << status.toString();
  EXPECT_GT(stats.dereference.outlier_faces, stats.resample.input_triangles / 2);
  test::expectIdenticalMeshes(windowed_shuffled.mesh, resident.mesh);
  EXPECT_EQ(filesIn(dir), 0u) << "spill directory left behind";
}

TEST(WindowedMesh, BadVertexIndexNamesTheFileByteAndFaceAndLeavesNoFiles) {
  const std::string dir = test::tempDir();
  const std::string input = dir + "/bad.ply";
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 8);
  ASSERT_TRUE(writeMesh(input, sphere, OutputFormat::kPlyBinary).isOk());
  // Face 1000's first index points past the vertex array (faces are 13 bytes at the end).
  const uint64_t size = std::filesystem::file_size(input);
  const uint64_t face = size - (sphere.triangles.size() - 1000) * 13;
  {
    std::fstream f(input, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(face + 1));
    const uint32_t bad = 0x7fffffff;
    f.write(reinterpret_cast<const char*>(&bad), 4);
  }
  BudgetOptions options;
  options.tmp_dir = dir;
  for (const uint64_t budget : {budgetBeyondProcess(uint64_t(40) << 20), uint64_t(1) << 30}) {  // windowed, resident
    options.max_ram_bytes = budget;
    BudgetStats stats;
    MemoryMeshSink sink;
    const Status status = resampleFileWithinBudget(input, cells(1e6), options, sink, stats);
    ASSERT_EQ(status.code(), StatusCode::kParseError) << status.toString();
    EXPECT_NE(status.message().find(input + ": byte " + std::to_string(face) + ": face 1000: vertex index 2147483647"),
              std::string::npos)
        << status.message();
    EXPECT_EQ(filesIn(dir), 0u) << "spill directory left behind";
  }
}

}  // namespace
}  // namespace mi::ooc
