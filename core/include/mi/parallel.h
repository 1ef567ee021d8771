// The one thin layer over oneTBB: every parallel loop in mimesh goes through here, so the
// thread count is set in one place and a stage can be made serial for debugging.
#pragma once

#include <tbb/enumerable_thread_specific.h>

#include <cstddef>
#include <functional>

#include "mi/cancel.h"

namespace mi {

/// Limits the threads used by every parallel stage for the lifetime of the object
/// (0 = all cores). Output never depends on the thread count.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

 private:
  void* control_;
};

/// Calls body(lo, hi) on disjoint subranges covering [begin, end), in parallel when the range
/// is larger than one grain. No subrange holds more than `grain` elements (the out-of-core
/// stages size their per-batch memory by it). The body must not throw and must not depend on which subranges
/// run together: callers merge results by index, never by completion order.
void forEachRange(size_t begin, size_t end, size_t grain, const std::function<void(size_t, size_t)>& body);

/// forEachRange that stops handing out subranges once `cancel` is requested: each body call
/// first checks the token, so a cancelled stage returns within one batch per thread.
/// Returns kCancelled when the token was requested, whether or not every subrange ran.
Status forEachRange(size_t begin, size_t end, size_t grain, const CancelToken* cancel,
                    const std::function<void(size_t, size_t)>& body);

/// Scratch state private to each worker thread (reused across the ranges it runs).
template <class T>
using PerThread = tbb::enumerable_thread_specific<T>;

}  // namespace mi
