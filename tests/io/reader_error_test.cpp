// Readers on bad inputs: a kParseError naming the file and the place, never a crash or a hang.
#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "io_test_util.h"
#include "mi/ooc/mesh_reader.h"
#include "support/test_env.h"

namespace mi::test {
namespace {

/// Reads `bytes` as file `name`; expects kParseError whose message has the path and `where`
/// ("line 7", "byte 80") and, when given, `what`.
void expectParseError(const std::string& name, std::string_view bytes, const std::string& where,
                      const std::string& what = "") {
  const std::string path = writeTempFile(name, bytes);
  IndexedMesh mesh;
  const Status status = ooc::readMesh(path, mesh);
  ASSERT_FALSE(status.isOk()) << name;
  EXPECT_EQ(status.code(), StatusCode::kParseError) << status.toString();
  EXPECT_NE(status.message().find(path + ": " + where), std::string::npos) << status.message();
  EXPECT_NE(status.message().find(what), std::string::npos) << status.message();
  EXPECT_TRUE(mesh.positions.empty() && mesh.triangles.empty());
}

std::string asciiPlyHeader(const std::string& vertices, const std::string& faces) {
  return "ply\nformat ascii 1.0\nelement vertex " + vertices +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + faces +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string binaryTetraPly() {
  IndexedMesh tetra;
  tetra.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tetra.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return buildPly(tetra, {});
}

size_t plyBodyStart(const std::string& ply) { return ply.find("end_header\n") + 11; }

TEST(ReaderErrors, TruncatedBinaryPlyAtEveryLength) {
  const std::string ply = binaryTetraPly();
  for (size_t n = 0; n < ply.size(); ++n) {
    IndexedMesh mesh;
    const std::string path = writeTempFile("cut.ply", ply.substr(0, n));
    const Status status = ooc::readMesh(path, mesh);
    EXPECT_FALSE(status.isOk()) << "prefix of " << n << " bytes accepted";
    EXPECT_NE(status.message().find(path), std::string::npos) << status.message();
  }
}

TEST(ReaderErrors, TruncatedFilesOfEveryFormat) {
  const IndexedMesh cube = cubeMesh();
  const std::string ply = binaryTetraPly();
  expectParseError("cut_body.ply", ply.substr(0, ply.size() - 5), "byte ", "ends inside element 'face'");
  expectParseError("cut_header.ply", ply.substr(0, 40), "line ", "no end_header");
  PlyBuild ascii;
  ascii.format = "ascii";
  const std::string ascii_ply = buildPly(cube, ascii);
  expectParseError("cut_ascii.ply", ascii_ply.substr(0, ascii_ply.size() - 4), "line 30", "ends inside element");
  const std::string stl = buildStlAscii(cube, false, 1);
  expectParseError("cut.stl", stl.substr(0, stl.size() / 2 + 10), "line 44", "ends inside a facet");
  expectParseError("cut_between_facets.stl", stl.substr(0, stl.find("endsolid")), "line 86", "without 'endsolid'");
  const std::string stl_bin = buildStlBinary(cube, "x");
  expectParseError("cut_bin.stl", stl_bin.substr(0, stl_bin.size() - 1), "byte 80", "declares 12 triangles");
  expectParseError("cut.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n", "line 8", "1 of 2 faces");
  expectParseError("cut_vertices.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1", "line 2", "but only 15 bytes follow");
  expectParseError("cut_face.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1", "line 6", "lists 2 of its 3");
}

TEST(ReaderErrors, LyingCountsDoNotAllocate) {
  // Each count would need gigabytes if trusted; the check must come before any allocation.
  for (const char* count : {"2147483647", "2147483648", "4294967295"}) {
    std::string ply = binaryTetraPly();
    const size_t at = ply.find("element vertex 4");
    ply.replace(at, 16, std::string("element vertex ") + count);
    expectParseError("lying_vertices.ply", ply, "byte ", "declares " + std::string(count) + " items");
    std::string faces = binaryTetraPly();
    faces.replace(faces.find("element face 4"), 14, std::string("element face ") + count);
    expectParseError("lying_faces.ply", faces, "byte ", "declares " + std::string(count) + " items");
    expectParseError("lying_ascii.ply", asciiPlyHeader(count, "1") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line 10",
                     "declares");
    expectParseError("lying.off", std::string("OFF\n3 ") + count + " 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line 2",
                     "faces but only");
  }
  std::string stl = buildStlBinary(cubeMesh(), "x");
  const uint32_t huge = 0x7fffffffu;
  std::memcpy(stl.data() + 80, &huge, 4);
  expectParseError("lying.stl", stl, "byte 80", "declares 2147483647 triangles");
  // A list length beyond the remaining bytes.
  std::string list = binaryTetraPly();
  list[plyBodyStart(list) + 4 * 12] = static_cast<char>(250);
  expectParseError("lying_list.ply", list, "byte ", "ends inside element 'face'");
}

TEST(ReaderErrors, MoreVerticesThanUint32CanIndex) {
  expectParseError("too_many.ply", asciiPlyHeader("4294967296", "1") + "0 0 0\n", "line 3", "2^32-1");
  expectParseError("too_many.off", "OFF\n5000000000 1 0\n0 0 0\n", "line 2", "2^32-1");
}

TEST(ReaderErrors, WrongHeaders) {
  expectParseError("bad_format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "line 2",
                   "unknown PLY format");
  expectParseError("bad_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n", "line 4",
                   "unknown property type");
  expectParseError("no_z.ply",
                   "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n",
                   "line 3", "no 'z' property");
  expectParseError("float_list.ply",
                   asciiPlyHeader("3", "1").replace(asciiPlyHeader("3", "1").find("uchar int"), 9, "float int"),
                   "line 8", "not an integer type");
  expectParseError("bad.off", "OFF\nthree 1 0\n", "line 2", "vertex count");
}

TEST(ReaderErrors, NonFiniteCoordinates) {
  expectParseError("nan.ply", asciiPlyHeader("3", "1") + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "line 11", "non-finite");
  std::string ply = binaryTetraPly();
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(ply.data() + plyBodyStart(ply) + 12 * 2 + 4, &inf, 4);
  expectParseError("inf.ply", ply, "byte " + std::to_string(plyBodyStart(ply) + 24), "non-finite");
  expectParseError("inf.obj", "v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n", "line 2", "non-finite");
  expectParseError("nan.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 NaN 0\n3 0 1 2\n", "line 5", "non-finite");
  std::string stl = buildStlBinary(cubeMesh(), "x");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(stl.data() + 84 + 50 + 12 + 12, &nan, 4);
  expectParseError("nan.stl", stl, "byte 158", "non-finite");
  expectParseError("huge.stl", "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 1e39\n", "line 4", "non-finite");
}

TEST(ReaderErrors, NegativeAndOutOfRangeIndices) {
  expectParseError("range.ply",
                   asciiPlyHeader("8", "1") + "0 0 0\n0 0 0\n0 0 0\n0 0 0\n0 0 0\n0 0 0\n0 0 0\n0 0 0\n3 0 57 1\n",
                   "line 18", "face index 57 out of range (8 vertices)");
  std::string ply = binaryTetraPly();
  const int32_t minus_one = -1;
  const size_t index_at = plyBodyStart(ply) + 4 * 12 + 1 + 4;
  std::memcpy(ply.data() + index_at, &minus_one, 4);
  expectParseError("negative.ply", ply, "byte " + std::to_string(index_at), "face index -1 out of range");
  expectParseError("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 9\n", "line 5", "face index 9 out of range (3");
  expectParseError("relative.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\n", "line 3", "relative face index -3");
  expectParseError("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4", "index 0");
  expectParseError("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "line 6", "face index 3 out of range");
  expectParseError("negative.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "line 6", "face index -1");
}

TEST(ReaderErrors, FacesWithFewerThanThreeVertices) {
  expectParseError("short.ply", asciiPlyHeader("3", "2") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n2 0 1\n", "line 14",
                   "face with 2 vertices");
  expectParseError("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "line 3", "face with 2 vertices");
  expectParseError("short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1 0\n", "line 6", "face with 1 vertices");
  expectParseError("short.stl", "solid s\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n",
                   "line 6", "facet with 2 vertices");
}

TEST(ReaderErrors, MeshesWithoutTriangles) {
  for (const auto& [name, text] : std::initializer_list<std::pair<const char*, std::string>>{
           {"empty.ply", asciiPlyHeader("3", "0") + "0 0 0\n1 0 0\n0 1 0\n"},
           {"points.obj", "v 0 0 0\nv 1 0 0\n"},
           {"empty.off", "OFF\n0 0 0\n"},
           {"empty.stl", "solid nothing\nendsolid nothing\n"}}) {
    const std::string path = writeTempFile(name, text);
    IndexedMesh mesh;
    const Status status = ooc::readMesh(path, mesh);
    EXPECT_EQ(status.code(), StatusCode::kParseError) << name;
    EXPECT_EQ(status.message(), path + ": no triangles");
  }
}

TEST(ReaderErrors, BinaryGarbageInTextFormats) {
  std::string garbage = "\x89PNG\r\n\x1a\n";
  garbage += std::string("\x00\x01\xff\xfe\x07", 5);
  expectParseError("garbage.obj", "v 0 0 0\nv 1 0 0\n" + garbage, "line 3", "unknown OBJ statement");
  expectParseError("garbage.off", "OFF\n3 1 0\n0 0 0\n" + garbage + "\n1 0 0\n0 1 0\n3 0 1 2\n", "line 4",
                   "malformed vertex coordinate");
  expectParseError("garbage.stl", "solid x\nfacet normal 0 0 1\n" + garbage, "line 3", "unexpected");
  expectParseError("garbage_body.ply", asciiPlyHeader("3", "1") + "0 0 0\n" + garbage, "line 11", "malformed number");
  expectParseError("garbage_header.ply", "ply\nformat ascii 1.0\n" + garbage + "\nend_header\n", "line 3",
                   "unknown PLY header keyword");
}

TEST(ReaderErrors, UnknownOrEmptyFile) {
  expectParseError("noise.bin", std::string("\x01\x02\x03 not a mesh at all", 22), "byte 0", "unknown mesh format");
  expectParseError("empty.ply", "", "byte 0", "empty file");
  expectParseError("short.stl", "abc", "byte 3", "too short for a binary STL");
  IndexedMesh mesh;
  const std::string missing = tempDir() + "/does_not_exist.ply";
  const Status status = ooc::readMesh(missing, mesh);
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_NE(status.message().find(missing), std::string::npos);
}

TEST(ReaderErrors, CorruptCompressedData) {
  const std::string gz = gzipBytes(binaryTetraPly());
  expectParseError("cut.ply.gz", gz.substr(0, gz.size() / 2), "byte ", "gzip");
  std::string flipped = gz;
  flipped[flipped.size() / 2] ^= 0x55;
  expectParseError("flipped.ply.gz", flipped, "byte ", "gzip");
  const std::string zst = zstdBytes(binaryTetraPly());
  expectParseError("cut.ply.zst", zst.substr(0, zst.size() - 3), "byte ", "zstd");
}

}  // namespace
}  // namespace mi::test
