// Readers on valid inputs: every format and variant must give back the mesh it was built from.
#include <gtest/gtest.h>

#include <chrono>

#include "io_test_util.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/ooc/mesh_reader.h"
#include "support/test_env.h"

namespace mi::test {
namespace {

using ooc::MeshFormat;
using ooc::ReadReport;

TEST(PlyReader, BinaryLittleEndianFloat) {
  ReadReport report;
  const IndexedMesh cube = cubeMesh();
  expectSameMesh(readOk(writeTempFile("le.ply", buildPly(cube, {})), &report), cube);
  EXPECT_EQ(report.format, MeshFormat::kPly);
  EXPECT_EQ(report.variant, "binary_little_endian");
  EXPECT_EQ(report.polygons_triangulated, 0u);
}

TEST(PlyReader, EveryEncodingAndCoordinateType) {
  const IndexedMesh cube = cubeMesh();
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    for (const char* type : {"char", "uchar", "short", "ushort", "int", "uint", "float", "double", "int8", "uint8",
                             "int16", "uint16", "int32", "uint32", "float32", "float64"}) {
      SCOPED_TRACE(std::string(format) + " " + type);
      PlyBuild build;
      build.format = format;
      build.coord_type = type;
      ReadReport report;
      expectSameMesh(readOk(writeTempFile("types.ply", buildPly(cube, build)), &report), cube);
      EXPECT_EQ(report.variant, format);
    }
  }
}

TEST(PlyReader, IndexAndCountTypes) {
  const IndexedMesh cube = cubeMesh();
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    for (const char* count : {"uchar", "ushort", "int", "uint32"}) {
      for (const char* index : {"uchar", "uint16", "int32", "uint", "short"}) {
        SCOPED_TRACE(std::string(format) + " " + count + " " + index);
        PlyBuild build;
        build.format = format;
        build.count_type = count;
        build.index_type = index;
        build.index_name = "vertex_index";
        expectSameMesh(readOk(writeTempFile("index.ply", buildPly(cube, build))), cube);
      }
    }
  }
}

TEST(PlyReader, DoubleCoordinatesKeepFullPrecision) {
  IndexedMesh mesh = cubeMesh();
  mesh.positions[5] = {0.1, 1.0 / 3.0, 1e6 + 0.123456789};
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    PlyBuild build;
    build.format = format;
    build.coord_type = "double";
    expectSameMesh(readOk(writeTempFile("double.ply", buildPly(mesh, build))), mesh);
  }
}

TEST(PlyReader, ExtraPropertiesElementsAndQuads) {
  const IndexedMesh cube = cubeMesh();
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    SCOPED_TRACE(format);
    PlyBuild build;
    build.format = format;
    build.extras = true;
    build.quads = true;
    ReadReport report;
    expectSameMesh(readOk(writeTempFile("extras.ply", buildPly(cube, build)), &report), cube);
    EXPECT_EQ(report.polygons_triangulated, 6u);
  }
}

TEST(PlyReader, CrlfLineEndings) {
  const IndexedMesh cube = cubeMesh();
  for (const char* format : {"ascii", "binary_little_endian"}) {
    PlyBuild build;
    build.format = format;
    build.crlf = true;
    build.extras = true;
    expectSameMesh(readOk(writeTempFile("crlf.ply", buildPly(cube, build))), cube);
  }
}

TEST(PlyReader, HandWrittenFixture) {
  ReadReport report;
  const IndexedMesh mesh = readOk(fixturePath("tetra_colors.ply"), &report);
  EXPECT_EQ(report.variant, "ascii");
  ASSERT_EQ(mesh.positions.size(), 4u);
  EXPECT_EQ(mesh.positions[3], (Vec3d{0, 0, 1.5}));
  ASSERT_EQ(mesh.triangles.size(), 4u);
  EXPECT_EQ(mesh.triangles[3], (TriangleIndices{1, 2, 3}));
}

TEST(ObjReader, SlashFormsNegativeIndicesAndIgnoredStatements) {
  const std::string obj =
      "# cube\r\nmtllib cube.mtl\no cube\n"
      "v 0 0 0\nv 3 0 0 1\nv 3 3 0 0.5 0.5 0.5\nv 0 3 0\n"
      "vt 0 0\nvn 0 0 1\ng bottom\nusemtl red\ns off\n"
      "f 1 4 3 2\n"  // quads with every vertex syntax
      "v 0 0 3\nv 3 0 3\nv 3 3 3\nv 0 3 3\n"
      "f -4/1 -3/1 -2/1 -1/1\n"
      "f 1//1 2//1 6//1 5//1\n"
      "f 3/1/1 4/1/1 8/1/1 7/1/1\n"
      "f 2 3 7 6 # trailing comment\n"
      "f -8 -4 -1 -5\n"
      "l 1 2\np 3\n";
  ReadReport report;
  IndexedMesh cube = cubeMesh();
  expectSameMesh(readOk(writeTempFile("cube.obj", obj), &report), cube);
  EXPECT_EQ(report.format, MeshFormat::kObj);
  EXPECT_EQ(report.polygons_triangulated, 6u);
}

