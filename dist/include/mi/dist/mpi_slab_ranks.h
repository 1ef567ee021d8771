// The ranks of an MPI job as the budgeted run's SlabRanks (ooc/slab_ranks.h): one mesh
// resampled by every rank of MPI_COMM_WORLD, the output written by rank 0, its bytes those of
// the single-process run (docs/distributed.md).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <optional>
#include <vector>

#include "mi/ooc/slab_ranks.h"

namespace mi::dist {

/// What one rank did, for the report of rank 0.
struct RankFigures {
  int rank = 0;
  uint64_t faces = 0;                ///< faces it discretized
  int first_slab = 0, end_slab = 0;  ///< the slabs it owned
  uint64_t records_sent = 0;         ///< intercept records routed to the owners of their slabs
  uint64_t record_bytes_sent = 0;    ///< the messages that carried them (16 B per record and message)
  uint64_t slab_bytes_sent = 0;      ///< sealed slab tables sent to rank 0
  uint64_t messages = 0;
  uint64_t records_spilled = 0;  ///< by its spill store (its faces' records, then its slabs')
  uint64_t peak_rss_bytes = 0;   ///< at the end of its part of the run
  double discretize_seconds = 0, exchange_seconds = 0, seal_send_seconds = 0;
};

class MpiSlabRanks final : public ooc::SlabRanks {
 public:
  /// Over MPI_COMM_WORLD (an MpiSession must be active). Every wait ends with kCancelled once
  /// `cancel` (may be null; outlives this) is requested.
  explicit MpiSlabRanks(const CancelToken* cancel);
  ~MpiSlabRanks() override;

  int rank() const override { return rank_; }
  int rankCount() const override { return ranks_; }
  Status reduceBounds(Aabb& bounds) override;
  Status reduceLoad(ooc::LayerLoad& load) override;
  Status agreePlan(const GridSpec& grid, SlabPlan& plan) override;
  uint64_t messageBytes(uint32_t attribute_bytes) const override;
  Status resample(const MeshView& faces, const GridSpec& grid, const SlabPlan& plan, ooc::SpillSlabStore& store,
                  MeshSink& sink, ResampleStats& stats, InsideRule inside, const CancelToken* cancel,
                  RunProgress* progress) override;
  Status finish(const Status& local) override;

  /// Every rank's figures, in rank order, on rank 0 after resample() (empty elsewhere).
  const std::vector<RankFigures>& figures() const { return figures_; }

 private:
  /// agree() of mpi_wait.h, remembering a failure: once the ranks know of one, every later
  /// call returns it without communicating.
  Status agreeOn(const Status& local);

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, ranks_ = 1;
  const CancelToken* cancel_;
  std::optional<Status> failure_;
  std::vector<RankFigures> figures_;
};

}  // namespace mi::dist
