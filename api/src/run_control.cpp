#include "run_control.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "mi/parallel.h"

namespace mi::api {

namespace {

// Often enough for a smooth display, rarely enough to cost nothing next to the run.
constexpr auto kPollInterval = std::chrono::milliseconds(50);

Progress progressOf(const RunProgress& p) {
  Progress out;
  const RunProgress::Snapshot s = p.snapshot();
  out.stage = s.stage < 0 ? "start" : runStageName(s.current);
  if (s.total > 0) out.fraction = std::min(1.0, double(s.done) / double(s.total));
  return out;
}

}  // namespace

Status runControlled(const ResampleOptions& options, const RunProgress& progress,
                     const std::function<Status(const CancelToken*)>& job) {
  CancelToken token;
  const auto limited = [&] {
    const ThreadLimit threads(options.threads);
    return job(&token);
  };
  if (!options.progress && !options.cancel) return limited();

  // A first report before the run starts, so that a caller who cancels from the callback
  // always gets the chance, however short the run.
  if (options.progress) options.progress(progressOf(progress));
  MI_RETURN_IF_ERROR(checkCancelFlag(options));
  Status status;
  std::mutex mutex;
  std::condition_variable finished_cv;
  bool finished = false;
  std::thread worker([&] {
    Status s = limited();
    std::lock_guard lock(mutex);
    status = std::move(s);
    finished = true;
    finished_cv.notify_one();
  });
  std::unique_lock lock(mutex);
  while (!finished_cv.wait_for(lock, kPollInterval, [&] { return finished; })) {
    lock.unlock();
    if (options.progress) options.progress(progressOf(progress));
    if (!checkCancelFlag(options).isOk()) token.request();
    lock.lock();
  }
  lock.unlock();
  worker.join();
  if (status.isOk() && options.progress) options.progress({"done", 1.0});
  return status;
}

Status checkCancelFlag(const ResampleOptions& options) {
  if (options.cancel && options.cancel->load()) return {StatusCode::kCancelled, "cancelled"};
  return Status::ok();
}

Status gridOptionsOf(const ResampleOptions& o, GridOptions& out) {
  out = GridOptions();
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (o.cell_size != 0) {
    if (!positive(o.cell_size)) return invalidArgument("cell_size must be a positive number");
    out.sizing = GridOptions::Sizing::kCellSize;
    out.value = o.cell_size;
  } else if (o.resolution != 0) {
    if (!positive(o.resolution)) return invalidArgument("resolution must be a positive number");
    out.sizing = GridOptions::Sizing::kResolution;
    out.value = o.resolution;
  } else {
    if (!positive(o.cells)) return invalidArgument("cells must be a positive number");
    out.sizing = GridOptions::Sizing::kCells;
    out.value = o.cells;
  }
  for (int a = 0; a < 3; ++a)
    if (!(o.grid_shift[size_t(a)] >= 0 && o.grid_shift[size_t(a)] < 1))
      return invalidArgument("grid_shift components must be in [0, 1)");
  out.shift = {o.grid_shift[0], o.grid_shift[1], o.grid_shift[2]};
  if (o.threads < 0) return invalidArgument("threads must be 0 (every core) or positive");
  return Status::ok();
}

InsideRule insideRuleOf(const ResampleOptions& options) {
  return options.inside == Inside::kEvenOdd ? InsideRule::kEvenOdd : InsideRule::kNonZero;
}

}  // namespace mi::api
