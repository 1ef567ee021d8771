// The facade of mi/mimesh.h over the pipeline (pipeline.h, lod.h, ooc/budget_resample.h).
#include "mi/mimesh.h"

#include <memory>

#include "flat_mesh_sink.h"
#include "mesh_ref_view.h"
#include "mi/lod.h"
#include "mi/ooc/budget_resample.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/ram_budget.h"
#include "mi/pipeline.h"
#include "run_control.h"

namespace mi {

namespace {

using api::runControlled;

void fillReport(const ResampleStats& s, ResampleReport& r) {
  r.input_triangles = s.input_triangles;
  r.cells = {s.grid.cells(0), s.grid.cells(1), s.grid.cells(2)};
  r.cell_size = s.grid.cell_size;
  r.slabs = s.slabs;
  r.intercepts_found = s.intercepts_found;
  r.intercepts_kept = s.intercepts_kept;
  r.noncanonical_cells = s.reconstruct.noncanonical_cells;
  r.output_vertices = s.reconstruct.vertices;
  r.output_triangles = s.reconstruct.triangles;
}

}  // namespace

const char* libraryVersion() { return MIMESH_VERSION; }

Status parseByteSize(std::string_view text, uint64_t& bytes) { return ooc::parseByteSize(text, bytes); }

Status resampleFile(const std::string& input, const std::string& output, const ResampleOptions& options,
                    ResampleReport* report) {
  GridOptions grid;
  MI_RETURN_IF_ERROR(api::gridOptionsOf(options, grid));
  ooc::OutputFormat format;
  MI_RETURN_IF_ERROR(ooc::outputFormatFromPath(output, format));
  RunProgress progress;
  ooc::BudgetOptions budget;
  budget.max_ram_bytes = options.max_ram_bytes;
  budget.tmp_dir = options.tmp_dir;
  budget.inside = api::insideRuleOf(options);
  budget.progress = &progress;
  ooc::BudgetStats stats;
  MI_RETURN_IF_ERROR(runControlled(options, progress, [&](const CancelToken* cancel) {
    budget.cancel = cancel;
    std::unique_ptr<ooc::MeshFileWriter> writer;
    MI_RETURN_IF_ERROR(ooc::MeshFileWriter::open(output, format, writer, cancel));
    MI_RETURN_IF_ERROR(ooc::resampleFileWithinBudget(input, grid, budget, *writer, stats));
    MI_RETURN_IF_ERROR(api::checkCancelFlag(options));  // the writer's temporary files go with it
    progress.begin(RunStage::kWrite, 0);
    return writer->finish();
  }));
  if (report) {
    *report = ResampleReport();
    fillReport(stats.resample, *report);
    report->spilled_bytes = stats.spill.encoded_bytes;
    report->warnings = stats.reader_warnings;
  }
  return Status::ok();
}

Status resample(const MeshRef& input, const ResampleOptions& options, Mesh& out, ResampleReport* report) {
  GridOptions grid_options;
  MI_RETURN_IF_ERROR(api::gridOptionsOf(options, grid_options));
  RunProgress progress;
  const api::MeshRefView view(input, &progress);
  MI_RETURN_IF_ERROR(view.validate());
  ResampleStats stats;
  api::FlatMeshSink sink(out);
  MI_RETURN_IF_ERROR(runControlled(options, progress, [&](const CancelToken* cancel) {
    progress.begin(RunStage::kScan, view.triangleCount());
    Aabb bounds;
    MI_RETURN_IF_ERROR(scanBounds(view, bounds, cancel));
    GridSpec grid;
    MI_RETURN_IF_ERROR(makeGrid(bounds, grid_options, grid));
    MI_RETURN_IF_ERROR(api::checkCancelFlag(options));
    // One slab: everything is in RAM already, and the bytes do not depend on the slab count.
    const SlabPlan plan(grid, 1);
    MemorySlabStore store(plan.slabCount());
    progress.begin(RunStage::kDiscretize, view.triangleCount());
    MI_RETURN_IF_ERROR(mi::resample(view, grid, plan, store, sink, stats, api::insideRuleOf(options), cancel));
    return api::checkCancelFlag(options);
  }));
  if (report) {
    *report = ResampleReport();
    fillReport(stats, *report);
  }
  return Status::ok();
}

Status resampleLods(const MeshRef& input, int levels, const ResampleOptions& options, std::vector<Mesh>& out) {
  if (levels < 1 || levels > kMaxLodLevels)
    return invalidArgument("levels must be 1 to " + std::to_string(kMaxLodLevels));
  GridOptions grid_options;
  MI_RETURN_IF_ERROR(api::gridOptionsOf(options, grid_options));
  RunProgress progress;
  const api::MeshRefView view(input, &progress);
  MI_RETURN_IF_ERROR(view.validate());
  out.assign(size_t(levels), Mesh());
  std::vector<std::unique_ptr<api::FlatMeshSink>> sinks;
  std::vector<MeshSink*> sink_pointers;
  for (Mesh& m : out) {
    sinks.push_back(std::make_unique<api::FlatMeshSink>(m));
    sink_pointers.push_back(sinks.back().get());
  }
  return runControlled(options, progress, [&](const CancelToken* cancel) {
    progress.begin(RunStage::kDiscretize, 2 * view.triangleCount());  // scan, then discretize
    PyramidStats stats;
    MI_RETURN_IF_ERROR(resamplePyramidInMemory(view, grid_options, 1, sink_pointers, stats, cancel));
    return api::checkCancelFlag(options);
  });
}

Status readMesh(const std::string& path, Mesh& out, std::vector<std::string>* warnings) {
  IndexedMesh mesh;
  ooc::ReadReport read;
  MI_RETURN_IF_ERROR(ooc::readMesh(path, mesh, &read));
  out = Mesh();
  out.vertices.reserve(3 * mesh.positions.size());
  for (const Vec3d& p : mesh.positions) out.vertices.insert(out.vertices.end(), {p.x, p.y, p.z});
  out.indices.reserve(3 * mesh.triangles.size());
  for (const TriangleIndices& t : mesh.triangles) out.indices.insert(out.indices.end(), t.begin(), t.end());
  if (warnings) *warnings = std::move(read.warnings);
  return Status::ok();
}

Status writeMesh(const std::string& path, const MeshRef& mesh) {
  ooc::OutputFormat format;
  MI_RETURN_IF_ERROR(ooc::outputFormatFromPath(path, format));
  IndexedMesh indexed;
  MI_RETURN_IF_ERROR(api::toIndexedMesh(mesh, indexed));
  return ooc::writeMesh(path, indexed, format);
}

}  // namespace mi
