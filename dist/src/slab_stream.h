// Sealed slabs on their way to rank 0, which reconstructs them all in order: every other
// rank seals its own slabs (in order, one at a time) and sends each as soon as rank 0 asks
// for it, so sealing on the owners overlaps the reconstruction of the slabs before.
#pragma once

#include <mpi.h>

#include <vector>

#include "mi/cancel.h"
#include "mi/slab_source.h"
#include "mi/status.h"
#include "record_exchange.h"

namespace mi::dist::detail {

/// On a rank other than 0: seals each slab this rank owns from `source` and sends it to rank 0.
/// A slab that fails to seal is sent as its failure instead, and ends the stream (rank 0 then
/// stops asking this rank); that failure is returned.
Status sendOwnedSlabs(MPI_Comm comm, const SlabOwners& owners, SlabSource& source, const CancelToken* cancel,
                      Traffic& traffic);

/// Rank 0's source: its own slabs from `own`, the others received from their owners.
class RankedSlabSource final : public SlabSource {
 public:
  RankedSlabSource(MPI_Comm comm, const SlabOwners& owners, SlabSource& own, const CancelToken* cancel)
      : comm_(comm), owners_(owners), own_(own), cancel_(cancel), failed_(size_t(owners.rankCount()), 0) {}

  /// A failure sent by the slab's owner comes back as "rank N: <its message>".
  Status slab(int slab, SlabTables& out) override;
  const AttributeLayout& attributeLayout() const override { return own_.attributeLayout(); }

  /// After the reconstruction stopped early: receives and drops the slabs the other ranks
  /// still send, so that none of them waits for ever.
  Status drain();

 private:
  Status receive(int slab, SlabTables& out);

  MPI_Comm comm_;
  const SlabOwners& owners_;
  SlabSource& own_;
  const CancelToken* cancel_;
  int next_ = 0;                 ///< the next slab to give
  std::vector<uint8_t> failed_;  ///< per rank: its stream ended with a failure
};

}  // namespace mi::dist::detail
