// `mimesh resample` with vertex attributes: --attributes none gives the bytes of an input
// without them, the output PLY keeps the input's property names and types, and a simplified
// output keeps them too.
#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include "cli_run.h"
#include "mi/ooc/mesh_reader.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

IndexedMesh withAttributes(IndexedMesh mesh) {
  mesh.attributes.layout.add("red", AttributeType::kUint8);
  mesh.attributes.layout.add("green", AttributeType::kUint8);
  mesh.attributes.layout.add("blue", AttributeType::kUint8);
  mesh.attributes.layout.add("confidence", AttributeType::kFloat32);
  for (const Vec3d& p : mesh.positions) {
    std::vector<uint8_t> v(mesh.attributes.layout.stride());
    const auto& props = mesh.attributes.layout.properties();
    for (int c = 0; c < 3; ++c) storeAttributeValue(props[size_t(c)], 127.5 + 127 * p[c], v.data());
    storeAttributeValue(props[3], 0.5 + 0.25 * p.x, v.data());
    mesh.attributes.values.insert(mesh.attributes.values.end(), v.begin(), v.end());
  }
  return mesh;
}

TEST(AttributesCli, NoneGivesTheBytesOfTheInputWithoutAttributes) {
  const IndexedMesh plain = test::torus({0, 0, 0}, 1.0, 0.35, 64, 32);
  const std::string with = test::writeTempMesh("with.ply", withAttributes(plain));
  const std::string without = test::writeTempMesh("without.ply", plain);
  const std::string dir = test::tempDir();
  const test::CliResult a =
      test::runMimesh({"resample", with, "-o", dir + "/none.ply", "--attributes", "none", "--cells", "2e5", "-q"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const test::CliResult b = test::runMimesh({"resample", without, "-o", dir + "/plain.ply", "--cells", "2e5", "-q"});
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const std::string bytes = test::readFileBytes(dir + "/none.ply");
  ASSERT_FALSE(bytes.empty());
  EXPECT_TRUE(bytes == test::readFileBytes(dir + "/plain.ply"));
}

TEST(AttributesCli, OutputKeepsNamesAndTypesAndTheSelection) {
  const IndexedMesh input = withAttributes(test::torus({0, 0, 0}, 1.0, 0.35, 64, 32));
  const std::string path = test::writeTempMesh("attributed.ply", input);
  const std::string dir = test::tempDir();
  const test::CliResult all = test::runMimesh({"resample", path, "-o", dir + "/all.ply", "--cells", "1e5", "-q"});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  const std::string bytes = test::readFileBytes(dir + "/all.ply");
  const std::string header = bytes.substr(0, bytes.find("end_header"));
  EXPECT_NE(header.find("property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float confidence\n"),
            std::string::npos)
      << header;
  IndexedMesh out;
  ASSERT_TRUE(ooc::readMesh(dir + "/all.ply", out).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(out));
  EXPECT_TRUE(out.attributes.layout == input.attributes.layout);

  const test::CliResult some = test::runMimesh(
      {"resample", path, "-o", dir + "/some.ply", "--attributes", "confidence,red", "--cells", "1e5", "-q"});
  ASSERT_EQ(some.exit_code, 0) << some.err;
  IndexedMesh kept;
  ASSERT_TRUE(ooc::readMesh(dir + "/some.ply", kept).isOk());
  ASSERT_EQ(kept.attributes.layout.properties().size(), 2u);
  EXPECT_EQ(kept.attributes.layout.properties()[0].name, "red");
  EXPECT_EQ(kept.attributes.layout.properties()[1].name, "confidence");
  EXPECT_EQ(kept.positions.size(), out.positions.size());

  const test::CliResult unknown =
      test::runMimesh({"resample", path, "-o", dir + "/bad.ply", "--attributes", "quality", "--cells", "1e5", "-q"});
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.err.find("quality"), std::string::npos) << unknown.err;
  EXPECT_FALSE(test::fileExists(dir + "/bad.ply"));
}

// The simplifier only picks among MI's output vertices, so each vertex of a simplified output
// must carry the attribute bytes of the vertex at its position in the unsimplified output.
TEST(AttributesCli, TargetFacesKeepsEachVertexsAttributes) {
  const IndexedMesh input = withAttributes(test::torus({0, 0, 0}, 1.0, 0.35, 64, 32));
  const std::string path = test::writeTempMesh("attributed.ply", input);
  const std::string dir = test::tempDir();
  const test::CliResult full = test::runMimesh({"resample", path, "-o", dir + "/full.ply", "--cells", "1e5", "-q"});
  ASSERT_EQ(full.exit_code, 0) << full.err;
  const test::CliResult simplified = test::runMimesh(
      {"resample", path, "-o", dir + "/simplified.ply", "--cells", "1e5", "--target-faces", "2000", "-q"});
  ASSERT_EQ(simplified.exit_code, 0) << simplified.err;
  IndexedMesh all, out;
  ASSERT_TRUE(ooc::readMesh(dir + "/full.ply", all).isOk());
  ASSERT_TRUE(ooc::readMesh(dir + "/simplified.ply", out).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(out));
  ASSERT_LE(double(out.triangles.size()), 1.05 * 2000);
  ASSERT_LT(out.triangles.size(), all.triangles.size() / 4);
  ASSERT_TRUE(out.attributes.layout == input.attributes.layout);
  const size_t stride = all.attributes.layout.stride();
  auto key = [](const Vec3d& p) { return std::array<double, 3>{p.x, p.y, p.z}; };
  std::map<std::array<double, 3>, size_t> at;
  for (size_t v = 0; v < all.positions.size(); ++v) at.emplace(key(all.positions[v]), v);
  size_t matched = 0;
  for (size_t v = 0; v < out.positions.size(); ++v) {
    const auto it = at.find(key(out.positions[v]));
    ASSERT_NE(it, at.end()) << "vertex " << v << " is not a vertex of the unsimplified output";
    EXPECT_EQ(std::memcmp(out.attributes.vertex(v), all.attributes.vertex(it->second), stride), 0) << "vertex " << v;
    ++matched;
  }
  EXPECT_EQ(matched, out.positions.size());
}

}  // namespace
}  // namespace mi
