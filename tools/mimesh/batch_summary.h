// The summary of a batch: <stem>.json with every figure and <stem>.csv with a row per mesh,
// which a spreadsheet opens (RFC 4180: comma-separated, fields with commas, quotes or line
// breaks quoted).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batch_item.h"
#include "batch_list.h"
#include "mi/status.h"

namespace mi::cli {

/// A mesh's line of the summary, from its per-mesh report: "status" (run, skipped, failed,
/// not run), input and output triangles, seconds (of its stages, as the report gives them, so
/// a skipped mesh keeps the figure of the run that made it), peak memory, whether the output
/// is closed (no boundary edge left open; with --topology the output's own check), error.
/// `outcome` is null for a mesh the batch did not reach.
nlohmann::json batchRow(const BatchItem& item, const BatchOutcome* outcome);

/// Writes out_dir/<stem>.json, `header` with "meshes" (the row count), "counts" (of each
/// status), the triangle totals "faces" and "output_faces" and the "rows", and out_dir/<stem>.csv with the columns
/// input, output, status, faces, output_faces, seconds, peak_memory_bytes, closed, error; each through a temporary file
/// renamed when complete.
Status writeBatchSummary(const std::string& out_dir, const std::string& stem, nlohmann::json header,
                         const std::vector<nlohmann::json>& rows);

}  // namespace mi::cli
