#include "progress_line.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

namespace mi::cli {

namespace {

using Clock = std::chrono::steady_clock;

constexpr auto kPoll = std::chrono::milliseconds(20);
constexpr double kTerminalPeriod = 0.1, kLogPeriod = 1.0;
// A stage's rate is shown once it has run this long: the first batches of a stage finish in
// microseconds and would give absurd rates.
constexpr double kRateWarmup = 0.5;
// The ETA of the whole run needs this much of it behind.
constexpr double kEtaWarmupSeconds = 1.0, kEtaWarmupFraction = 0.02;

// Typical share of a run's time per stage (bench/ figures of docs/benchmarks.md, rounded): the
// ETA weighs the stages of the plan with these.
double stageWeight(RunStage s) {
  switch (s) {
    case RunStage::kRead:
      return 2;
    case RunStage::kDereference:
      return 4;
    case RunStage::kScan:
      return 3;
    case RunStage::kPlan:
      return 0.2;
    case RunStage::kDiscretize:
      return 4;
    case RunStage::kReconstruct:
      return 2;
    case RunStage::kCloseHoles:
      return 1;
    case RunStage::kSimplify:
      return 4;
    case RunStage::kWrite:
      return 0.5;
  }
  return 1;
}

// A batch of small meshes goes at thousands of faces a second, a large scan at millions.
std::string faceRate(double per_second) {
  if (per_second >= 1e6) return fmt::format("{:.1f}M faces/s", per_second / 1e6);
  return per_second >= 1e3 ? fmt::format("{:.1f}k faces/s", per_second / 1e3)
                           : fmt::format("{:.0f} faces/s", per_second);
}

std::string rate(RunStage s, double per_second) {
  switch (s) {
    case RunStage::kDiscretize:
    case RunStage::kScan:
      return fmt::format("{:.1f}M faces/s", per_second / 1e6);
    case RunStage::kReconstruct:
      return fmt::format("{:.0f} layers/s", per_second);
    case RunStage::kCloseHoles:
      return fmt::format("{:.0f} loops/s", per_second);
    case RunStage::kRead:
    case RunStage::kDereference:
    case RunStage::kWrite:
      return fmt::format("{:.1f} MiB/s", per_second / (1024.0 * 1024.0));
    default:
      return {};
  }
}

std::string clock(double seconds) {
  const long s = long(seconds + 0.5);
  return s >= 3600 ? fmt::format("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
                   : fmt::format("{}:{:02}", s / 60, s % 60);
}

}  // namespace

ProgressLine::Mode ProgressLine::modeFor(bool quiet, bool forced) {
  if (quiet) return Mode::kOff;
  if (::isatty(STDERR_FILENO)) return Mode::kTerminal;
  return forced ? Mode::kLog : Mode::kOff;
}

ProgressLine::ProgressLine(Mode mode, std::optional<BatchPosition> batch) : mode_(mode), batch_(std::move(batch)) {
  if (mode_ != Mode::kOff) thread_ = std::thread([this] { loop(); });
}

void ProgressLine::finish() {
  stop_ = true;
  if (!thread_.joinable()) return;
  thread_.join();
  if (mode_ == Mode::kTerminal) std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
}

void ProgressLine::loop() {
  const auto run_start = Clock::now();
  auto stage_start = run_start;
  auto drawn = run_start - std::chrono::hours(1);
  uint32_t entered = 0, shown_mask = 0;
  const double period = mode_ == Mode::kTerminal ? kTerminalPeriod : kLogPeriod;
  const std::string head =
      batch_ ? fmt::format("mimesh batch {}/{} done  {} ", batch_->done, batch_->total, batch_->name) : "mimesh ";
  // In a batch the clock is the batch's.
  const double elapsed_before = batch_ ? std::chrono::duration<double>(run_start - batch_->start).count() : 0.0;
  auto emit = [&](const std::string& line) {
    if (mode_ == Mode::kTerminal) std::fprintf(stderr, "\r\033[K%s", line.c_str());
    else std::fprintf(stderr, "%s\n", line.c_str());
    std::fflush(stderr);
  };
  // After finish() one more pass: a stage entered since the last poll (often the short last
  // one, writing) still gets its frame.
  for (bool last = false; !last;) {
    std::this_thread::sleep_for(kPoll);
    last = stop_;
    const RunProgress::Snapshot p = progress_.snapshot();
    if (p.stage < 0) continue;
    const auto now = Clock::now();
    const double run_elapsed = std::chrono::duration<double>(now - run_start).count();
    const double elapsed = elapsed_before + run_elapsed;
    const bool new_stage = p.entered != entered;
    if (new_stage) {
      entered = p.entered;
      stage_start = now;
      // Stages that began and ended between two polls still get their line.
      for (int i = 0; i < p.stage; ++i)
        if ((p.entered_mask >> i & 1) && !(shown_mask >> i & 1))
          emit(fmt::format("{}[{}/{}] {} done  elapsed {}", head, i + 1, p.stages, runStageName(progress_.planned(i)),
                           clock(elapsed)));
      shown_mask = p.entered_mask;
    }
    if (!new_stage && std::chrono::duration<double>(now - drawn).count() < period) continue;
    drawn = now;

    const double fraction = p.total > 0 ? std::min(1.0, double(p.done) / double(p.total)) : 0.0;
    const double stage_seconds = std::chrono::duration<double>(now - stage_start).count();
    std::string line = fmt::format("{}[{}/{}] {}", head, p.stage + 1, p.stages, runStageName(p.current));
    if (p.total > 0) line += fmt::format(" {:3.0f}%", 100 * fraction);
    if (batch_) {
      if (batch_->seconds_run > 0) line += "  " + faceRate(double(batch_->faces_run) / batch_->seconds_run);
    } else if (p.total > 0 && stage_seconds >= kRateWarmup && p.done > 0) {
      const std::string r = rate(p.current, double(p.done) / stage_seconds);
      if (!r.empty()) line += "  " + r;
    }
    line += "  elapsed " + clock(elapsed);
    // Whole-run position: the finished stages' weights plus the current one's share.
    double behind = 0, all = 0;
    for (int i = 0; i < p.stages; ++i) {
      const double w = stageWeight(progress_.planned(i));
      all += w;
      if (i < p.stage) behind += w;
      else if (i == p.stage) behind += w * fraction;
    }
    const double done_share = all > 0 ? behind / all : 0;
    if (batch_) {
      // The batch's input bytes stand for its work: seconds per byte so far, this mesh's share
      // included, times the bytes still ahead.
      const double bytes_behind = double(batch_->bytes_run) + done_share * double(batch_->bytes_current);
      const double bytes_ahead = double(batch_->bytes_after) + (1 - done_share) * double(batch_->bytes_current);
      const double seconds_behind = batch_->seconds_run + run_elapsed;
      if (seconds_behind >= kEtaWarmupSeconds && bytes_behind >= kEtaWarmupFraction * (bytes_behind + bytes_ahead))
        line += "  ETA " + clock(seconds_behind / bytes_behind * bytes_ahead);
    } else if (elapsed >= kEtaWarmupSeconds && done_share >= kEtaWarmupFraction) {
      line += "  ETA " + clock(elapsed * (1 - done_share) / done_share);
    }
    emit(line);
  }
}

}  // namespace mi::cli
