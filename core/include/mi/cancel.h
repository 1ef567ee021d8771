// Cancellation of a run. The caller owns a CancelToken and hands every stage a pointer to it
// in that stage's options (null: the run cannot be cancelled); each stage checks it at least
// once per batch of work (a range of faces, a row of nodes, a layer of cells, a hole loop, a
// chunk of output) and returns kCancelled, so the run unwinds through the usual error path
// and every destructor removes its temporary files. The library never installs signal
// handlers: a tool that wants Ctrl-C to cancel sets the token from its own handler.
#pragma once

#include <atomic>

#include "mi/status.h"

namespace mi {

class CancelToken {
 public:
  /// Asks every stage holding the token to stop. Async-signal-safe (a lock-free store).
  void request() noexcept { requested_.store(true, std::memory_order_relaxed); }
  bool requested() const noexcept { return requested_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> requested_{false};
  static_assert(std::atomic<bool>::is_always_lock_free, "request() must be async-signal-safe");
};

/// kCancelled when `token` is set and was requested; ok otherwise (also for a null token).
inline Status checkCancel(const CancelToken* token) {
  if (token && token->requested()) return {StatusCode::kCancelled, "interrupted"};
  return Status::ok();
}

}  // namespace mi