TEST(ObjReader, ForwardReferencedVertices) {
  const IndexedMesh mesh = readOk(writeTempFile("forward.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"));
  EXPECT_EQ(mesh.positions.size(), 3u);
  EXPECT_EQ(mesh.triangles.size(), 1u);
}

TEST(StlReader, AsciiLowerAndUpperCaseMultipleSolids) {
  const IndexedMesh cube = cubeMesh();
  for (bool upper : {false, true}) {
    for (int solids : {1, 3}) {
      ReadReport report;
      const IndexedMesh mesh = readOk(writeTempFile("ascii.stl", buildStlAscii(cube, upper, solids)), &report);
      EXPECT_EQ(report.format, MeshFormat::kStl);
      EXPECT_EQ(report.variant, "ascii");
      EXPECT_TRUE(report.warnings.empty());
      EXPECT_EQ(mesh.positions.size(), 8u) << "corners must be welded";
      expectSameSoup(mesh, cube);
    }
  }
}

TEST(StlReader, Binary) {
  const IndexedMesh cube = cubeMesh();
  ReadReport report;
  const IndexedMesh mesh = readOk(writeTempFile("binary.stl", buildStlBinary(cube, "made by a test")), &report);
  EXPECT_EQ(report.variant, "binary");
  EXPECT_EQ(mesh.positions.size(), 8u);
  expectSameSoup(mesh, cube);
}

TEST(StlReader, BinaryWhoseHeaderStartsWithSolid) {
  const IndexedMesh cube = cubeMesh();
  ReadReport report;
  const IndexedMesh mesh =
      readOk(writeTempFile("solid_header.stl", buildStlBinary(cube, "solid cube exported as binary")), &report);
  EXPECT_EQ(report.variant, "binary");
  expectSameSoup(mesh, cube);
}

TEST(StlReader, WeldsNegativeZeroWithZeroAndKeepsRepeatedCorners) {
  IndexedMesh soup;
  soup.positions = {{0, 0, 0}, {1, 0, 0}, {-0.0, 1, 0}, {0, 1, 0}, {1, 0, 0}};
  soup.triangles = {{0, 1, 2}, {3, 4, 4}};
  const IndexedMesh mesh = readOk(writeTempFile("weld.stl", buildStlBinary(soup, "")));
  EXPECT_EQ(mesh.positions.size(), 3u);
  ASSERT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.triangles[1], (TriangleIndices{2, 1, 1}));
}

TEST(OffReader, CommentsColoursAndVariants) {
  // Per-vertex and per-face colours, a comment inside the vertex list; the faces are kCubeQuads.
  const std::string vertices =
      "0 0 0 255 0 0\n3 0 0 0 255 0\n3 3 0\n0 3 0\n# a comment between vertices\n"
      "0 0 3\n3 0 3\n3 3 3\n0 3 3\n";
  const std::string faces_exact =
      "4 0 3 2 1 255 0 0\n4 4 5 6 7\n4 0 1 5 4 0.5 0.5 0.5 1\n4 2 3 7 6\n4 1 2 6 5\n4 0 4 7 3\n";
  const IndexedMesh cube = cubeMesh();
  struct Case {
    const char* header;
    const char* variant;
  };
  for (const Case& c : {Case{"OFF\n8 6 0\n", "OFF"}, Case{"# leading comment\n\nCOFF 8 6 12\n", "COFF"},
                        Case{"NOFF\n# counts on their own line\n8 6\n", "NOFF"}, Case{"STOFF\r\n8 6 0\r\n", "STOFF"}}) {
    SCOPED_TRACE(c.header);
    ReadReport report;
    expectSameMesh(readOk(writeTempFile("cube.off", c.header + vertices + faces_exact), &report), cube);
    EXPECT_EQ(report.format, MeshFormat::kOff);
    EXPECT_EQ(report.variant, c.variant);
    EXPECT_EQ(report.polygons_triangulated, 6u);
  }
}

TEST(OffReader, HomogeneousCoordinates) {
  const IndexedMesh mesh = readOk(writeTempFile("h.off", "4OFF\n3 1 0\n0 0 0 1\n2 0 0 2\n0 3 0 0.5\n3 0 1 2\n"));
  ASSERT_EQ(mesh.positions.size(), 3u);
  EXPECT_EQ(mesh.positions[1], (Vec3d{1, 0, 0}));
  EXPECT_EQ(mesh.positions[2], (Vec3d{0, 6, 0}));
}

