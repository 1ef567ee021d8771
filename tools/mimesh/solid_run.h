// What `mimesh boolean` and `mimesh csg` share: the grid and output flags, and the run of a
// source tree (slab by slab) into the output file with its report.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "cli_options.h"
#include "mi/grid.h"
#include "mi/pipeline.h"
#include "mi/slab_source.h"
#include "mi/sources/boolean_source.h"
#include "progress_line.h"

namespace mi::cli {

struct SolidArgs {
  std::string output, json, format;
  GridFlags grid;
  int threads = 0;
  int slabs = 0;  // 0: planned from the budget
  bool quiet = false, progress = false;
  std::string attributes = "all";  ///< --attributes of the mesh operands
};

/// Adds -o, --cells | --cell-size | --resolution, --format, --threads, --slabs, --json, -q,
/// --progress, --attributes.
void addSolidOptions(CLI::App& cmd, SolidArgs& args);

/// Reconstructs `source` slab by slab into args.output (nothing is left there on failure),
/// then writes the JSON report (with `stats` completed) and the summary. `title` heads the
/// summary, e.g. "mimesh boolean union a.ply b.ply". Publishes the reconstruct, close-holes
/// and write stages to `line`, and finishes it before the summary.
Status writeSolid(SlabSource& source, const GridSpec& grid, const SlabPlan& plan, const SolidArgs& args,
                  const std::string& title, ResampleStats& stats, ProgressLine& line);

}  // namespace mi::cli
