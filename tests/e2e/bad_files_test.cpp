// `mimesh resample` on every class of bad input file: a non-zero exit, a message naming the
// file and the line or byte, no output file, and never a crash or a hang. Harmless defects
// (zero-area faces, duplicate vertices) are accepted.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "cli_run.h"
#include "support/test_env.h"

namespace mi::test {
namespace {

struct BadFile {
  std::string name;  ///< file name, extension included
  std::string content;
  std::string where;  ///< "line N" or "byte N" expected in the message
};

std::string binaryPlyHeader(const std::string& vertex_count, const std::string& face_count) {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + vertex_count +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + face_count +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string floats(std::initializer_list<float> values) {
  std::string s;
  for (float v : values) s.append(reinterpret_cast<const char*>(&v), sizeof v);
  return s;
}

std::string binaryStl(uint32_t count, size_t actual) {
  std::string s(80, ' ');
  s.append(reinterpret_cast<const char*>(&count), 4);
  s.append(actual * 50, '\0');
  return s;
}

const char* kTetraObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

std::vector<BadFile> badFiles() {
  const std::string tetra_vertices = floats({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1});
  return {
      {"truncated.ply", binaryPlyHeader("4", "4") + tetra_vertices.substr(0, 30), "byte"},
      {"truncated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2", "line 4"},
      {"lying_header.ply",
       "ply\nformat ascii 1.0\nelement vertex 1000000\nproperty float x\nproperty float y\n"
       "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
       "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
       "line"},
      {"wrong_format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "line 2"},
      {"count_exceeds_file.ply", binaryPlyHeader("4000000000", "1") + tetra_vertices, "byte"},
      {"count_exceeds_file.stl", binaryStl(1000000, 2), "byte"},
      {"count_exceeds_file.off", "OFF\n1000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line"},
      {"nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2"},
      {"inf.ply",
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n",
       "line 11"},
      {"negative_index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "line 6"},
      {"out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "line 4"},
      {"two_vertex_face.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "line 6"},
      {"empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nelement face 0\nend_header\n", ""},
      {"empty.obj", "", ""},
      {"faces_near_2_31.ply", binaryPlyHeader("4", "2147483648") + tetra_vertices, ""},
      {"faces_beyond_2_32.ply", binaryPlyHeader("4", "4294967296") + tetra_vertices, ""},
      {"garbage.obj", std::string("v 0 0 0\n\x00\xff\xfe\x01garbage\x7f\n", 22), "line 2"},
      {"garbage.off", "OFF\n3 1 0\n" + std::string("\x89PNG\r\n\x1a\n", 8) + std::string(200, '\xee'), "line 3"},
  };
}

class BadFileCase : public ::testing::TestWithParam<BadFile> {};

TEST_P(BadFileCase, FailsCleanlyNamingTheFileAndPlace) {
  const BadFile& bad = GetParam();
  const std::string dir = tempDir();
  const std::string input = dir + "/" + bad.name, output = dir + "/" + bad.name + ".out.ply";
  std::ofstream(input, std::ios::binary) << bad.content;
  const CliResult r = runMimesh({"resample", input, "-o", output, "--cells", "1000", "-q"});
  EXPECT_NE(r.exit_code, 0) << r.err;
  EXPECT_LT(r.exit_code, 128) << "killed by a signal: " << r.err;
  EXPECT_NE(r.err.find(input), std::string::npos) << r.err;
  if (!bad.where.empty()) {
    EXPECT_NE(r.err.find(": " + bad.where), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fileExists(output));
}

INSTANTIATE_TEST_SUITE_P(Classes, BadFileCase, ::testing::ValuesIn(badFiles()), [](const auto& info) {
  std::string id = info.param.name;
  for (char& c : id)
    if (c == '.') c = '_';
  return id;
});

TEST(HarmlessDefects, ZeroAreaFacesAndDuplicateVerticesAreAccepted) {
  const std::string dir = tempDir();
  const std::string input = dir + "/harmless.obj", output = dir + "/harmless.out.ply";
  // The tetrahedron, a zero-area face, and a duplicate of vertex 1 used by one face.
  std::ofstream(input) << kTetraObj << "f 1 1 2\nv 0 0 0\nf 5 3 2\n";
  const CliResult r = runMimesh({"resample", input, "-o", output, "--cells", "1000", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fileExists(output));
}

}  // namespace
}  // namespace mi::test
