// Reading whole meshes (PLY, OBJ, STL, OFF; optionally gzip- or zstd-compressed) into RAM.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mi/cancel.h"
#include "mi/ooc/file_io.h"
#include "mi/status.h"
#include "mi/types.h"

namespace mi::ooc {

enum class MeshFormat { kPly, kObj, kStl, kOff };

const char* meshFormatName(MeshFormat format);

/// What readMesh found out about a file besides the mesh itself.
struct ReadReport {
  MeshFormat format = MeshFormat::kPly;
  /// PLY: "ascii", "binary_little_endian", "binary_big_endian"; STL: "ascii", "binary";
  /// OFF: the header keyword ("OFF", "COFF", ...); OBJ: empty.
  std::string variant;
  std::string compression;  ///< "gzip", "zstd" or empty
  std::vector<std::string> warnings;
  uint64_t polygons_triangulated = 0;  ///< source faces with more than 3 vertices
  /// readMeshWithinCap refused: the mesh's bytes when it passed the cap, and how far into the
  /// text (0 otherwise).
  uint64_t mesh_over_cap_bytes = 0;
  uint64_t mesh_over_cap_offset = 0;
  /// The counts the header declares, one triangle a face (PLY, OFF; binary STL with half as
  /// many vertices as faces), and the mesh's bytes by them; 0 for formats that declare none
  /// (OBJ, ASCII STL).
  uint64_t declared_vertices = 0, declared_triangles = 0, declared_mesh_bytes = 0;
};

/// Bytes `mesh` holds (its vectors' capacity), to charge an input read into RAM.
uint64_t heldMeshBytes(const IndexedMesh& mesh);

/// What a read keeps mapped of its uncompressed input while it parses, to charge beside the mesh:
/// the cursor's window and a fault-around folio (pages are given back 4 MiB behind the cursor,
/// in steps of 4 MiB).
inline constexpr uint64_t kReadWindowBytes = uint64_t(12) << 20;

/// Reads the mesh at `path` into `out` (replacing its contents).
///
/// The format is detected from the content; the extension is only consulted to report a
/// binary STL with a lying triangle count as such. gzip and zstd inputs are decompressed
/// transparently. Polygons are fan-triangulated (v0, vi, vi+1). Vertex lists of PLY, OBJ and
/// OFF are kept as in the file; STL corners are welded by exact float32 position (with -0 and
/// +0 equal) and stored as those float32 values, which is all STL can represent.
/// Triangles that repeat an index are kept: they are zero-area, which MI ignores.
///
/// Failures: kIoError when the file cannot be opened or read; kParseError for any malformed
/// content, with a message "<path>: line N: ..." (text) or "<path>: byte N: ..." (binary),
/// including a mesh without triangles ("no triangles"); kBudgetExceeded when RAM runs out, or
/// as soon as the read would take more than `max_bytes`: a compressed input's decompressed
/// bytes passing a third of it, or a text input's mesh growing past it (readMeshWithinCap).
/// On failure `out` is left empty. Never throws.
/// `report` may be null.
Status readMesh(const std::string& path, IndexedMesh& out, ReadReport* report = nullptr,
                uint64_t max_bytes = UINT64_MAX);

/// readMesh of an uncompressed mesh file for a run under a RAM budget: the open `file` (a
/// decompressed input on the spill disk, named `name` in messages), or `path` when `file` is
/// closed. Text formats give back the pages they have parsed, so
/// a text file costs a window of RAM and not its size, and stop with kBudgetExceeded as soon
/// as the mesh holds more than `max_mesh_bytes` (heldMeshBytes), reporting how far they got in
/// `report` (mesh_over_cap_bytes, mesh_over_cap_offset).
Status readMeshWithinCap(const std::string& path, File file, const std::string& name, uint64_t max_mesh_bytes,
                         IndexedMesh& out, ReadReport* report = nullptr);

/// The compression of the file at `path` by its magic bytes: "gzip", "zstd" or "" (none).
Status inputCompression(const std::string& path, std::string& compression);

/// Where inflateToFile puts a decompressed input.
struct InflatedFileSink {
  /// Called with the bytes of each chunk before it is written: a disk cap refuses it here.
  std::function<Status(uint64_t bytes)> charge;
  const CancelToken* cancel = nullptr;  ///< checked once per chunk
};

/// Decompresses the gzip or zstd file `path` into the empty file `out`, a chunk at a
/// time and with the compressed pages given back as it goes: a few MiB of RAM whatever the
/// sizes. `bytes` is the decompressed size written. Corrupt data: kParseError as readMesh;
/// a full disk: kNoSpace naming `out` (File::name) and the byte.
Status inflateToFile(const std::string& path, const File& out, const InflatedFileSink& sink, uint64_t& bytes);

/// Opens `path` read-only into `out` without blocking on a FIFO, and refuses (kIoError naming
/// the file and its kind) anything but a regular file: FIFOs, devices, sockets, directories.
/// Every input of mimesh is opened through it. On failure `out` is closed.
Status openRegularInput(const std::string& path, File& out);
/// openRegularInput, then close: for checking an input before creating any output.
Status checkRegularInput(const std::string& path);

}  // namespace mi::ooc
