// The figures a run reports: a human summary on stderr and the same figures as JSON.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "mi/mesh_topology.h"
#include "mi/ooc/budget_resample.h"
#include "mi/ooc/output_file.h"
#include "mi/pipeline.h"
#include "mi/status.h"

namespace mi::cli {

/// Peak resident set size of this process so far, or since resetPeakRss(), in bytes.
uint64_t peakRssBytes();
/// Starts a new peak at the current resident set size (a batch's figure per mesh); nothing
/// where the system cannot (the peak then stays the process's).
void resetPeakRss();

/// JSON object with every figure of a resampling run; "output_bytes" when `output_bytes` is
/// given (the output is not yet in place when the report is made: run_result.h).
nlohmann::json resampleJson(const std::string& input, const std::string& output, double read_seconds,
                            double write_seconds, const ResampleStats& stats,
                            std::optional<uint64_t> output_bytes = std::nullopt);

/// Adds the figures of a run under a RAM budget to `report` (from resampleJson): "budget"
/// (limit, reservations, whether the input was mapped), "spill" (intercepts spilled, files,
/// encoded bytes with frame headers, compression ratio against the 16-byte records, bytes per
/// spilled intercept; ratio and bytes per intercept are 0 when nothing was spilled),
/// "dereference" (indexed PLY beyond the budget: vertex window, outlier faces, join blocks,
/// bytes written; vertex_array_bytes is 0 when the vertex array stayed resident),
/// "disk_bytes_written" (spill frames plus dereference files) and "warnings" (the reader's).
void addBudgetFigures(const ooc::BudgetStats& stats, nlohmann::json& report);

/// JSON object with every count of a topology report.
nlohmann::json topologyJson(const TopologyReport& t);

/// The human summary of the same figures (with those of addBudgetFigures when present).
std::string resampleSummary(const nlohmann::json& report);

/// Writes `text` to `path` as an OutputFile does (output_file.h: "-" is standard output; a
/// regular file through a temporary renamed when complete); kIoError or kNoSpace naming it.
Status writeTextFile(const std::string& path, const std::string& text);

/// Writes `report` to `path` (pretty-printed), as writeTextFile.
Status writeJsonFile(const std::string& path, const nlohmann::json& report);

/// Writes `report` into `out` (opened before the run, so that a report that cannot be
/// written is refused before the work) and closes it, leaving it to commitResult
/// (run_result.h), which makes it appear with the mesh it reports on.
Status writeJson(ooc::OutputFile& out, const nlohmann::json& report);

}  // namespace mi::cli
