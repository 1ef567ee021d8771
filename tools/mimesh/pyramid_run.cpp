#include "pyramid_run.h"

#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "cli_options.h"
#include "mi/lod.h"
#include "mi/ooc/budget_resample.h"
#include "mi/pipeline.h"
#include "progress_line.h"
#include "run_report.h"
#include "run_result.h"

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
  const int first = r.lod_level >= 0 ? r.lod_level : 0;
  const int count = r.lod_level >= 0 ? 1 : r.lods;
  std::vector<std::unique_ptr<ooc::MeshFileWriter>> writers(static_cast<size_t>(count));
  std::vector<MeshSink*> sinks;
  for (int i = 0; i < count; ++i) {
    const std::string path = r.lod_level >= 0 ? r.output : lodOutputPath(r.output, first + i);
    MI_RETURN_IF_ERROR(ooc::MeshFileWriter::open(path, r.format, writers[size_t(i)], r.budget.cancel));
    sinks.push_back(writers[size_t(i)].get());
  }
  // Opened before the run, so that a report that cannot be written fails before the work.
  std::unique_ptr<ooc::OutputFile> report_file;
  if (!r.json.empty()) MI_RETURN_IF_ERROR(ooc::OutputFile::open(r.json, report_file, r.budget.cancel));

  // Both runs plan their slabs from the budget (ooc/run_planner.h) and spill what does not fit.
  ooc::BudgetOptions budget = r.budget;
  ProgressLine line(ProgressLine::modeFor(r.quiet, r.progress));
  budget.progress = &line.progress();
  budget.progress->planLast({RunStage::kWrite});
  ooc::BudgetStats budget_stats;
  PyramidStats pyramid;
  if (r.lod_level >= 0) {
    // The reference run: its own discretization on the level's grid.
    budget.lod_level = r.lod_level;
    MI_RETURN_IF_ERROR(ooc::resampleFileWithinBudget(r.input, r.grid, budget, *sinks[0], budget_stats));
  } else {
    MI_RETURN_IF_ERROR(ooc::resamplePyramidFileWithinBudget(r.input, r.grid, budget, sinks, budget_stats, pyramid));
  }
  const ResampleStats& level0 = budget_stats.resample;
  if (r.lod_level >= 0) {
    MI_RETURN_IF_ERROR(refuseEmptyOutput(r.input, level0.grid, level0.reconstruct.triangles, r.lod_level));
  } else {
    for (int l = 0; l < count; ++l)
      MI_RETURN_IF_ERROR(refuseEmptyOutput(r.input, pyramid.levels[size_t(l)].grid,
                                           pyramid.levels[size_t(l)].reconstruct.triangles, l));
  }
  const double read_seconds = budget_stats.read_seconds;
  const auto start = std::chrono::steady_clock::now();
  budget.progress->begin(RunStage::kWrite, 0);
  for (auto& w : writers) MI_RETURN_IF_ERROR(w->prepare());
  const double write_seconds = secondsSince(start);
  line.finish();

  nlohmann::json report =
      resampleJson(r.input, r.output, read_seconds, write_seconds, level0, outputBytes(*writers[0]));
  addBudgetFigures(budget_stats, report);
  if (r.lod_level >= 0) {
    report["lod_level"] = r.lod_level;
  } else {
    report["lods"] = nlohmann::json::array();
    for (int l = 0; l < count; ++l)
      report["lods"].push_back(levelJson(l, lodOutputPath(r.output, l), pyramid.levels[size_t(l)]));
  }
  if (report_file) MI_RETURN_IF_ERROR(writeJson(*report_file, report));
  std::vector<ooc::MeshFileWriter*> outputs;
  for (auto& w : writers) outputs.push_back(w.get());
  MI_RETURN_IF_ERROR(commitResult(outputs, report_file.get()));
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
