// One mesh of a batch, run in this process through runResample (resample_command.h) with the
// batch's options: the unit of work a batch loop, a shard or an MPI rank takes. It coordinates
// with nothing: whether it must run is decided from its own files (the output and the report,
// whose "batch" record says which options and which input made them).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "batch_list.h"
#include "mi/progress.h"
#include "mi/status.h"
#include "resample_command.h"

namespace mi::cli {

struct BatchOutcome {
  enum class State { kRun, kSkipped, kFailed, kCancelled };
  State state = State::kFailed;
  /// The per-mesh report: what resample writes with --json plus "batch" (run or skipped), or
  /// {"input", "output", "error", "batch"} (failed); empty when cancelled.
  nlohmann::json report;
  Status status;       ///< the failure (kFailed, kCancelled)
  double seconds = 0;  ///< wall time of this call
};

/// The record a batch keeps in each report ("batch"): `options` (outputOptionsJson) and the
/// input's size and modification time, so that an input replaced since is run again.
nlohmann::json batchRecord(const BatchItem& item, const nlohmann::json& options);

/// The report of an item whose output and report exist, whose report has no error and whose
/// record equals batchRecord(item, options): the item is done. nullopt otherwise.
std::optional<nlohmann::json> doneReport(const BatchItem& item, const nlohmann::json& options);

/// Runs `item` unless doneReport() says it is done (kSkipped, with that report): runResample
/// on item.input into item.output and item.report with `args` (its input, output, json and
/// quiet replaced), under the same --max-ram and the interrupt token (interrupt.h), creating
/// the output's directories. The peak memory of the report is this mesh's (resetPeakRss).
/// A failure writes a report naming the error and leaves any earlier output in place; a
/// cancelled run (the token requested) writes nothing. `progress` (may be null) receives the
/// run's stages. `options` must be outputOptionsJson(args).
BatchOutcome runBatchItem(const BatchItem& item, const ResampleArgs& args, const nlohmann::json& options,
                          RunProgress* progress);

}  // namespace mi::cli
