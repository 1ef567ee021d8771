// How a facade call runs: on the calling thread, or, when the caller wants progress or may
// cancel, on a worker thread while the calling thread reports the progress and forwards the
// cancellation flag.
#pragma once

#include <functional>

#include "mi/cancel.h"
#include "mi/mimesh.h"
#include "mi/ooc/budget_resample.h"
#include "mi/progress.h"

namespace mi::api {

/// Runs `job` with options.threads worker threads and a cancellation token that is requested
/// as soon as the calling thread sees options.cancel set (the job hands it to every stage).
/// `progress` is what the job updates; the calling thread only reads it.
Status runControlled(const ResampleOptions& options, const RunProgress& progress,
                     const std::function<Status(const CancelToken*)>& job);

/// kCancelled when options.cancel is set and true; ok otherwise. The facade checks it between
/// the stages it runs, and always before an output appears.
Status checkCancelFlag(const ResampleOptions& options);

/// options' grid as the pipeline takes it. kInvalidArgument for a non-positive or non-finite
/// size and a shift outside [0, 1).
Status gridOptionsOf(const ResampleOptions& options, GridOptions& out);

/// The pipeline's rule for options.inside.
InsideRule insideRuleOf(const ResampleOptions& options);

}  // namespace mi::api
