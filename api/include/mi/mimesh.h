// mimesh: resample triangle meshes with Marching Intersections (Rocchini, Cignoni, Montani,
// Pingi, Scopigno 2001) into watertight, 2-manifold, outward-oriented meshes whose vertices
// lie on the input surface. This header is the whole public API of the library:
//
//   mi::ResampleOptions options;          // defaults are those of `mimesh resample`
//   options.cells = 1e6;
//   mi::Status s = mi::resampleFile("scan.ply", "out.ply", options);   // any size, under max_ram
//
//   mi::Mesh out;                         // or from arrays you own (float/double, any index type)
//   s = mi::resample(mi::meshRef(xyz, vertex_count, indices, index_count), options, out);
//
// Every function returns a Status (mi/status.h) and never throws; the output bytes depend only
// on the input and the grid, never on the thread count or the RAM budget. Link mimesh::mimesh
// (CMake: find_package(mimesh CONFIG)) or `pkg-config --libs mimesh`.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "mi/status.h"
#include "mi/version.h"

namespace mi {

/// The library's version, MIMESH_VERSION of the build it was compiled in.
const char* libraryVersion();

/// Parses a byte size, for ResampleOptions::max_ram_bytes, by the one rule of `mimesh --max-ram`
/// and the Python module's max_ram: a decimal number (fractions allowed) with an optional binary
/// suffix K, M, G or T (powers of 1024, case-insensitive, an optional trailing B or iB), e.g.
/// "256M", "1.5G", "65536". kInvalidArgument quoting `text` for anything else, for zero, and for
/// sizes of 2^63 bytes or more.
Status parseByteSize(std::string_view text, uint64_t& bytes);

/// Which parts of a grid line are inside: kNonZero merges overlapping sheets; kEvenOdd ignores
/// face orientation, for inputs whose orientation cannot be trusted.
enum class Inside : uint8_t { kNonZero, kEvenOdd };

/// Where a run is, for a progress display.
struct Progress {
  const char* stage = "";  ///< "read", "scan", "plan", "discretize", "reconstruct", "write", ...
  double fraction = -1;    ///< done share of the stage in [0, 1]; -1 when the stage has no measure
};

/// What a run does. Defaults are those of the command line.
struct ResampleOptions {
  // The grid (exactly one sizing: cell_size if > 0, else resolution if > 0, else cells).
  double cells = 100000;  ///< about this many virtual cells over the bounding box (the paper's measure)
  double cell_size = 0;   ///< > 0: the cell edge, in input units
  double resolution = 0;  ///< > 0: cells along the longest axis of the bounding box
  std::array<double, 3> grid_shift{0, 0, 0};  ///< moves the grid by -shift cells, each in [0, 1)

  Inside inside = Inside::kNonZero;  ///< the inside rule along grid lines

  /// resampleFile: RAM of the whole process, mapped input pages included; beyond what the slabs
  /// need, intercepts spill to compressed files in tmp_dir. 0: half the available memory.
  /// In-memory runs keep everything in RAM and ignore it.
  uint64_t max_ram_bytes = 0;
  std::string tmp_dir;  ///< spill folder; empty: $TMPDIR, else /tmp
  int threads = 0;      ///< worker threads; 0: every core

