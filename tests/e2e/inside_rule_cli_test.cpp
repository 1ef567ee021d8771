// mimesh resample --inside: evenodd ignores face orientation, so a closed mesh whose faces
// were flipped at random comes out exactly as the clean mesh does; bad values fail cleanly.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_run.h"
#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "support/defect_meshes.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

IndexedMesh cleanTorus() { return test::torus({0, 0, 0}, 2.0, 0.7, 96, 48); }

test::CliResult resample(const std::string& input, const std::string& out, const std::string& rule,
                         const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"resample", input, "-o", out, "--cells", "30000", "-q", "--inside", rule};
  args.insert(args.end(), extra.begin(), extra.end());
  return test::runMimesh(args);
}

TEST(InsideRuleCli, EvenOddGivesTheCleanOutputForRandomlyFlippedFaces) {
  const std::string clean = test::writeTempMesh("inside_clean.ply", cleanTorus());
  const std::string flipped = test::writeTempMesh("inside_flipped.ply", test::flipRandomFaces(cleanTorus(), 7));
  const std::string clean_out = test::tempDir() + "/inside_clean_mi.ply";
  const std::string flipped_out = test::tempDir() + "/inside_flipped_mi.ply";
  const std::string json = test::tempDir() + "/inside_flipped.json";
  test::CliResult r = resample(clean, clean_out, "nonzero");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = resample(flipped, flipped_out, "evenodd", {"--json", json, "--slabs", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::readFileBytes(flipped_out), test::readFileBytes(clean_out));
  IndexedMesh out;
  ASSERT_TRUE(ooc::readMesh(flipped_out, out).isOk());
  const TopologyReport t = analyzeTopology(out);
  EXPECT_TRUE(t.closed && t.manifold && t.oriented);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.genus, 1);
  EXPECT_GT(enclosedVolume(out), 0);
  const nlohmann::json report = nlohmann::json::parse(test::readFileBytes(json));
  EXPECT_EQ(report["inside"].get<std::string>(), "evenodd");
}

TEST(InsideRuleCli, NonZeroStillGivesAClosedManifoldOutputForFlippedFaces) {
  const std::string flipped = test::writeTempMesh("inside_flipped_nz.ply", test::flipRandomFaces(cleanTorus(), 7));
  const std::string out_path = test::tempDir() + "/inside_flipped_nz_mi.ply";
  const test::CliResult r = resample(flipped, out_path, "nonzero");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  IndexedMesh out;
  ASSERT_TRUE(ooc::readMesh(out_path, out).isOk());
  const TopologyReport t = analyzeTopology(out);
  EXPECT_TRUE(t.closed && t.manifold && t.oriented);
}

TEST(InsideRuleCli, UnknownRuleOrPyramidWithEvenOddFailsWithoutOutput) {
  const std::string input = test::writeTempMesh("inside_bad.ply", cleanTorus());
  const std::string out = test::tempDir() + "/inside_bad_mi.ply";
  std::remove(out.c_str());
  test::CliResult r = resample(input, out, "winding");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--inside"), std::string::npos) << r.err;
  EXPECT_FALSE(test::fileExists(out));
  r = resample(input, out, "evenodd", {"--lods", "2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--lods"), std::string::npos) << r.err;
  EXPECT_FALSE(test::fileExists(out));
}

}  // namespace
}  // namespace mi
