#include "mi/progress.h"

#include <algorithm>

namespace mi {

const char* runStageName(RunStage stage) {
  switch (stage) {
    case RunStage::kRead:
      return "read";
    case RunStage::kDereference:
      return "dereference";
    case RunStage::kScan:
      return "scan";
    case RunStage::kPlan:
      return "plan";
    case RunStage::kDiscretize:
      return "discretize";
    case RunStage::kReconstruct:
      return "reconstruct";
    case RunStage::kCloseHoles:
      return "close holes";
    case RunStage::kSimplify:
      return "simplify";
    case RunStage::kWrite:
      return "write";
  }
  return "?";
}

void RunProgress::plan(std::initializer_list<RunStage> stages) {
  for (RunStage s : stages)
    if (head_count_ + tail_count_ < kMaxPlan) head_[head_count_++] = uint8_t(s);
  publishPlan();
}

void RunProgress::planLast(std::initializer_list<RunStage> stages) {
  for (RunStage s : stages)
    if (head_count_ + tail_count_ < kMaxPlan) tail_[tail_count_++] = uint8_t(s);
  publishPlan();
}

void RunProgress::publishPlan() {
  for (int i = 0; i < head_count_; ++i) plan_[i].store(head_[i], std::memory_order_relaxed);
  for (int i = 0; i < tail_count_; ++i) plan_[head_count_ + i].store(tail_[i], std::memory_order_relaxed);
  planned_.store(head_count_ + tail_count_, std::memory_order_release);
}

void RunProgress::begin(RunStage stage, uint64_t total) {
  // The first planned slot of this stage after the current one: a plan may name a stage twice
  // (a boolean discretizes each operand).
  const int n = planned_.load(std::memory_order_acquire);
  int index = stage_.load(std::memory_order_relaxed) + 1;
  while (index < n && RunStage(plan_[index].load(std::memory_order_relaxed)) != stage) ++index;
  if (index >= n) {
    // Not planned: add it, so the reader still shows it.
    plan({stage});
    index = std::min(head_count_ - 1, planned_.load(std::memory_order_relaxed) - 1);
  }
  total_.store(total, std::memory_order_relaxed);
  done_.store(0, std::memory_order_relaxed);
  stage_.store(index, std::memory_order_release);
  entered_mask_.fetch_or(uint32_t(1) << index, std::memory_order_release);
  entered_.fetch_add(1, std::memory_order_release);
}

RunProgress::Snapshot RunProgress::snapshot() const {
  Snapshot s;
  s.entered = entered_.load(std::memory_order_acquire);
  s.entered_mask = entered_mask_.load(std::memory_order_acquire);
  s.stage = stage_.load(std::memory_order_acquire);
  s.stages = planned_.load(std::memory_order_acquire);
  if (s.stage >= 0 && s.stage < s.stages) s.current = planned(s.stage);
  s.total = total_.load(std::memory_order_relaxed);
  s.done = done_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace mi
