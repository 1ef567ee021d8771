#include "solid_run.h"

#include <chrono>
#include <cstdio>
#include <memory>

#include "interrupt.h"
#include "mi/ooc/mesh_writer.h"
#include "run_report.h"

namespace mi::cli {

void addSolidOptions(CLI::App& cmd, SolidArgs& args) {
  cmd.add_option("-o,--output", args.output, "Output mesh (.ply binary, .obj, .stl)")->required();
  addGridFlags(cmd, args.grid);
  addFormatFlag(cmd, args.format);
  cmd.add_option("--threads", args.threads, "Worker threads (default: every core)")->check(CLI::NonNegativeNumber);
  cmd.add_option("--slabs", args.slabs, "Slabs the grid is cut into along Z; each source holds one slab at a time (default: planned from the budget)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--json", args.json, "Also write the run's figures to this JSON file");
  cmd.add_flag("-q,--quiet", args.quiet, "No summary on stderr");
}

Status writeSolid(SlabSource& source, const GridSpec& grid, const SlabPlan& plan, const SolidArgs& args,
                  const std::string& title, ResampleStats& stats) {
  ooc::OutputFormat format;
  MI_RETURN_IF_ERROR(outputFormatFromFlag(args.format, args.output, format));
  std::unique_ptr<ooc::MeshFileWriter> writer;
  const CancelToken* cancel = &interruptToken();
  MI_RETURN_IF_ERROR(ooc::MeshFileWriter::open(args.output, format, writer, cancel));
  stats.grid = grid;
  stats.slabs = plan.slabCount();
  MI_RETURN_IF_ERROR(reconstructSlabs(source, grid, plan, *writer, stats.reconstruct, stats.seconds, cancel));
  const auto start = std::chrono::steady_clock::now();
  MI_RETURN_IF_ERROR(writer->finish());
  const double write_seconds = secondsSince(start);

  nlohmann::json report = resampleJson(title, args.output, 0, write_seconds, stats);
  if (!args.json.empty()) MI_RETURN_IF_ERROR(writeJsonFile(args.json, report));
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
