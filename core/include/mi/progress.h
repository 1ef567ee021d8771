// Where a run is, for a reader on another thread (a terminal progress line, a GUI, a Python
// callback). Stages publish their position with relaxed atomic stores once per batch of work;
// nothing ever waits on the reader. A run announces the stages it will go through (its plan)
// when it starts, so a reader can say "stage 3 of 6" and weigh the whole run.
#pragma once

#include <atomic>
#include <cstdint>
#include <initializer_list>

namespace mi {

enum class RunStage : uint8_t {
  kRead,         ///< an input read whole into RAM (not mappable)
  kDereference,  ///< indexed faces resolved to coordinates out of core
  kScan,         ///< bounds and grid
  kPlan,         ///< slab plan from the RAM budget
  kDiscretize,   ///< intercepts of every face (units: faces)
  kReconstruct,  ///< sealing and triangulating the cell layers (units: cell layers)
  kCloseHoles,   ///< closing the holes of non-canonical cells (units: hole loops)
  kSimplify,     ///< the in-core simplifier after MI
  kWrite,        ///< the output file completed (units: bytes)
};
inline constexpr int kRunStageCount = 9;

const char* runStageName(RunStage stage);

class RunProgress {
 public:
  /// Appends stages to the plan, in the order the run takes them, before those of planLast
  /// (at most 2 * kRunStageCount in all). Called by the thread that runs the stages.
  void plan(std::initializer_list<RunStage> stages);
  /// Stages a caller runs after the library's run (simplify, write): they stay at the end of
  /// the plan whatever the run plans later.
  void planLast(std::initializer_list<RunStage> stages);
  /// Enters `stage` with `total` units of work (0: unknown); done goes back to 0.
  void begin(RunStage stage, uint64_t total);
  /// Adds `units` of work done in the current stage. Thread-safe, lock-free.
  void advance(uint64_t units) { done_.fetch_add(units, std::memory_order_relaxed); }

  struct Snapshot {
    int stage = -1;  ///< index in the plan of the current stage; -1 before the first
    int stages = 0;  ///< stages in the plan
    RunStage current = RunStage::kRead;
    uint64_t done = 0, total = 0;
    uint32_t entered = 0;       ///< number of begin() calls so far (a reader sees every change)
    uint32_t entered_mask = 0;  ///< bit i: plan stage i was entered (however briefly)
  };
  Snapshot snapshot() const;
  /// The plan's stage at `index` (index < snapshot().stages).
  RunStage planned(int index) const { return RunStage(plan_[index].load(std::memory_order_relaxed)); }

 private:
  static constexpr int kMaxPlan = 2 * kRunStageCount;
  void publishPlan();
  // Owned by the running thread: the run's stages and the caller's last ones.
  uint8_t head_[kMaxPlan] = {}, tail_[kMaxPlan] = {};
  int head_count_ = 0, tail_count_ = 0;
  // What a reader sees: head then tail.
  std::atomic<uint8_t> plan_[kMaxPlan] = {};
  std::atomic<int> planned_{0}, stage_{-1};
  std::atomic<uint64_t> done_{0}, total_{0};
  std::atomic<uint32_t> entered_{0}, entered_mask_{0};
  static_assert(kMaxPlan <= 32, "entered_mask_ has a bit per plan stage");
};

/// begin() and advance() on a progress that may be null (a run nobody watches).
inline void beginStage(RunProgress* p, RunStage stage, uint64_t total) {
  if (p) p->begin(stage, total);
}
inline void advanceStage(RunProgress* p, uint64_t units) {
  if (p) p->advance(units);
}

}  // namespace mi
