// The one timer behind every "seconds" figure of a run (stage statistics, reports, summaries).
#pragma once

#include <chrono>

namespace mi {

/// Seconds of the steady clock since `start`.
inline double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace mi
