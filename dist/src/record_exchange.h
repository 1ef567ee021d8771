// Routing of intercept records to the rank that owns their slab, after every rank has
// discretized its faces into its own store (one store per rank holding every slab).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <mutex>
#include <vector>

#include "mi/cancel.h"
#include "mi/slab_store.h"
#include "mi/status.h"

namespace mi::dist::detail {

/// Contiguous runs of slabs per rank, near-equal in slab count: rank r owns [first(r), first(r + 1)).
class SlabOwners {
 public:
  SlabOwners(int slab_count, int rank_count) : slabs_(slab_count), ranks_(rank_count) {}
  int first(int rank) const { return int(int64_t(slabs_) * rank / ranks_); }
  int ownerOf(int slab) const {
    int r = int(int64_t(slab) * ranks_ / slabs_);  // first(r) <= slab within one step
    while (first(r + 1) <= slab) ++r;
    while (first(r) > slab) --r;
    return r;
  }
  int slabCount() const { return slabs_; }
  int rankCount() const { return ranks_; }

 private:
  int slabs_, ranks_;
};

/// The store a rank discretizes into: every record goes to the run's store, and the Z-line
/// records of the slabs this rank owns are also summed per Z line, as the windings the slabs
/// carry from rank to rank (line_rule.h) without a second pass over the records.
class OwnedWindingStore final : public SlabStore {
 public:
  OwnedWindingStore(SlabStore& inner, int first_owned, int end_owned, size_t z_lines)
      : inner_(inner), first_(first_owned), end_(end_owned), z_sums_(z_lines, 0) {}

  Status append(int slab, Axis family, RecordBatch& records) override;
  Status take(int slab, Axis family, RecordBatch& out) override { return inner_.take(slab, family, out); }

  /// Winding change of each Z line over the owned slabs, all ranks' records appended so far.
  std::vector<int32_t>& zSums() { return z_sums_; }

 private:
  SlabStore& inner_;
  const int first_, end_;
  std::mutex mutex_;
  std::vector<int32_t> z_sums_;
};

/// What a rank sent to the others.
struct Traffic {
  uint64_t records_sent = 0;  ///< intercept records routed to another rank's slabs
  uint64_t record_bytes_sent = 0;
  uint64_t slab_bytes_sent = 0;  ///< sealed slab tables sent to rank 0
  uint64_t messages = 0;
};

/// Records per exchange message: the rank's two message buffers take this many records with
/// their payloads (`stride` attribute bytes each) twice.
inline constexpr uint64_t kExchangeRecords = uint64_t(1) << 15;
uint64_t exchangeBufferBytes(uint32_t stride);

/// Moves every record of `store` whose slab another rank owns to that rank's store, in R - 1
/// pairwise rounds (round j: to rank + j, from rank - j), each a stream of messages of at most
/// kExchangeRecords records (with their `stride` payload bytes each); a rank holds one (slab, family) taken from its
/// store and two message buffers at a time. A local failure (a spill file that does not read back, a full disk) ends
/// this rank's sending early and drops what it still receives, so the peers never wait; it is returned at the end.
/// kCancelled at once when `cancel` is requested.
Status exchangeRecords(MPI_Comm comm, const SlabOwners& owners, SlabStore& store, uint32_t stride,
                       const CancelToken* cancel, Traffic& traffic);

}  // namespace mi::dist::detail
