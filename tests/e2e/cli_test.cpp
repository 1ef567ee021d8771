// The mimesh command line: determinism of the output bytes, reports, and clean failures.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <tuple>

#include "cli_run.h"
#include "mi/grid_sizing.h"
#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

IndexedMesh twoTori() {
  return test::merge(test::torus({0, 0, 0}, 2.0, 0.6, 96, 48), test::torus({5.5, 0.4, 0.9}, 1.5, 0.4, 80, 40));
}

TEST(Cli, OutputBytesDoNotDependOnThreadsOrSlabs) {
  const std::string input = test::writeTempMesh("tori.ply", twoTori());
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
  const std::string input = test::writeTempMesh("sphere.ply", test::icosphere({0, 0, 0}, 1, 4));
  const std::string out = test::tempDir() + "/sphere_mi.obj";
  const std::string json = test::tempDir() + "/sphere.json";
  const test::CliResult r =
      test::runMimesh({"resample", input, "-o", out, "--resolution", "30", "--json", json, "--topology"});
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
  for (const char* which : {"input", "output"}) {
    EXPECT_EQ(report["topology"][which]["components"].get<uint64_t>(), 1u) << which;
    EXPECT_EQ(report["topology"][which]["genus"].get<int64_t>(), 0) << which;
    EXPECT_TRUE(report["topology"][which]["closed"].get<bool>()) << which;
  }
  EXPECT_EQ(report["topology"]["output"]["triangles"].get<uint64_t>(), result.triangles.size());
  EXPECT_NE(r.err.find("genus 0"), std::string::npos) << r.err;
}

