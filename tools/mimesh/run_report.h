// The figures a run reports: a human summary on stderr and the same figures as JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "mi/ooc/budget_resample.h"
#include "mi/mesh_topology.h"
#include "mi/pipeline.h"
#include "mi/status.h"

namespace mi::cli {

/// Peak resident set size of this process so far, or since resetPeakRss(), in bytes.
uint64_t peakRssBytes();
/// Starts a new peak at the current resident set size (a batch's figure per mesh); nothing
/// where the system cannot (the peak then stays the process's).
void resetPeakRss();

/// JSON object with every figure of a resampling run.
nlohmann::json resampleJson(const std::string& input, const std::string& output, double read_seconds,
                            double write_seconds, const ResampleStats& stats);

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

/// Writes `text` to `path` through a temporary file renamed when complete (kIoError naming it).
Status writeTextFile(const std::string& path, const std::string& text);

/// Writes `report` to `path` (pretty-printed), through a temporary file renamed when complete.
Status writeJsonFile(const std::string& path, const nlohmann::json& report);

}  // namespace mi::cli
