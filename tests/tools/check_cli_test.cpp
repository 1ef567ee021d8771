// `mimesh check` on meshes with known defects reports exactly those defects, with the exit
// status scripts rely on: 0 sound, 1 defective, 2 unreadable.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "mi/ooc/mesh_writer.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

struct CheckResult {
  int exit_code = -1;
  nlohmann::json report;
};

CheckResult check(const IndexedMesh& mesh, const std::string& name, const std::string& flags = "") {
  const std::string dir = test::tempDir();
  const std::string path = dir + "/" + name + ".ply", json = dir + "/" + name + ".json";
  EXPECT_TRUE(ooc::writeMesh(path, mesh, ooc::OutputFormat::kPlyAscii).isOk());
  const std::string cmd = std::string(MIMESH_BINARY) + " check " + path + " -q --json " + json + " " + flags;
  CheckResult r;
  const int status = std::system(cmd.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(json);
  if (in) r.report = nlohmann::json::parse(in);
  return r;
}

// Every defect count of the report, so a test names the ones it expects and the rest must be 0.
void expectOnly(const nlohmann::json& r, std::initializer_list<std::pair<const char*, int>> expected) {
  for (const char* key : {"degenerate_triangles", "boundary_edges", "boundary_loops", "nonmanifold_edges",
                          "nonmanifold_vertices", "misoriented_edges"}) {
    int want = 0;
    for (const auto& [k, v] : expected)
      if (std::string(k) == key) want = v;
    EXPECT_EQ(r.value(key, -1), want) << key;
  }
}

IndexedMesh tetrahedron(Vec3d o) {
  IndexedMesh m;
  m.positions = {o, o + Vec3d{1, 0, 0}, o + Vec3d{0, 1, 0}, o + Vec3d{0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return m;
}

TEST(CheckCli, SoundBoxPassesWithGenusZero) {
  const CheckResult r = check(test::box({0, 0, 0}, {1, 1, 1}), "box", "--self-intersections");
  EXPECT_EQ(r.exit_code, 0);
  expectOnly(r.report, {});
  EXPECT_EQ(r.report["euler"], 2);
  EXPECT_EQ(r.report["genus"], 0);
  EXPECT_EQ(r.report["components"], 1);
  EXPECT_EQ(r.report["self_intersections"]["pairs"], 0);
  EXPECT_NEAR(r.report["volume"].get<double>(), 1.0, 1e-12);
}

TEST(CheckCli, MissingFaceIsOneBoundaryLoopOfThreeEdges) {
  IndexedMesh m = test::box({0, 0, 0}, {1, 1, 1});
  m.triangles.pop_back();
  const CheckResult r = check(m, "open");
  EXPECT_EQ(r.exit_code, 1);
  expectOnly(r.report, {{"boundary_edges", 3}, {"boundary_loops", 1}});
  EXPECT_FALSE(r.report["closed"].get<bool>());
}

TEST(CheckCli, FlippedFaceIsThreeMisorientedEdges) {
  IndexedMesh m = test::box({0, 0, 0}, {1, 1, 1});
  std::swap(m.triangles[4][1], m.triangles[4][2]);
  const CheckResult r = check(m, "flipped");
  EXPECT_EQ(r.exit_code, 1);
  expectOnly(r.report, {{"misoriented_edges", 3}});
  EXPECT_FALSE(r.report["oriented"].get<bool>());
}

TEST(CheckCli, FinOnAnEdgeIsOneNonManifoldEdge) {
  IndexedMesh m = test::box({0, 0, 0}, {1, 1, 1});
  const TriangleIndices t = m.triangles[0];
  m.positions.push_back({3, 3, 3});
  m.triangles.push_back({t[0], t[1], uint32_t(m.positions.size() - 1)});
  const CheckResult r = check(m, "fin");
  EXPECT_EQ(r.exit_code, 1);
  // The fin's two free edges are boundary; they form one loop through the fin's fan.
  expectOnly(r.report, {{"nonmanifold_edges", 1}, {"boundary_edges", 2}, {"boundary_loops", 1}});
}

TEST(CheckCli, BowTieVertexIsOneNonManifoldVertex) {
  // Two closed tetrahedra sharing only vertex 0.
  IndexedMesh m = test::merge(tetrahedron({0, 0, 0}), tetrahedron({-1, -1, -1}));
  for (TriangleIndices& t : m.triangles)
    for (uint32_t& v : t)
      if (v == 4 + 3) v = 0;         // the second one's (0,0,1) corner is the first one's origin
  m.positions[7] = {1e9, 1e9, 1e9};  // now unused
  const CheckResult r = check(m, "bowtie");
  EXPECT_EQ(r.exit_code, 1);
  expectOnly(r.report, {{"nonmanifold_vertices", 1}});
  EXPECT_EQ(r.report["components"], 1);
  EXPECT_TRUE(r.report["closed"].get<bool>());
}

TEST(CheckCli, TwoBoxesAreTwoSoundComponents) {
  const IndexedMesh m = test::merge(test::box({0, 0, 0}, {1, 1, 1}), test::box({2, 0, 0}, {3, 1, 1}));
  const CheckResult r = check(m, "two", "--self-intersections");
  EXPECT_EQ(r.exit_code, 0);
  expectOnly(r.report, {});
  EXPECT_EQ(r.report["components"], 2);
  EXPECT_EQ(r.report["euler"], 4);
  EXPECT_EQ(r.report["genus"], 0);
}

TEST(CheckCli, CrossingBoxesFailOnlyWithSelfIntersections) {
  const IndexedMesh m = test::merge(test::box({0, 0, 0}, {2, 2, 2}), test::box({1, 1, 1}, {3, 3, 3}));
  EXPECT_EQ(check(m, "cross").exit_code, 0);
  const CheckResult r = check(m, "cross_si", "--self-intersections");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_GT(r.report["self_intersections"]["pairs"].get<int>(), 0);
}

TEST(CheckCli, StrictRuleFailsBoxesTouchingThroughTwoVerticesAtOnePoint) {
  // Two sound boxes whose corners meet at (1, 1, 1) through two distinct vertices: no pair
  // crosses by position, but by index (CGAL's rule) the triangles there touch.
  const IndexedMesh m = test::merge(test::box({0, 0, 0}, {1, 1, 1}), test::box({1, 1, 1}, {2, 2, 2}));
  const CheckResult loose = check(m, "corner", "--self-intersections");
  EXPECT_EQ(loose.exit_code, 0);
  EXPECT_EQ(loose.report["self_intersections"]["rule"], "position");
  EXPECT_EQ(loose.report["self_intersections"]["pairs"], 0);
  const CheckResult strict = check(m, "corner_strict", "--self-intersections=strict");
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_EQ(strict.report["self_intersections"]["rule"], "strict");
  EXPECT_GT(strict.report["self_intersections"]["pairs"].get<int>(), 0);
  EXPECT_EQ(strict.report["self_intersections"]["coincident_vertices"], 2);
  EXPECT_EQ(check(test::box({0, 0, 0}, {1, 1, 1}), "box_strict", "--self-intersections=strict").exit_code, 0);
  EXPECT_EQ(check(m, "corner_bad", "--self-intersections=loose 2>/dev/null").exit_code, 2);
}

TEST(CheckCli, UnreadableFileIsExitTwo) {
  const std::string path = test::tempDir() + "/broken.ply";
  std::ofstream(path) << "ply\nformat ascii 1.0\nelement vertex 3\n";
  const std::string cmd = std::string(MIMESH_BINARY) + " check " + path + " -q 2>/dev/null";
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
}

}  // namespace
}  // namespace mi
