#include "solid_run.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

#include "interrupt.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/ram_budget.h"
#include "run_report.h"
#include "run_result.h"

namespace mi::cli {

void addSolidOptions(CLI::App& cmd, SolidArgs& args) {
  cmd.add_option("-o,--output", args.output, "Output mesh (.ply binary, .obj, .stl)")->required();
  addGridFlags(cmd, args.grid);
  cmd.footer(
      "Grid: about 100,000 cells over the bounding box of the inputs unless --cells, --resolution or "
      "--cell-size is given (csg: or the scene's \"grid\").");
  addFormatFlag(cmd, args.format);
  cmd.add_option("--threads", args.threads, "Worker threads (default: every core)")->check(CLI::NonNegativeNumber);
  cmd.add_option(
         "--slabs", args.slabs,
         "Slabs the grid is cut into along Z; each source holds one slab at a time (default: planned from the budget)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--json", args.json, "Also write the run's figures to this JSON file");
  cmd.add_flag("-q,--quiet", args.quiet, "No summary and no progress line on stderr");
  cmd.add_flag("--progress", args.progress, "Progress on stderr even when it is not a terminal (a line per second)");
  addAttributesFlag(cmd, args.attributes);
}

Status writeSolid(SlabSource& source, const GridSpec& grid, const SlabPlan& plan, const SolidArgs& args,
                  const std::string& title, ResampleStats& stats, ProgressLine& line) {
  ooc::OutputFormat format;
  MI_RETURN_IF_ERROR(outputFormatFromFlag(args.format, args.output, format));
  std::unique_ptr<ooc::MeshFileWriter> writer;
  const CancelToken* cancel = &interruptToken();
  MI_RETURN_IF_ERROR(ooc::MeshFileWriter::open(args.output, format, writer, cancel));
  std::unique_ptr<ooc::OutputFile> report_file;
  if (!args.json.empty()) MI_RETURN_IF_ERROR(ooc::OutputFile::open(args.json, report_file, cancel));
  stats.grid = grid;
  stats.slabs = plan.slabCount();
  MI_RETURN_IF_ERROR(
      reconstructSlabs(source, grid, plan, *writer, stats.reconstruct, stats.seconds, cancel, &line.progress()));
  const auto start = std::chrono::steady_clock::now();
  line.progress().begin(RunStage::kWrite, 0);
  MI_RETURN_IF_ERROR(writer->prepare());
  const double write_seconds = secondsSince(start);
  line.finish();

  nlohmann::json report = resampleJson(title, args.output, 0, write_seconds, stats, outputBytes(*writer));
  if (report_file) MI_RETURN_IF_ERROR(writeJson(*report_file, report));
  MI_RETURN_IF_ERROR(commitResult({writer.get()}, report_file.get()));
  if (!args.quiet) {
    const ReconstructStats& r = stats.reconstruct;
    std::fprintf(stderr,
                 "%s -> %s\n  grid                 %d x %d x %d cells, cell size %.6g, %d slab(s)\n"
                 "  output               %llu vertices, %llu triangles, %llu non-canonical cells\n"
                 "  seconds              discretize %.3f, combine %.3f, reconstruct %.3f, write %.3f\n",
                 title.c_str(), args.output.c_str(), grid.cells(0), grid.cells(1), grid.cells(2), grid.cell_size,
                 plan.slabCount(), (unsigned long long)r.vertices, (unsigned long long)r.triangles,
                 (unsigned long long)r.noncanonical_cells, stats.seconds.discretize, stats.seconds.seal,
                 stats.seconds.reconstruct, write_seconds);
  }
  return Status::ok();
}

}  // namespace mi::cli
