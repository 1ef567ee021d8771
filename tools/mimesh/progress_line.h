// The progress line of a run: one line on stderr, redrawn at most ten times a second while a
// run goes, with the stage and its number in the run's plan, the percent of that stage's
// work, its rate once warmed up, the elapsed time and the ETA of the whole run.
#pragma once

#include <atomic>
#include <thread>

#include "mi/progress.h"

namespace mi::cli {

class ProgressLine {
 public:
  /// kTerminal redraws one line in place; kLog writes a line per second and per stage (for
  /// --progress when stderr is not a terminal); kOff draws nothing.
  enum class Mode { kOff, kTerminal, kLog };
  /// The mode for a run: off with -q, else a terminal line when stderr is one, else off unless
  /// --progress forces the log mode.
  static Mode modeFor(bool quiet, bool forced);

  explicit ProgressLine(Mode mode);
  /// The counters the run publishes to (hand it to the library's options).
  RunProgress& progress() { return progress_; }
  /// Stops drawing and clears the terminal line (before a summary is printed); idempotent.
  void finish();
  ~ProgressLine() { finish(); }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

 private:
  void loop();

  RunProgress progress_;
  const Mode mode_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace mi::cli