TEST(CompressedInput, GzipAndZstdOfEveryFormat) {
  const IndexedMesh cube = cubeMesh();
  PlyBuild ascii;
  ascii.format = "ascii";
  for (const std::string& raw : {buildPly(cube, {}), buildPly(cube, ascii), buildStlBinary(cube, "solid x")}) {
    for (bool gz : {true, false}) {
      ReadReport report;
      const std::string path = writeTempFile(gz ? "mesh.ply.gz" : "mesh.zst", gz ? gzipBytes(raw) : zstdBytes(raw));
      const IndexedMesh mesh = readOk(path, &report);
      EXPECT_EQ(report.compression, gz ? "gzip" : "zstd");
      expectSameSoup(mesh, cube);
    }
  }
}

TEST(FormatDetection, ContentWinsOverExtension) {
  const IndexedMesh cube = cubeMesh();
  ReadReport report;
  expectSameMesh(readOk(writeTempFile("really_a_ply.obj", buildPly(cube, {})), &report), cube);
  EXPECT_EQ(report.format, MeshFormat::kPly);
  readOk(writeTempFile("really_stl.ply", buildStlAscii(cube, false, 1)), &report);
  EXPECT_EQ(report.format, MeshFormat::kStl);
}

TEST(TextReaders, LargeAsciiParsesQuickly) {
  // ~1M vertices of ascii PLY (~30 MB): a regression guard for the from_chars path.
  const size_t n = 1 << 20;
  std::string text = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(n) +
                     "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(n - 2) +
                     "\nproperty list uchar int vertex_indices\nend_header\n";
  text.reserve(48 * n);
  for (size_t i = 0; i < n; ++i) text += std::to_string(i * 0.001) + " 1.25 -3.5e-2\n";
  for (size_t i = 0; i + 2 < n; ++i)
    text += "3 " + std::to_string(i) + " " + std::to_string(i + 1) + " " + std::to_string(i + 2) + "\n";
  const std::string path = writeTempFile("large.ply", text);
  const auto start = std::chrono::steady_clock::now();
  const IndexedMesh mesh = readOk(path);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(mesh.positions.size(), n);
  EXPECT_EQ(mesh.triangles.size(), n - 2);
  EXPECT_LT(seconds, 5.0);
}

// The mapped reader takes any integer list type of an all-triangle face element, and float or
// double coordinates, and decodes the triangles the in-RAM reader gives.
TEST(MappedReader, IntegerFaceListTypesGiveTheInRamTriangles) {
  const IndexedMesh cube = cubeMesh();
  const std::pair<const char*, const char*> lists[] = {{"uchar", "int"},     {"uchar", "uint"}, {"int", "int"},
                                                       {"ushort", "ushort"}, {"char", "uchar"}, {"short", "uint"}};
  for (const char* coord : {"float", "double"})
    for (const auto& [count, index] : lists) {
      PlyBuild o;
      o.coord_type = coord;
      o.count_type = count;
      o.index_type = index;
      const std::string path = writeTempFile("list.ply", buildPly(cube, o));
      std::unique_ptr<ooc::MappedMesh> mapped;
      const Status status = ooc::MappedMesh::open(path, mapped);
      ASSERT_TRUE(status.isOk()) << count << " " << index << ": " << status.toString();
      const IndexedMesh in_ram = readOk(path);
      ASSERT_EQ(mapped->triangleCount(), in_ram.triangles.size());
      for (size_t f = 0; f < in_ram.triangles.size(); ++f) {
        Triangle t;
        mapped->triangles(f, 1, &t);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(t[c], in_ram.positions[in_ram.triangles[f][c]]) << count << " " << index;
      }
      EXPECT_TRUE(mapped->status().isOk());
    }
}

// One header parser: a malformed header line gets the same message, naming its line, from the
// mapped reader and from the in-RAM reader.
TEST(MappedReader, HeaderErrorNamesTheLineInBothReaders) {
  std::string ply = buildPly(cubeMesh(), {});
  const size_t at = ply.find("property float y");
  ply.replace(at, 16, "property flaot y");
  const std::string path = writeTempFile("bad_header.ply", ply);
  std::unique_ptr<ooc::MappedMesh> mapped;
  const Status from_map = ooc::MappedMesh::open(path, mapped);
  IndexedMesh mesh;
  const Status from_ram = ooc::readMesh(path, mesh);
  EXPECT_EQ(from_map.code(), StatusCode::kParseError) << from_map.toString();
  EXPECT_NE(from_map.message().find(path + ": line 6: unknown property type 'flaot'"), std::string::npos)
      << from_map.message();
  EXPECT_EQ(from_map.toString(), from_ram.toString());
}

}  // namespace
}  // namespace mi::test
