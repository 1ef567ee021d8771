// Meshes read whole into RAM under --max-ram by the subcommands that analyse them (check,
// compare): the read stops as soon as the mesh passes what the budget leaves it, and every
// refusal names a budget that would hold the mesh and the work that follows the read.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "mi/ooc/mesh_reader.h"
#include "mi/status.h"
#include "mi/types.h"

namespace mi::ooc {

/// RAM the work after a read takes (beyond the mesh) for a mesh of these counts.
using WorkAfterRead = std::function<uint64_t(uint64_t vertices, uint64_t triangles)>;

/// Reads `path` into `out` when the mesh fits in `limit` beside `taken` bytes already spoken for
/// (the process, meshes read before) and the read's window (kReadWindowBytes), and the work after it (`after`) fits
/// too. Otherwise kBudgetExceeded, with the message of budgetTooSmall (run_planner.h): the smallest budget that would
/// work, from the mesh read or, when the read stopped at the cap, extrapolated from how far into the file it got. Other
/// failures as readMesh.
Status readMeshWithinBudget(const std::string& path, uint64_t limit, uint64_t taken, const WorkAfterRead& after,
                            IndexedMesh& out);

/// The data of an indexed mesh of these counts (positions and indices, no attributes).
uint64_t meshBytes(uint64_t vertices, uint64_t triangles);

/// The mesh a read stopped at the cap would have held whole: `mesh_bytes` held after `offset`
/// of the file's `file_bytes`, scaled to the whole file, with the doubling of growing vectors.
uint64_t extrapolatedMeshBytes(uint64_t mesh_bytes, uint64_t offset, uint64_t file_bytes);
/// extrapolatedMeshBytes, or the mesh its header declares (ReadReport::declared_mesh_bytes)
/// with the growth of its largest vector when the header declared one.
uint64_t extrapolatedMeshBytes(const ReadReport& report, uint64_t file_bytes);

}  // namespace mi::ooc