TEST(Cli, BadInputFailsCleanlyWithoutOutput) {
  const std::string input = test::tempDir() + "/truncated.ply";
  {
    std::string bytes = test::readFileBytes(test::writeTempMesh("whole.ply", test::icosphere({0, 0, 0}, 1, 2)));
    bytes.resize(bytes.size() / 2);
    test::writeFileBytes(input, bytes);
  }
  const std::string out = test::tempDir() + "/never.ply";
  const test::CliResult r = test::runMimesh({"resample", input, "-o", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(input), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("byte"), std::string::npos) << r.err;
  EXPECT_FALSE(test::fileExists(out));
}

TEST(Cli, BadUsageExitsWithTwo) {
  const std::string input = test::writeTempMesh("usage.ply", test::icosphere({0, 0, 0}, 1, 1));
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
  const std::string pa = test::writeTempMesh("bool_a.ply", a), pb = test::writeTempMesh("bool_b.ply", b);
  const IndexedMesh both = test::merge(a, b);
  for (const std::string op : {"union", "intersection", "difference"}) {
    SCOPED_TRACE(op);
    const std::string out = test::tempDir() + "/bool_" + op + ".ply";
    const test::CliResult r = test::runMimesh({"boolean", op, pa, pb, "-o", out, "--cells", "30000", "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    IndexedMesh result;
    ASSERT_TRUE(ooc::readMesh(out, result).isOk());
    EXPECT_TRUE(test::isWatertightManifoldOriented(result));
    EXPECT_TRUE(test::isFreeOfSelfIntersections(result));
    EXPECT_LE(test::maxDistanceToSurface(result, both), 1e-6 * both.bounds().diagonal());
  }
  const test::CliResult bad = test::runMimesh({"boolean", "fuse", pa, pb, "-o", test::tempDir() + "/bool_bad.ply"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_FALSE(test::fileExists(test::tempDir() + "/bool_bad.ply"));
}

TEST(Cli, CsgSceneOfPrimitivesAndImplicitsIsClosed) {
  const std::string scene = test::tempDir() + "/scene.json";
  test::writeFileBytes(scene, R"({"grid": {"cells": 60000}, "root": {"op": "difference", "children": [
                                 {"primitive": "box", "size": [2, 2, 2]},
                                 {"primitive": "sphere", "radius": 1.25},
                                 {"implicit": "x*x + y*y - 0.2", "bounds": [[-2, -2, -2], [2, 2, 2]]}]}})");
  const std::string out = test::tempDir() + "/scene.ply";
  const test::CliResult r = test::runMimesh({"csg", scene, "-o", out, "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  IndexedMesh result;
  ASSERT_TRUE(ooc::readMesh(out, result).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(result));
  EXPECT_TRUE(test::isFreeOfSelfIntersections(result));
  // A cube minus a sphere that bulges through its faces but not its edges leaves the cube's
  // frame: one component of genus 5 (the paper's Figure 5, B - A). The thin vertical hole
  // runs through the removed centre and changes nothing.
  const TopologyReport topo = analyzeTopology(result);
  EXPECT_EQ(topo.components, 1u);
  EXPECT_EQ(topo.genus, 5);
}

TEST(Cli, CsgSceneErrorsNameTheFileAndTheNode) {
  const std::string scene = test::tempDir() + "/bad_scene.json";
  test::writeFileBytes(scene, R"({"root": {"op": "union", "children": [{"primitive": "sphere", "radius": -1}]}})");
  const std::string out = test::tempDir() + "/bad_scene.ply";
  const test::CliResult r = test::runMimesh({"csg", scene, "-o", out});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(scene), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/root/children/0"), std::string::npos) << r.err;
  EXPECT_FALSE(test::fileExists(out));
}

// 64 separate spheres: four times the intercepts of one sphere on a grid of the same cell
// count, so a few million cells overflow the smallest spill buffer (4 MiB, 16 B per record).
IndexedMesh sphereLattice() {
  IndexedMesh all;
  for (int i = 0; i < 64; ++i)
    all = test::merge(all, test::icosphere({double(i % 4), double(i / 4 % 4), double(i / 16)}, 0.45, 3));
  return all;
}

// The smallest --max-ram, in MiB, with which `resample args...` runs: the budget message's
// suggestion, then bisection below it (the spill buffer gets what the budget leaves, so a
// budget at the edge spills the most; the estimate of the process's own RSS varies with the
// build, so no fixed figure would do).
int smallestBudgetMiB(const std::vector<std::string>& args) {
  auto runs = [&](int mib) {
    std::vector<std::string> a = args;
    a.insert(a.end(), {"--max-ram", std::to_string(mib) + "M"});
    const test::CliResult r = test::runMimesh(a);
    if (r.exit_code != 0) {
      EXPECT_NE(r.err.find("too small"), std::string::npos) << r.err;
    }
    return std::pair<bool, std::string>(r.exit_code == 0, r.err);
  };
  int lo = 1, hi = 1;  // lo fails, hi runs
  for (auto [ok, err] = runs(hi); !ok; std::tie(ok, err) = runs(hi)) {
    const size_t at = err.find("would work is about ");
    if (at == std::string::npos || lo >= 4096) return 0;
    lo = hi;
    hi = std::max(hi + 1, std::atoi(err.c_str() + at + 20));  // "33M"
  }
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    (runs(mid).first ? hi : lo) = mid;
  }
  return hi;
}

// Runs `args` at the smallest budget that works (smallestBudgetMiB), or 1 MiB above it when
// that is refused this time: the process part of the plan is measured at start and varies by a
// fraction of a MiB between runs. `budget` says which ran (0 when none was found).
test::CliResult runAtTheSmallestBudget(const std::vector<std::string>& args, int& budget) {
  budget = smallestBudgetMiB(args);
  test::CliResult r;
  for (int tries = 0; budget > 0 && tries < 2; ++tries, ++budget) {
    std::vector<std::string> a = args;
    a.insert(a.end(), {"--max-ram", std::to_string(budget) + "M"});
    r = test::runMimesh(a);
    if (r.exit_code == 0) break;
  }
  return r;
}

TEST(Cli, SpilledRunReportsTheSpillAndMatchesTheInMemoryRun) {
  MI_SKIP_UNDER_SANITIZER();  // it runs at the smallest budget found, an absolute memory figure
  const std::string input = test::writeTempMesh("lattice.ply", sphereLattice());
  const std::string dir = test::tempDir();
  const std::vector<std::string> common = {"resample", input, "--cells", "3000000", "--tmp-dir", dir, "-q"};
  auto withOutput = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> a = common;
    a.insert(a.end(), {"-o", dir + "/" + name + ".ply", "--json", dir + "/" + name + ".json"});
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  int budget = 0;
  const test::CliResult spilled = runAtTheSmallestBudget(withOutput("spilled", {"--slabs", "8"}), budget);
  ASSERT_GT(budget, 0);
  ASSERT_EQ(spilled.exit_code, 0) << spilled.err;
  const test::CliResult memory = test::runMimesh(withOutput("memory", {}));
  ASSERT_EQ(memory.exit_code, 0) << memory.err;

  const nlohmann::json s = nlohmann::json::parse(test::readFileBytes(dir + "/spilled.json"));
  EXPECT_EQ(s["grid"]["slabs"].get<int>(), 8);
  EXPECT_EQ(s["budget"]["max_ram_bytes"].get<uint64_t>(), uint64_t(budget) << 20);
  const nlohmann::json& spill = s["spill"];
  EXPECT_GT(spill["bytes"].get<uint64_t>(), 0u) << s.dump(2);
  EXPECT_GT(spill["files"].get<uint64_t>(), 0u);
  EXPECT_GT(spill["intercepts_spilled"].get<uint64_t>(), 0u);
  // Encoded frames are smaller than the 16-byte records they hold, and not implausibly so.
  EXPECT_GT(spill["compression_ratio"].get<double>(), 1.0);
  EXPECT_LT(spill["bytes_per_intercept"].get<double>(), 16.0);
  EXPECT_GT(spill["bytes_per_intercept"].get<double>(), 1.0);
  EXPECT_NEAR(spill["bytes_per_intercept"].get<double>() * spill["compression_ratio"].get<double>(), 16.0, 1e-9);
  const nlohmann::json m = nlohmann::json::parse(test::readFileBytes(dir + "/memory.json"));
  EXPECT_EQ(m["spill"]["files"].get<uint64_t>(), 0u);
  EXPECT_EQ(m["spill"]["bytes"].get<uint64_t>(), 0u);

  const std::string bytes = test::readFileBytes(dir + "/spilled.ply");
  ASSERT_FALSE(bytes.empty());
  EXPECT_TRUE(bytes == test::readFileBytes(dir + "/memory.ply")) << "spilled output differs from the in-memory run";
  IndexedMesh result;
  ASSERT_TRUE(ooc::readMesh(dir + "/spilled.ply", result).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(result));
  const TopologyReport topo = analyzeTopology(result);
  EXPECT_EQ(topo.components, 64);
  EXPECT_EQ(topo.euler, 2 * 64);
}

TEST(Cli, SpilledRunCarriesVertexColoursAndCountsThemInTheSpillFigures) {
  // Colours linear in the position: interpolation reproduces them up to the two roundings.
  auto colour = [](const Vec3d& p) { return std::array<double, 3>{60 + 40 * p.x, 60 + 40 * p.y, 60 + 50 * p.z}; };
  IndexedMesh lattice = sphereLattice();
  for (const char* c : {"red", "green", "blue"}) lattice.attributes.layout.add(c, AttributeType::kUint8);
  for (const Vec3d& p : lattice.positions)
    for (double c : colour(p)) lattice.attributes.values.push_back(uint8_t(std::lround(c)));
  const std::string input = test::writeTempMesh("coloured_lattice.ply", lattice);
  const std::string dir = test::tempDir();
  const std::vector<std::string> common = {"resample", input, "--cells", "3000000", "--tmp-dir", dir, "-q"};
  auto withOutput = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> a = common;
    a.insert(a.end(), {"-o", dir + "/" + name + ".ply", "--json", dir + "/" + name + ".json"});
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  int budget = 0;
  const test::CliResult spilled = runAtTheSmallestBudget(withOutput("spilled", {"--slabs", "8"}), budget);
  ASSERT_GT(budget, 0);
  ASSERT_EQ(spilled.exit_code, 0) << spilled.err;
  const test::CliResult memory = test::runMimesh(withOutput("memory", {"--threads", "1"}));
  ASSERT_EQ(memory.exit_code, 0) << memory.err;

  const nlohmann::json s = nlohmann::json::parse(test::readFileBytes(dir + "/spilled.json"));
  EXPECT_EQ(s["attributes"]["bytes_per_vertex"].get<uint32_t>(), 3u);
  const nlohmann::json& spill = s["spill"];
  EXPECT_GT(spill["intercepts_spilled"].get<uint64_t>(), 0u) << s.dump(2);
  // Records in RAM take 16 bytes plus their 3 attribute bytes.
  EXPECT_NEAR(spill["bytes_per_intercept"].get<double>() * spill["compression_ratio"].get<double>(), 19.0, 1e-9);
  const std::string bytes = test::readFileBytes(dir + "/spilled.ply");
  ASSERT_FALSE(bytes.empty());
  EXPECT_TRUE(bytes == test::readFileBytes(dir + "/memory.ply")) << "spilled output differs from the in-memory run";

  IndexedMesh result;
  ASSERT_TRUE(ooc::readMesh(dir + "/spilled.ply", result).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(result));
  ASSERT_TRUE(result.attributes.layout == lattice.attributes.layout);
  double worst = 0;
  for (size_t v = 0; v < result.positions.size(); ++v) {
    const auto expected = colour(result.positions[v]);
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(result.attributes.vertex(v)[c] - expected[size_t(c)]));
  }
  EXPECT_LE(worst, 2.0);
}

TEST(Cli, ReaderWarningsArePrintedAndReported) {
  // Trailing bytes after the last element: the mapped reader declines the file, the general
  // reader takes it with a warning.
  const std::string input = test::writeTempMesh("trailing.ply", test::icosphere({0, 0, 0}, 1, 3));
  {
    FILE* f = std::fopen(input.c_str(), "ab");
    std::fputs("trailing junk", f);
    std::fclose(f);
  }
  const std::string out = test::tempDir() + "/trailing_mi.ply", json = test::tempDir() + "/trailing.json";
  const test::CliResult r = test::runMimesh({"resample", input, "-o", out, "--cells", "20000", "--json", json});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string warning = input + ": 13 bytes after the last PLY element ignored";
  EXPECT_NE(r.err.find("  warning     " + warning), std::string::npos) << r.err;
  const nlohmann::json report = nlohmann::json::parse(test::readFileBytes(json));
  EXPECT_NE(std::find(report["warnings"].begin(), report["warnings"].end(), warning), report["warnings"].end());
  EXPECT_FALSE(report["budget"]["mapped_input"].get<bool>());
  const test::CliResult quiet = test::runMimesh({"resample", input, "-o", out, "--cells", "20000", "-q"});
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("warning"), std::string::npos) << quiet.err;
}

TEST(Cli, DefaultGridAimsAtAQuarterOfTheInput) {
  // 20,480 triangles: the default grid aims at 5,120 output triangles.
  const std::string input = test::writeTempMesh("default_grid.ply", test::icosphere({0, 0, 0}, 1, 5));
  const std::string out = test::tempDir() + "/default_grid_mi.ply", json = test::tempDir() + "/default_grid.json";
  const test::CliResult r = test::runMimesh({"resample", input, "-o", out, "--json", json});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = nlohmann::json::parse(test::readFileBytes(json));
  EXPECT_EQ(report["grid"]["aimed_output_triangles"].get<uint64_t>(), defaultOutputTriangles(20480));
  const double triangles = double(report["output_triangles"].get<uint64_t>());
  EXPECT_GT(triangles, 0.75 * 5120);
  EXPECT_LT(triangles, 1.25 * 5120);
  EXPECT_TRUE(report["warnings"].empty()) << report["warnings"].dump();
  IndexedMesh result;
  ASSERT_TRUE(ooc::readMesh(out, result).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(result));
  EXPECT_NE(r.err.find("20,480 -> "), std::string::npos) << r.err;
}

TEST(Cli, OutputLargerThanTheInputIsWarned) {
  const std::string input = test::writeTempMesh("grows.ply", test::icosphere({0, 0, 0}, 1, 1));
  const std::string out = test::tempDir() + "/grows_mi.ply", json = test::tempDir() + "/grows.json";
  const test::CliResult r = test::runMimesh({"resample", input, "-o", out, "--cells", "100000", "--json", json});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = nlohmann::json::parse(test::readFileBytes(json));
  ASSERT_EQ(report["warnings"].size(), 1u);
  EXPECT_NE(report["warnings"][0].get<std::string>().find("more triangles than the input"), std::string::npos);
  EXPECT_NE(r.err.find("  warning     the output has more triangles than the input"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace mi
