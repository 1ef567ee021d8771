// External dereferencing of an indexed mesh whose vertex array does not fit the RAM budget
// (after Lindstrom 2000, "Out-of-core simplification of large polygonal models", which turns
// indexed faces into coordinate triples before streaming them).
//
// The faces are rewritten as a binary STL (the "dereferenced faces" spill file), which the
// mapped reader then streams like any STL: no random access remains. The vertex array is
// taken in blocks that fit the budget; each block costs one sequential pass over the faces,
// which fills in the corners whose vertex lies in the block. Faces are read and written in
// file order, so every pass is sequential on both files whatever the order of the vertices or
// of the faces. Choice and cost: docs/memory_model.md.
#pragma once

#include <cstdint>
#include <string>

#include "mi/cancel.h"
#include "mi/ooc/mapped_mesh.h"
#include "mi/status.h"

namespace mi::ooc {

struct DereferenceStats {
  int passes = 0;              ///< vertex blocks, one pass over the faces each
  uint64_t block_vertices = 0;
  uint64_t bytes_written = 0;  ///< to the STL, all passes
  double seconds = 0;
};

/// Bytes of RAM a dereferencing pass holds besides the vertex block: per worker thread a
/// batch of faces and their STL records.
uint64_t estimateDereferenceBufferBytes(int threads);

/// Writes the faces of `mesh` (an indexed PLY with hasFloatVertices()) as a binary STL at
/// `path`, in file order, with zero normals and the float coordinates of the PLY exactly.
/// `block_bytes` bounds the vertex block held in RAM (12 bytes per vertex); at least one
/// vertex. Parallel over faces; the file's bytes do not depend on the thread count.
///
/// Failures: kUnsupported when `mesh` is not such a PLY or has 2^32 faces or more; kNoSpace
/// (full disk) or kIoError naming `path` when it cannot be written (the caller removes it);
/// the kParseError of mesh.status() when a face is not a triangle of existing vertices;
/// kCancelled once `cancel` (may be null) is requested, checked per batch of faces.
Status dereferenceToStl(const MappedMesh& mesh, uint64_t block_bytes, const std::string& path,
                        DereferenceStats& stats, const CancelToken* cancel = nullptr);

}  // namespace mi::ooc
