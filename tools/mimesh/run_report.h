// The figures a run reports: a human summary on stderr and the same figures as JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "mi/pipeline.h"
#include "mi/status.h"

namespace mi::cli {

/// Peak resident set size of this process so far, in bytes (getrusage).
uint64_t peakRssBytes();

/// JSON object with every figure of a resampling run.
nlohmann::json resampleJson(const std::string& input, const std::string& output, double read_seconds,
                            double write_seconds, const ResampleStats& stats);

/// The human summary of the same figures.
std::string resampleSummary(const nlohmann::json& report);

/// Writes `report` to `path` (pretty-printed), through a temporary file renamed when complete.
Status writeJsonFile(const std::string& path, const nlohmann::json& report);

}  // namespace mi::cli
