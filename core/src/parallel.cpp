#include "mi/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

namespace mi {

ThreadLimit::ThreadLimit(int threads)
    : control_(threads > 0 ? new tbb::global_control(tbb::global_control::max_allowed_parallelism, size_t(threads))
                           : nullptr) {}

ThreadLimit::~ThreadLimit() { delete static_cast<tbb::global_control*>(control_); }

void forEachRange(size_t begin, size_t end, size_t grain, const std::function<void(size_t, size_t)>& body) {
  if (end <= begin) return;
  if (end - begin <= grain) {
    body(begin, end);
    return;
  }
  // simple_partitioner: subranges never exceed the grain, so a body's scratch (a batch of
  // decoded faces, the mapped pages behind it) is bounded by the grain, not by the input size.
  tbb::parallel_for(
      tbb::blocked_range<size_t>(begin, end, grain),
      [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); }, tbb::simple_partitioner());
}

Status forEachRange(size_t begin, size_t end, size_t grain, const CancelToken* cancel,
                    const std::function<void(size_t, size_t)>& body) {
  if (!cancel) {
    forEachRange(begin, end, grain, body);
    return Status::ok();
  }
  forEachRange(begin, end, grain, [&](size_t lo, size_t hi) {
    if (!cancel->requested()) body(lo, hi);
  });
  return checkCancel(cancel);
}

}  // namespace mi
