// Helpers shared by the mesh reader/writer tests: known meshes, file builders, comparisons.
#pragma once

#include <string>
#include <string_view>

#include "mi/ooc/mesh_reader.h"
#include "mi/types.h"

namespace mi::test {

/// Axis-aligned cube [0,3]^3 (8 vertices); its 6 faces as quads and as the fan triangles
/// (v0, vi, vi+1) the readers produce from them.
IndexedMesh cubeMesh();
extern const uint32_t kCubeQuads[6][4];

/// Writes `bytes` to a fresh file `name` in the test's temporary directory; returns its path.
std::string writeTempFile(const std::string& name, std::string_view bytes);
std::string readFile(const std::string& path);

std::string gzipBytes(std::string_view bytes);
std::string zstdBytes(std::string_view bytes);

/// Options for building a PLY file from a mesh in the test (every reader variant from one mesh).
struct PlyBuild {
  std::string format = "binary_little_endian";
  std::string coord_type = "float";
  std::string count_type = "uchar";
  std::string index_type = "int";
  std::string index_name = "vertex_indices";
  bool extras = false;  ///< extra vertex/face properties, list properties and an extra element
  bool quads = false;   ///< write kCubeQuads instead of triangles (mesh must be cubeMesh())
  bool crlf = false;
};
std::string buildPly(const IndexedMesh& mesh, const PlyBuild& options);

/// Ascii STL of `mesh`; `solids` > 1 splits the triangles into that many named solids.
std::string buildStlAscii(const IndexedMesh& mesh, bool upper_case, int solids);
/// Binary STL of `mesh` with the given 80-byte header text.
std::string buildStlBinary(const IndexedMesh& mesh, std::string header);

/// Reads `path`, failing the test with the Status message when it is not OK.
IndexedMesh readOk(const std::string& path, ooc::ReadReport* report = nullptr);

/// Same positions (exactly) and same triangles.
void expectSameMesh(const IndexedMesh& actual, const IndexedMesh& expected);
/// Same triangles corner by corner, by position: for readers that renumber vertices (STL).
void expectSameSoup(const IndexedMesh& actual, const IndexedMesh& expected);

}  // namespace mi::test
