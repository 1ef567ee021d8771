// What `mimesh boolean` and `mimesh csg` share: the grid and output flags, and the run of a
// source tree (slab by slab) into the output file with its report.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "mi/grid.h"
#include "mi/pipeline.h"
#include "mi/slab_source.h"

namespace mi::cli {

struct SolidArgs {
  std::string output, json, format;
  double cells = 0, cell_size = 0, resolution = 0;
  int threads = 0;
  int slabs = 1;
  bool quiet = false;
};

/// Adds -o, --cells | --cell-size | --resolution, --format, --threads, --slabs, --json, -q.
void addSolidOptions(CLI::App& cmd, SolidArgs& args);

/// The grid sizing from the flags; without a flag, `fallback` (e.g. from a scene file), else
/// about 100000 cells. kInvalidArgument when more than one sizing flag is given.
Status solidGridOptions(const SolidArgs& args, const std::optional<GridOptions>& fallback, GridOptions& out);

/// Reconstructs `source` slab by slab into args.output (nothing is left there on failure),
/// then writes the JSON report (with `stats` completed) and the summary. `title` heads the
/// summary, e.g. "mimesh boolean union a.ply b.ply".
Status writeSolid(SlabSource& source, const GridSpec& grid, const SlabPlan& plan, const SolidArgs& args,
                  const std::string& title, ResampleStats& stats);

}  // namespace mi::cli
