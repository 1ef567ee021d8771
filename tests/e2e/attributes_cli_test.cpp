// `mimesh resample` with vertex attributes: --attributes none gives the bytes of an input
// without them, and the output PLY keeps the input's property names and types.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace mi
