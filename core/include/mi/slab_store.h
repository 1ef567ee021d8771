// Where discretized intercepts wait for their slab to be reconstructed. The pipeline talks to
// this interface only; whether a slab's records stay in RAM or go to a spill file is the
// store's business.
#pragma once

#include <array>
#include <mutex>
#include <vector>

#include "mi/intercept.h"
#include "mi/status.h"

namespace mi {

class SlabStore {
 public:
  virtual ~SlabStore() = default;
  /// Adds records of one line family to a slab; `records` is left empty. Thread-safe.
  virtual Status append(int slab, Axis family, RecordBatch& records) = 0;
  /// Moves every record of the slab's family into `out` (any order, each payload with its
  /// record). Called once per slab and family, after the last append.
  virtual Status take(int slab, Axis family, RecordBatch& out) = 0;
};

/// The store of the in-memory run: every slab stays in RAM.
class MemorySlabStore final : public SlabStore {
 public:
  explicit MemorySlabStore(int slab_count) : slabs_(size_t(slab_count)) {}

  Status append(int slab, Axis family, RecordBatch& records) override {
    std::lock_guard lock(mutex_);
    slabs_[size_t(slab)][size_t(family)].append(records);
    return Status::ok();
  }
  Status take(int slab, Axis family, RecordBatch& out) override {
    std::lock_guard lock(mutex_);
    out = std::move(slabs_[size_t(slab)][size_t(family)]);
    slabs_[size_t(slab)][size_t(family)] = {};
    return Status::ok();
  }

 private:
  std::mutex mutex_;
  std::vector<std::array<RecordBatch, kAxisCount>> slabs_;
};

}  // namespace mi
