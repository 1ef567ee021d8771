// A resampling run split over ranks: processes that each discretize a contiguous range of the
// input's faces, own a contiguous range of the slabs, and give the one output file of rank 0
// (docs/distributed.md). The budgeted run (budget_resample.h) calls this interface where the
// ranks must agree; dist/ implements it over MPI, so that ooc knows nothing of MPI. Every rank
// runs the same budgeted run on its own --max-ram.
//
// Failures. Each call below first agrees with the other ranks that every one of them reached
// it without failure; when one did not, the call returns that rank's Status (the lowest failing
// rank's, its message prefixed "rank N: ") on every rank, and the run unwinds as for a local
// failure. A rank that fails between two calls returns its Status to the caller, which hands it
// to finish(): the other ranks then learn it at their next call. No call waits for a rank that
// has failed, and every wait returns kCancelled once the run's CancelToken is requested.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/line_rule.h"
#include "mi/mesh_sink.h"
#include "mi/mesh_view.h"
#include "mi/ooc/slab_planner.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/pipeline.h"
#include "mi/progress.h"
#include "mi/slab.h"
#include "mi/status.h"

namespace mi::ooc {

class SlabRanks {
 public:
  virtual ~SlabRanks() = default;

  virtual int rank() const = 0;
  virtual int rankCount() const = 0;

  /// This rank's faces among `face_count`: [first, first + count), near-equal contiguous ranges
  /// in rank order.
  std::pair<size_t, size_t> faceRange(size_t face_count) const {
    const size_t ranks = size_t(rankCount());
    // floor(face_count * r / ranks) without overflow.
    const auto at = [&](int r) { return face_count / ranks * size_t(r) + face_count % ranks * size_t(r) / ranks; };
    return {at(rank()), at(rank() + 1) - at(rank())};
  }

  /// Replaces `bounds` by the union of every rank's.
  virtual Status reduceBounds(Aabb& bounds) = 0;
  /// Replaces `load` (estimated on this rank's faces) by the sum over the ranks.
  virtual Status reduceLoad(LayerLoad& load) = 0;
  /// Replaces `plan` by rank 0's, so that every rank cuts the grid alike.
  virtual Status agreePlan(const GridSpec& grid, SlabPlan& plan) = 0;
  /// RAM the rank's message buffers take during the run, to reserve before the slabs are
  /// planned, when every record carries `attribute_bytes` of vertex attributes.
  virtual uint64_t messageBytes(uint32_t attribute_bytes) const = 0;

  /// The resampling pipeline of pipeline.h across the ranks: `faces` (this rank's range)
  /// discretized into `store` (every slab), the records of each slab sent to its owner, each
  /// owner sealing its slabs, rank 0 reconstructing them all in order into `sink` (the sink of
  /// the other ranks receives nothing). `stats` is complete on rank 0.
  virtual Status resample(const MeshView& faces, const GridSpec& grid, const SlabPlan& plan, SpillSlabStore& store,
                          MeshSink& sink, ResampleStats& stats, InsideRule inside, const CancelToken* cancel,
                          RunProgress* progress) = 0;

  /// The outcome of the whole run, the same on every rank: `local` when every rank succeeded
  /// or this one failed first, else the failure the ranks agreed on. Call once, last.
  virtual Status finish(const Status& local) = 0;
};

}  // namespace mi::ooc
