// A batch of whole meshes shared out over ranks: processes that each take the next mesh of the
// batch's order nobody has taken yet when they are free, and hand their summary rows to rank 0,
// which writes the one summary (docs/batch.md, "Under mpirun"). The batch command calls this
// interface where the ranks must agree; dist/ implements it over MPI, so that the tools and
// ooc know nothing of MPI.
//
// Failures. agree() and gatherRows() are collective: every rank calls them, in the same order.
// claim() is not: a rank calls it whenever it is free, as often as it is free. Every wait
// returns kCancelled once the batch's CancelToken is requested.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "mi/status.h"

namespace mi::ooc {

class BatchRanks {
 public:
  virtual ~BatchRanks() = default;

  virtual int rank() const = 0;
  virtual int rankCount() const = 0;

  /// Ok on every rank when every rank's `local` is ok, else the failure of the lowest failing
  /// rank (its message prefixed "rank N: ") on every rank. Collective.
  virtual Status agree(const Status& local) = 0;

  /// The next position of the batch's order no rank has claimed yet, counted from 0 over the
  /// whole job; a position >= the batch's size means the batch is all claimed. Each position
  /// goes to exactly one call of one rank.
  virtual Status claim(size_t& position) = 0;

  /// `rows` holds this rank's (position, text) pairs; on rank 0 it is replaced by every rank's,
  /// sorted by position, and emptied elsewhere. Collective.
  virtual Status gatherRows(std::vector<std::pair<size_t, std::string>>& rows) = 0;
};

}  // namespace mi::ooc
