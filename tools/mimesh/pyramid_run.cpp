#include "pyramid_run.h"

#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "cli_options.h"
#include "mi/lod.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/pipeline.h"
#include "interrupt.h"
#include "progress_line.h"
#include "run_report.h"

namespace mi::cli {

namespace {

nlohmann::json levelJson(int level, const std::string& output, const LodLevelStats& s) {
  return {{"level", level},
          {"output", output},
          {"cells", {s.grid.cells(0), s.grid.cells(1), s.grid.cells(2)}},
          {"cell_size", s.grid.cell_size},
          {"frac_bits", s.grid.frac_bits},
          {"slabs", s.slabs},
          {"intercepts_kept", s.intercepts_kept},
          {"noncanonical_cells", s.reconstruct.noncanonical_cells},
          {"output_vertices", s.reconstruct.vertices},
          {"output_triangles", s.reconstruct.triangles},
          {"seconds", s.seconds}};
}

}  // namespace

Status runPyramid(const PyramidRequest& r) {
  if (r.lods < 1 || r.lods > kMaxLodLevels)
    return invalidArgument("--lods must be 1 to " + std::to_string(kMaxLodLevels));
  if (r.lod_level >= kMaxLodLevels)
    return invalidArgument("--lod-level must be 0 to " + std::to_string(kMaxLodLevels - 1));
  ProgressLine line(ProgressLine::modeFor(r.quiet, r.progress));
  RunProgress& progress = line.progress();
  progress.plan({RunStage::kRead, RunStage::kScan, RunStage::kDiscretize, RunStage::kReconstruct, RunStage::kWrite});
  auto start = std::chrono::steady_clock::now();
  IndexedMesh mesh;
  progress.begin(RunStage::kRead, 0);
  MI_RETURN_IF_ERROR(ooc::readMesh(r.input, mesh));
  MI_RETURN_IF_ERROR(selectAttributes(r.attributes, r.input, mesh.attributes));
  const double read_seconds = secondsSince(start);
  const IndexedMeshView view(mesh);
  start = std::chrono::steady_clock::now();
  GridSpec fine;
  const CancelToken* cancel = &interruptToken();
  progress.begin(RunStage::kScan, 0);
  const Status status = scanGrid(view, r.grid, fine, cancel);
  if (!status.isOk()) return Status(status.code(), r.input + ": " + status.message());
  const double scan_seconds = secondsSince(start);

  const int first = r.lod_level >= 0 ? r.lod_level : 0;
  const int count = r.lod_level >= 0 ? 1 : r.lods;
  std::vector<std::unique_ptr<ooc::MeshFileWriter>> writers(static_cast<size_t>(count));
  std::vector<MeshSink*> sinks;
  for (int i = 0; i < count; ++i) {
    const std::string path = r.lod_level >= 0 ? r.output : lodOutputPath(r.output, first + i);
    MI_RETURN_IF_ERROR(ooc::MeshFileWriter::open(path, r.format, writers[size_t(i)], cancel));
    sinks.push_back(writers[size_t(i)].get());
  }

  ResampleStats level0;
  PyramidStats pyramid;
  const int slabs = r.slabs > 0 ? r.slabs : 1;
  if (r.lod_level >= 0) {
    // The reference run: its own discretization on the level's grid.
    const GridSpec grid = coarsenGrid(fine, r.lod_level);
    const SlabPlan plan(grid, slabs);
    MemorySlabStore store(plan.slabCount());
    MI_RETURN_IF_ERROR(resample(view, grid, plan, store, *sinks[0], level0, InsideRule::kNonZero, cancel, &progress));
  } else {
    const SlabPlan plan(fine, slabs);
    MemorySlabStore store(plan.slabCount());
    MI_RETURN_IF_ERROR(resamplePyramid(view, fine, plan, store, sinks, pyramid, cancel, &progress));
    const LodLevelStats& l0 = pyramid.levels[0];
    level0.input_triangles = pyramid.input_triangles;
    level0.grid = l0.grid;
    level0.slabs = l0.slabs;
    level0.intercepts_found = pyramid.intercepts_found;
    level0.intercepts_kept = l0.intercepts_kept;
    level0.reconstruct = l0.reconstruct;
    level0.seconds.discretize = pyramid.discretize_seconds;
    level0.seconds.reconstruct = l0.seconds;
  }
  level0.seconds.scan = scan_seconds;
  start = std::chrono::steady_clock::now();
  progress.begin(RunStage::kWrite, 0);
  for (auto& w : writers) MI_RETURN_IF_ERROR(w->finish());
  const double write_seconds = secondsSince(start);
  line.finish();

  nlohmann::json report = resampleJson(r.input, r.output, read_seconds, write_seconds, level0);
  if (r.lod_level >= 0) {
    report["lod_level"] = r.lod_level;
  } else {
    report["lods"] = nlohmann::json::array();
    for (int l = 0; l < count; ++l)
      report["lods"].push_back(levelJson(l, lodOutputPath(r.output, l), pyramid.levels[size_t(l)]));
  }
  if (!r.json.empty()) MI_RETURN_IF_ERROR(writeJsonFile(r.json, report));
  if (!r.quiet) {
    std::fputs(resampleSummary(report).c_str(), stderr);
    for (int l = 1; l < (r.lod_level >= 0 ? 0 : count); ++l)
      std::fprintf(stderr, "  lod %d                %s: %llu triangles, cell size %.6g\n", l,
                   lodOutputPath(r.output, l).c_str(),
                   (unsigned long long)pyramid.levels[size_t(l)].reconstruct.triangles,
                   pyramid.levels[size_t(l)].grid.cell_size);
  }
  return Status::ok();
}

}  // namespace mi::cli
