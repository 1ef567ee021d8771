// Writing meshes to PLY, OBJ and STL files without holding them in RAM.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "mi/cancel.h"
#include "mi/mesh_sink.h"
#include "mi/ooc/output_file.h"
#include "mi/status.h"
#include "mi/types.h"

namespace mi::ooc {

enum class OutputFormat {
  kPlyBinary,  ///< binary little-endian PLY; float coordinates unless they would move (see finish())
  kPlyAscii,   ///< ascii PLY with double coordinates
  kObj,        ///< Wavefront OBJ, `v` and `f` lines only
  kStl,        ///< binary STL (float32 corners, normals from the float corners)
};

/// Picks the format from the extension, case-insensitively: .ply -> kPlyBinary, .obj, .stl.
/// Fails with kInvalidArgument naming `path` for any other extension.
Status outputFormatFromPath(const std::string& path, OutputFormat& out);

/// A MeshSink that streams to a mesh file and never holds the whole mesh in RAM.
///
/// Vertices and triangles go to temporary part files next to the destination (under $TMPDIR
/// when the destination is written in place); the file is assembled through an OutputFile
/// (output_file.h): at "<path>.tmp-<pid>", renamed onto `path` when complete, so `path` only
/// ever appears complete, or in place for standard output ("-"), a FIFO or a device. A
/// symbolic link is written through to its target. If the writer is destroyed before
/// finish() (or commit()) succeeds, every temporary file is removed and `path` is left
/// untouched. The bytes written are a pure function of the calls made.
///
/// Vertex attributes (setAttributeLayout) are written to PLY with their names and types, after
/// x, y, z; OBJ keeps colours only (red, green, blue as "v x y z r g b" in [0, 1]); STL none.
///
/// Errors are sticky: after one call fails, every later call returns the same Status.
/// kIoError or kNoSpace (disk full) name the file concerned; kInvalidArgument reports a
/// non-finite vertex or a triangle referencing a vertex not yet added. Not thread-safe.
class MeshFileWriter final : public MeshSink {
 public:
  /// Also removes the temporary files that writers of processes no longer alive left in the
  /// destination's directory (stale_temporaries.h). finish() fails with kCancelled once
  /// `cancel` (may be null; must outlive the writer) is requested, checked per record written.
  static Status open(const std::string& path, OutputFormat format, std::unique_ptr<MeshFileWriter>& out,
                     const CancelToken* cancel = nullptr);

  MeshFileWriter(const MeshFileWriter&) = delete;
  MeshFileWriter& operator=(const MeshFileWriter&) = delete;
  ~MeshFileWriter() override;  ///< removes every temporary file if finish() did not succeed

  /// Before the first vertex; kInvalidArgument after it.
  Status setAttributeLayout(const AttributeLayout& layout) override;
  /// With a layout set, the vertex's attributes are all zero.
  Status addVertex(const Vec3d& position) override;
  Status addAttributedVertex(const Vec3d& position, const uint8_t* attributes) override;
  Status addTriangle(uint32_t a, uint32_t b, uint32_t c) override;
  /// The same records as one call per vertex or triangle, appended a block at a time.
  Status addVertices(std::span<const Vec3d> positions, const uint8_t* attributes, size_t stride) override;
  Status addTriangles(std::span<const uint32_t> ids) override;

  /// Writes the destination file: prepare(), then commit(). Call at most once.
  Status finish();
  /// Writes the whole file, at its temporary name (or in place). Binary PLY stores coordinates
  /// as float unless rounding to float would move some vertex by more than 1e-7 of the
  /// bounding-box diagonal of all vertices added; then as double. STL reads the vertex part
  /// back into RAM (12 bytes per vertex) and fails with kInvalidArgument beyond 2^32-1
  /// triangles. A run whose output goes with a report prepares both before committing either.
  Status prepare();
  /// After prepare(): renames the file onto its path.
  Status commit();
  /// Removes the committed file again (the report that goes with it could not be committed).
  void removeCommitted();

  /// Written in place (standard output, FIFO, device): nothing can be read back.
  bool inPlace() const;
  /// After prepare(): the file holding the output (its temporary until commit()); empty in place.
  const std::string& contentPath() const;
  /// After prepare(): the size of the file.
  uint64_t fileBytes() const;

  uint64_t vertexCount() const { return vertex_count_; }
  uint64_t triangleCount() const { return triangle_count_; }

 private:
  class PartFile;

  MeshFileWriter(std::string path, OutputFormat format, const CancelToken* cancel);
  Status fail(Status status);
  Status assemble();
  void removeTemporaries();

  std::string path_;
  OutputFormat format_;
  std::unique_ptr<OutputFile> out_;
  AttributeLayout attributes_;
  const CancelToken* cancel_;
  std::unique_ptr<PartFile> vertices_;
  std::unique_ptr<PartFile> triangles_;
  Status error_;
  bool prepared_ = false, finished_ = false;
  uint64_t vertex_count_ = 0;
  uint64_t triangle_count_ = 0;
  Aabb bounds_;
  double max_float_rounding_ = 0;  ///< largest distance a vertex moves when stored as float
};

/// Writes `mesh` to `path` through a MeshFileWriter.
Status writeMesh(const std::string& path, const IndexedMesh& mesh, OutputFormat format);

}  // namespace mi::ooc
