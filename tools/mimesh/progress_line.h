// The progress line of a run: one line on stderr, redrawn at most ten times a second while a
// run goes, with the stage and its number in the run's plan, the percent of that stage's
// work, its rate once warmed up, the elapsed time and the ETA of the whole run. In a batch the
// line also says where the batch is: meshes done of the total, its faces per second and its ETA.
#pragma once

#include <atomic>
#include <chrono>
#include <optional>
#include <string>
#include <thread>

#include "mi/progress.h"

namespace mi::cli {

/// Where a batch stands as one of its meshes starts (batch_command.cpp). Fixed for the mesh:
/// the batch thread fills it before the mesh's line starts and after the previous one ended.
struct BatchPosition {
  std::string name;                             ///< the mesh being run
  int done = 0, total = 0;                      ///< meshes finished (run, skipped or failed) and in all
  std::chrono::steady_clock::time_point start;  ///< of the batch
  double seconds_run = 0;                       ///< spent on the meshes run so far
  uint64_t bytes_run = 0, faces_run = 0;        ///< input of those meshes
  uint64_t bytes_current = 0, bytes_after = 0;  ///< input of this mesh, and of the meshes still to run after it
};

class ProgressLine {
 public:
  /// kTerminal redraws one line in place; kLog writes a line per second and per stage (for
  /// --progress when stderr is not a terminal); kOff draws nothing.
  enum class Mode { kOff, kTerminal, kLog };
  /// The mode for a run: off with -q, else a terminal line when stderr is one, else off unless
  /// --progress forces the log mode.
  static Mode modeFor(bool quiet, bool forced);

  /// With `batch`, every line opens with the batch's position and gives its rate and ETA.
  explicit ProgressLine(Mode mode, std::optional<BatchPosition> batch = std::nullopt);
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
  const std::optional<BatchPosition> batch_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace mi::cli
