// `mimesh resample --lods K` and `--lod-level L`: LOD pyramids from one discretization (lod.h).
#pragma once

#include <string>

#include "mi/grid.h"
#include "mi/ooc/budget_resample.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/status.h"

namespace mi::cli {

struct PyramidRequest {
  std::string input, output, json;
  GridOptions grid;  ///< the grid of level 0
  ooc::OutputFormat format = ooc::OutputFormat::kPlyBinary;
  ooc::BudgetOptions budget;  ///< --max-ram, --slabs (0: planned), --tmp-dir
  int lods = 1;               ///< levels written: output, then lodOutputPath(output, L)
  int lod_level = -1;         ///< >= 0: write only this level, by a separate run on its grid
  bool quiet = false;
  bool progress = false;  ///< --progress: a progress line even when stderr is no terminal
};

/// Under the budget of `budget` (ooc/budget_resample.h: mapped or read input, slabs planned
/// and spilled), writes either the `lods` levels of the pyramid over the grid of
/// `grid` (one discretization pass) or, with lod_level >= 0, level `lod_level` alone from its
/// own discretization on coarsenGrid(level 0, lod_level): the reference a pyramid level is
/// byte-identical to. Each file appears complete or not at all. The JSON report is the one of
/// level 0 with a "lods" array of per-level figures. Fails as resamplePyramidFileWithinBudget,
/// resampleFileWithinBudget and MeshFileWriter do; kInvalidArgument for lods outside
/// 1..kMaxLodLevels or lod_level >= kMaxLodLevels.
Status runPyramid(const PyramidRequest& request);

}  // namespace mi::cli
