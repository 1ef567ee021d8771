// The mimesh command line: determinism of the output bytes, reports, and clean failures.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_run.h"
#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

std::string writeInput(const std::string& name, const IndexedMesh& mesh) {
  const std::string path = test::tempDir() + "/" + name;
  EXPECT_TRUE(ooc::writeMesh(path, mesh, ooc::OutputFormat::kPlyBinary).isOk());
  return path;
}

IndexedMesh twoTori() {
  return test::merge(test::torus({0, 0, 0}, 2.0, 0.6, 96, 48), test::torus({5.5, 0.4, 0.9}, 1.5, 0.4, 80, 40));
}

TEST(Cli, OutputBytesDoNotDependOnThreadsOrSlabs) {
  const std::string input = writeInput("tori.ply", twoTori());
  std::string reference;
  for (const auto& extra : std::vector<std::vector<std::string>>{
           {"--threads", "1"}, {"--threads", "2"}, {"--threads", "2", "--slabs", "9"}, {"--threads", "1"}}) {
    const std::string out = test::tempDir() + "/tori_mi.ply";
    std::vector<std::string> args = {"resample", input, "-o", out, "--cells", "40000", "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const test::CliResult r = test::runMimesh(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string bytes = test::readFileBytes(out);
    ASSERT_FALSE(bytes.empty());
    if (reference.empty()) reference = bytes;
    EXPECT_EQ(bytes, reference) << "options " << extra.back();
  }
  IndexedMesh result;
  ASSERT_TRUE(ooc::readMesh(test::tempDir() + "/tori_mi.ply", result).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(result));
}

TEST(Cli, JsonReportCarriesTheSummaryFigures) {
  const std::string input = writeInput("sphere.ply", test::icosphere({0, 0, 0}, 1, 4));
  const std::string out = test::tempDir() + "/sphere_mi.obj";
  const std::string json = test::tempDir() + "/sphere.json";
  const test::CliResult r = test::runMimesh({"resample", input, "-o", out, "--resolution", "30", "--json", json});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("non-canonical"), std::string::npos);
  const nlohmann::json report = nlohmann::json::parse(test::readFileBytes(json));
  EXPECT_EQ(report["input_triangles"].get<uint64_t>(), 20u * 256u);
  EXPECT_EQ(report["cells"]["noncanonical"].get<uint64_t>(), 0u);
  IndexedMesh result;
  ASSERT_TRUE(ooc::readMesh(out, result).isOk());
  EXPECT_EQ(report["output_triangles"].get<uint64_t>(), result.triangles.size());
  EXPECT_EQ(report["output_vertices"].get<uint64_t>(), result.positions.size());
  EXPECT_GT(report["intercepts"]["found"].get<uint64_t>(), 0u);
  EXPECT_GT(report["peak_rss_bytes"].get<uint64_t>(), 0u);
  EXPECT_TRUE(test::isWatertightManifoldOriented(result));
}

TEST(Cli, BadInputFailsCleanlyWithoutOutput) {
  const std::string input = test::tempDir() + "/truncated.ply";
  {
    std::string bytes = test::readFileBytes(writeInput("whole.ply", test::icosphere({0, 0, 0}, 1, 2)));
    bytes.resize(bytes.size() / 2);
    FILE* f = std::fopen(input.c_str(), "wb");
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
  }
  const std::string out = test::tempDir() + "/never.ply";
  const test::CliResult r = test::runMimesh({"resample", input, "-o", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(input), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("byte"), std::string::npos) << r.err;
  EXPECT_FALSE(test::fileExists(out));
}

TEST(Cli, BadUsageExitsWithTwo) {
  const std::string input = writeInput("usage.ply", test::icosphere({0, 0, 0}, 1, 1));
  EXPECT_EQ(test::runMimesh({"resample", input, "-o", test::tempDir() + "/x.ply", "--cells", "10", "--resolution", "5"})
                .exit_code,
            2);
  EXPECT_EQ(test::runMimesh({"resample", input}).exit_code, 2);
  const test::CliResult r = test::runMimesh({"resample", input, "-o", test::tempDir() + "/x.xyz"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_FALSE(test::fileExists(test::tempDir() + "/x.xyz"));
}

TEST(Cli, BooleanOfTwoMeshFilesIsClosedWithVerticesOnTheInputs) {
  const IndexedMesh a = test::icosphere({0, 0, 0}, 1.0, 4);
  const IndexedMesh b = test::icosphere({0.8, 0.3, 0.1}, 0.9, 4);
  const std::string pa = writeInput("bool_a.ply", a), pb = writeInput("bool_b.ply", b);
  const IndexedMesh both = test::merge(a, b);
  for (const std::string op : {"union", "intersection", "difference"}) {
    SCOPED_TRACE(op);
    const std::string out = test::tempDir() + "/bool_" + op + ".ply";
    const test::CliResult r = test::runMimesh({"boolean", op, pa, pb, "-o", out, "--cells", "30000", "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    IndexedMesh result;
    ASSERT_TRUE(ooc::readMesh(out, result).isOk());
    EXPECT_TRUE(test::isWatertightManifoldOriented(result));
    EXPECT_LE(test::maxDistanceToSurface(result, both), 1e-6 * both.bounds().diagonal());
  }
  const test::CliResult bad = test::runMimesh({"boolean", "fuse", pa, pb, "-o", test::tempDir() + "/bool_bad.ply"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_FALSE(test::fileExists(test::tempDir() + "/bool_bad.ply"));
}

TEST(Cli, CsgSceneOfPrimitivesAndImplicitsIsClosed) {
  const std::string scene = test::tempDir() + "/scene.json";
  {
    FILE* f = std::fopen(scene.c_str(), "wb");
    std::fputs(R"({"grid": {"cells": 60000}, "root": {"op": "difference", "children": [
      {"primitive": "box", "size": [2, 2, 2]},
      {"primitive": "sphere", "radius": 1.25},
      {"implicit": "x*x + y*y - 0.2", "bounds": [[-2, -2, -2], [2, 2, 2]]}]}})",
               f);
    std::fclose(f);
  }
  const std::string out = test::tempDir() + "/scene.ply";
  const test::CliResult r = test::runMimesh({"csg", scene, "-o", out, "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  IndexedMesh result;
  ASSERT_TRUE(ooc::readMesh(out, result).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(result));
  // A cube minus a sphere that bulges through its faces but not its edges leaves the cube's
  // frame: one component of genus 5 (the paper's Figure 5, B - A). The thin vertical hole
  // runs through the removed centre and changes nothing.
  const TopologyReport topo = analyzeTopology(result);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(topo.genus, 5);
}

TEST(Cli, CsgSceneErrorsNameTheFileAndTheNode) {
  const std::string scene = test::tempDir() + "/bad_scene.json";
  {
    FILE* f = std::fopen(scene.c_str(), "wb");
    std::fputs(R"({"root": {"op": "union", "children": [{"primitive": "sphere", "radius": -1}]}})", f);
    std::fclose(f);
  }
  const std::string out = test::tempDir() + "/bad_scene.ply";
  const test::CliResult r = test::runMimesh({"csg", scene, "-o", out});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(scene), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/root/children/0"), std::string::npos) << r.err;
  EXPECT_FALSE(test::fileExists(out));
}

}  // namespace
}  // namespace mi