  /// Called on the calling thread about twenty times a second while the run goes (the run
  /// itself then goes on a worker thread); may be empty.
  std::function<void(const Progress&)> progress;
  /// Set to true from any thread (or from `progress`) to stop the run: within one poll (50 ms)
  /// and one batch of work it returns kCancelled, with no output file and no spill file left
  /// (an `out` mesh is then unspecified). May be null.
  const std::atomic<bool>* cancel = nullptr;
};

/// Figures of one run.
struct ResampleReport {
  uint64_t input_triangles = 0;
  std::array<int32_t, 3> cells{0, 0, 0};  ///< grid cells per axis (padding included)
  double cell_size = 0;
  int slabs = 0;
  uint64_t intercepts_found = 0, intercepts_kept = 0;  ///< before and after removal of discordant pairs
  uint64_t noncanonical_cells = 0;  ///< cells fitting no Marching-Cubes case, repaired by the hole closer
  uint64_t output_vertices = 0, output_triangles = 0;
  uint64_t spilled_bytes = 0;         ///< compressed intercepts written to disk (0: all in RAM)
  std::vector<std::string> warnings;  ///< non-fatal findings of the reader
};

/// A mesh owned by the library's caller: xyz triples (3 * vertex count doubles) and index triples,
/// counter-clockwise seen from outside.
struct Mesh {
  std::vector<double> vertices;
  std::vector<uint32_t> indices;
  size_t vertexCount() const { return vertices.size() / 3; }
  size_t triangleCount() const { return indices.size() / 3; }
};

/// A read-only view of the caller's arrays, in place: vertex v is at bytes
/// vertices + v * vertex_stride (three float or double), triangle t is indices[3t .. 3t+2] of
/// any integer type. Make one with meshRef(). Nothing is copied.
struct MeshRef {
  enum class Scalar : uint8_t { kFloat, kDouble, kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64 };
  const void* vertices = nullptr;
  Scalar vertex_type = Scalar::kDouble;
  size_t vertex_count = 0;
  size_t vertex_stride = 0;  ///< bytes from one vertex to the next; 0: three scalars
  const void* indices = nullptr;
  Scalar index_type = Scalar::kUInt32;
  size_t index_count = 0;  ///< 3 per triangle
};

template <class T>
constexpr MeshRef::Scalar meshScalar() {
  using S = MeshRef::Scalar;
  if constexpr (std::is_same_v<T, float>) return S::kFloat;
  else if constexpr (std::is_same_v<T, double>) return S::kDouble;
  else {
    static_assert(std::is_integral_v<T> && !std::is_same_v<T, bool>, "indices are integers");
    constexpr bool s = std::is_signed_v<T>;
    if constexpr (sizeof(T) == 1) return s ? S::kInt8 : S::kUInt8;
    else if constexpr (sizeof(T) == 2) return s ? S::kInt16 : S::kUInt16;
    else if constexpr (sizeof(T) == 4) return s ? S::kInt32 : S::kUInt32;
    else return s ? S::kInt64 : S::kUInt64;
  }
}

/// A view of `vertex_count` xyz triples of Real (float or double) and `index_count` indices.
template <class Real, class Index>
MeshRef meshRef(const Real* vertices, size_t vertex_count, const Index* indices, size_t index_count) {
  static_assert(std::is_floating_point_v<Real> && sizeof(Real) <= 8, "vertices are float or double");
  return {vertices, meshScalar<Real>(), vertex_count, 3 * sizeof(Real), indices, meshScalar<Index>(), index_count};
}

inline MeshRef meshRef(const Mesh& m) {
  return meshRef(m.vertices.data(), m.vertexCount(), m.indices.data(), m.indices.size());
}

/// Resamples the mesh file `input` (PLY, OBJ, STL, OFF; .gz/.zst) into `output` (.ply binary,
/// .obj, .stl, from the extension) within options.max_ram_bytes. `output` appears complete or
/// not at all. Failures: kInvalidArgument (options, output extension), kIoError/kParseError
/// naming the file and the byte offset or line, kBudgetExceeded up front with the smallest
/// budget that would work, kNoSpace, kCorruption (spill file), kCancelled.
Status resampleFile(const std::string& input, const std::string& output, const ResampleOptions& options = {},
                    ResampleReport* report = nullptr);

/// Resamples a mesh in RAM into `out` (which is overwritten). Failures: kInvalidArgument for an
/// index count that is not a multiple of 3, an index out of range (naming the triangle), a
/// non-finite coordinate, an empty input or bad options; kCancelled.
Status resample(const MeshRef& input, const ResampleOptions& options, Mesh& out, ResampleReport* report = nullptr);

/// Level-of-detail pyramid from one discretization: out[L] is the resampling on a grid 2^L
/// times coarser per axis than options' grid (out[0] equals resample()), for L < levels, and
/// each is byte-identical to a separate run on its grid. 1 <= levels <= 8. Uses kNonZero.
Status resampleLods(const MeshRef& input, int levels, const ResampleOptions& options, std::vector<Mesh>& out);

/// Reads a mesh file into RAM (formats as resampleFile); polygons are fanned into triangles.
Status readMesh(const std::string& path, Mesh& out, std::vector<std::string>* warnings = nullptr);
/// Writes `mesh` to `path` (format from the extension), complete or not at all.
Status writeMesh(const std::string& path, const MeshRef& mesh);

/// A solid for constructive solid geometry, as a value: primitives, meshes you own and
/// boolean combinations of them, placed by transforms. Meshing it (meshSolid) intersects the
/// grid lines with each leaf exactly and combines the intercepts line by line, so the result
/// is closed and manifold and its vertices lie on the leaves' surfaces.
class Solid {
 public:
  static Solid sphere(const std::array<double, 3>& center, double radius);
  static Solid box(const std::array<double, 3>& min, const std::array<double, 3>& max);
  static Solid cylinder(double radius, double height);         ///< axis z, centered on the origin
  static Solid cone(double radius, double height);             ///< base disc at z = 0, apex at z = height
  static Solid torus(double major, double minor);              ///< around the z axis
  static Solid ellipsoid(const std::array<double, 3>& radii);  ///< centered on the origin
  /// The implicit surface f(x, y, z) < 0 (syntax of docs/csg.md). Unbounded: intersect it with
  /// a bounded solid before meshing.
  static Solid implicit(const std::string& expression);
  /// A closed, outward mesh (copied).
  static Solid mesh(const MeshRef& mesh);

  Solid translated(const std::array<double, 3>& offset) const;
  Solid rotated(const std::array<double, 3>& axis, double degrees) const;
  Solid scaled(const std::array<double, 3>& factors) const;

  friend Solid operator|(const Solid& a, const Solid& b);  ///< union
  friend Solid operator&(const Solid& a, const Solid& b);  ///< intersection
  friend Solid operator-(const Solid& a, const Solid& b);  ///< difference
  friend Solid operator^(const Solid& a, const Solid& b);  ///< symmetric difference

  struct Node;  ///< the tree, in the implementation (nodes are shared, never changed)
  const Node& node() const { return *node_; }

 private:
  explicit Solid(std::shared_ptr<const Node> node) : node_(std::move(node)) {}
  static Solid combined(int op, const Solid& a, const Solid& b);  ///< op: a BoolOp
  std::shared_ptr<const Node> node_;
};

/// Meshes `solid` on the grid of `options` (over the solid's bounds) into `out`; mesh leaves are
/// sealed with kNonZero. Failures: kInvalidArgument for bad parameters (a non-positive radius, a
/// singular transform, an expression that does not parse; the message names the node by its
/// path from the root, e.g. "solid/1/0"), an unbounded or empty solid, bad options; kCancelled.
Status meshSolid(const Solid& solid, const ResampleOptions& options, Mesh& out, ResampleReport* report = nullptr);

}  // namespace mi
