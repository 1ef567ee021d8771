// The ranks of an MPI job as the batch's BatchRanks (ooc/batch_ranks.h): the next unclaimed
// position comes from a counter in a one-sided window of rank 0 (MPI_Fetch_and_op), the rows
// travel to rank 0 at the end.
#pragma once

#include <mpi.h>

#include <cstdint>

#include "mi/cancel.h"
#include "mi/ooc/batch_ranks.h"

namespace mi::dist {

class MpiBatchRanks final : public ooc::BatchRanks {
 public:
  /// Over MPI_COMM_WORLD (an MpiSession must be active); collective, as it creates the window.
  /// Every wait ends with kCancelled once `cancel` (may be null; outlives this) is requested.
  explicit MpiBatchRanks(const CancelToken* cancel);
  /// Frees the window (collective) unless the token was requested: a rank interrupted leaves
  /// without waiting for the others (MpiSession::abandon).
  ~MpiBatchRanks() override;
  MpiBatchRanks(const MpiBatchRanks&) = delete;
  MpiBatchRanks& operator=(const MpiBatchRanks&) = delete;

  int rank() const override { return rank_; }
  int rankCount() const override { return ranks_; }
  Status agree(const Status& local) override;
  Status claim(size_t& position) override;
  Status gatherRows(std::vector<std::pair<size_t, std::string>>& rows) override;

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  MPI_Win window_ = MPI_WIN_NULL;
  int64_t* counter_ = nullptr;  ///< in the window; rank 0's is the one every rank claims from
  int rank_ = 0, ranks_ = 1;
  const CancelToken* cancel_;
};

}  // namespace mi::dist
