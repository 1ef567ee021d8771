#include "mi/ooc/budgeted_read.h"

#include <algorithm>
#include <cmath>

#include "mi/ooc/file_io.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/run_planner.h"

namespace mi::ooc {

namespace {

// An indexed mesh of a closed surface has about half as many vertices as triangles: 24 B of
// position per vertex and 12 B of indices per triangle make 24 B a triangle.
constexpr double kMeshBytesPerTriangle = double(sizeof(Vec3d)) / 2 + double(sizeof(TriangleIndices));

}  // namespace

uint64_t meshBytes(uint64_t vertices, uint64_t triangles) {
  return vertices * sizeof(Vec3d) + triangles * sizeof(TriangleIndices);
}

uint64_t extrapolatedMeshBytes(uint64_t mesh_bytes, uint64_t offset, uint64_t file_bytes) {
  // While its vectors grow the mesh takes up to 2.5 times its data (a growing vector holds its
  // old and new buffers).
  const double share = offset > 0 ? std::max(1.0, double(file_bytes) / double(offset)) : 1.0;
  return uint64_t(std::ceil(2.5 * share * double(mesh_bytes)));
}

uint64_t extrapolatedMeshBytes(const ReadReport& report, uint64_t file_bytes) {
  // Readers reserve the declared counts; a binary STL's vertices may still outgrow their half
  // (an open or unwelded surface), one doubling of the largest vector at most in the common case.
  if (report.declared_mesh_bytes > 0) return report.declared_mesh_bytes + report.declared_mesh_bytes / 2;
  return extrapolatedMeshBytes(report.mesh_over_cap_bytes, report.mesh_over_cap_offset, file_bytes);
}

Status readMeshWithinBudget(const std::string& path, uint64_t limit, uint64_t taken, const WorkAfterRead& after,
                            IndexedMesh& out) {
  ReadReport report;
  // The mapped window is held beside the mesh only while the read lasts, but the analysis after
  // it takes far more than that: charging it throughout keeps the sums simple.
  taken += kReadWindowBytes;
  // A budget the process alone fills still reads up to the first check, for the figures that
  // name a budget that works.
  const Status read = readMesh(path, out, &report, std::max<uint64_t>(1, limit - std::min(limit, taken)));
  if (read.code() == StatusCode::kBudgetExceeded && report.mesh_over_cap_offset > 0) {
    const uint64_t mesh = extrapolatedMeshBytes(report, fileBytes(path));
    uint64_t triangles = report.declared_triangles, vertices = report.declared_vertices;
    if (report.declared_mesh_bytes == 0) {
      triangles = uint64_t(double(mesh) / kMeshBytesPerTriangle);
      vertices = triangles / 2;
    }
    return budgetTooSmall(limit, taken + mesh + after(vertices, triangles),
                          "process and earlier inputs " + formatByteSize(taken) + ", " + read.message());
  }
  MI_RETURN_IF_ERROR(read);
  const uint64_t mesh = heldMeshBytes(out);
  const uint64_t work = after(out.positions.size(), out.triangles.size());
  if (taken + mesh + work > limit) {
    const Status refused = budgetTooSmall(limit, taken + mesh + work,
                                          "process and earlier inputs " + formatByteSize(taken) + ", " + path + " " +
                                              formatByteSize(mesh) + ", then its analysis " + formatByteSize(work));
    out = IndexedMesh{};
    return refused;
  }
  return Status::ok();
}

}  // namespace mi::ooc
