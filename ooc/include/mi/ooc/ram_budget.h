// The RAM budget of a run (--max-ram): a limit, move-only reservations tagged by what they
// hold, and the size estimates the slab planner uses before anything is allocated.
//
// The limit covers the whole process as getrusage reports it (peak resident set size, mapped
// file pages included). The budget therefore starts with a reservation for the process itself
// (code, libraries, thread stacks, allocator slack) and every stage reserves its working set
// before it allocates it. See docs/memory_model.md.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>

#include "mi/grid.h"
#include "mi/status.h"

namespace mi::ooc {

/// Parses a byte size: a decimal number (fractions allowed) with an optional binary suffix
/// K, M, G or T (powers of 1024, case-insensitive, an optional trailing 'B' or 'iB'):
/// "256M", "4G", "1.5G", "65536". Fails with kInvalidArgument quoting `text` for anything
/// else, for zero, and for sizes of 2^63 bytes or more.
Status parseByteSize(std::string_view text, uint64_t& bytes);

/// "256.0 MiB"-style rendering for messages; exact multiples print without a fraction ("256M").
std::string formatByteSize(uint64_t bytes);

/// The budget used when --max-ram is not given: half of the memory the kernel reports as
/// available (MemAvailable of /proc/meminfo, else physical pages), at least 64 MiB.
uint64_t defaultRamBudgetBytes();

/// What a reservation holds; used in messages and in the accounting of a run.
enum class MemoryTag {
  kProcess,       ///< code, libraries, stacks, allocator slack
  kInputPages,    ///< mapped input pages resident at once (window per thread, vertex array)
  kDiscretize,    ///< per-thread triangle batches and per-slab record buffers
  kSpillBuffers,  ///< records waiting in the spill store before they are flushed
  kSlab,          ///< the intercept tables of the slab being sealed and reconstructed
  kOutput,        ///< writer buffers and the reconstructor's shared-plane vertex ids
  kMessages,      ///< message buffers of a run split over ranks (slab_ranks.h)
};

const char* memoryTagName(MemoryTag tag);

class RamBudget;

/// Bytes held against a RamBudget until the reservation is released or destroyed. Move-only.
class Reservation {
 public:
  Reservation() = default;
  Reservation(Reservation&& other) noexcept;
  Reservation& operator=(Reservation&& other) noexcept;
  Reservation(const Reservation&) = delete;
  Reservation& operator=(const Reservation&) = delete;
  ~Reservation() { release(); }

  uint64_t bytes() const { return bytes_; }
  MemoryTag tag() const { return tag_; }
  /// Returns the bytes to the budget.
  void release();

 private:
  friend class RamBudget;
  RamBudget* budget_ = nullptr;
  MemoryTag tag_ = MemoryTag::kProcess;
  uint64_t bytes_ = 0;
};

/// A byte limit shared by the stages of one run. Thread-safe.
class RamBudget {
 public:
  explicit RamBudget(uint64_t limit_bytes) : limit_(limit_bytes) {}

  uint64_t limitBytes() const { return limit_; }
  uint64_t reservedBytes() const;
  uint64_t peakReservedBytes() const;
  uint64_t availableBytes() const;

  /// Reserves `bytes` for `tag` into `out` (which must be empty). Fails with kBudgetExceeded,
  /// naming the tag, the request and what is left, when the limit would be passed.
  Status reserve(MemoryTag tag, uint64_t bytes, Reservation& out);

 private:
  friend class Reservation;
  void give(uint64_t bytes);

  const uint64_t limit_;
  mutable std::mutex mutex_;
  uint64_t reserved_ = 0;
  uint64_t peak_ = 0;
};

/// What the process holds before any stage allocates, from /proc/self/smaps: the code and
/// read-only data of the executable and of the libraries loaded with it at their whole size (how
/// many of those pages are resident depends on the page cache, so that a measure of them would
/// make the plan vary from run to run), every other mapping but the main stack as resident,
/// plus 256 KiB of main stack and allocator and stack slack for `threads` workers. Without
/// /proc/self/smaps: the resident size (statm) plus 2 MiB.
uint64_t estimateProcessBytes(int threads);

/// Working set of the discretizer: per thread a batch of triangles, its record buffers and
/// one counter per Z line; with `attribute_bytes` per vertex, the batch's corner attributes
/// and the records' payloads too.
uint64_t estimateDiscretizeBytes(const GridSpec& grid, int threads, uint32_t attribute_bytes = 0);

/// Per line of a slab (every Z line of the grid, the X and Y lines of its planes): the line
/// offsets of the sealed tables plus what the sources that build tables line by line (booleans,
/// CSG nodes and fields) keep per line.
inline constexpr uint32_t kSlabBytesPerLine = 12;
/// Per line of a resample's slab (MeshSlabSource, sealed by buildFamilyTable): the offsets alone.
inline constexpr uint32_t kSealedSlabBytesPerLine = 4;

/// Bytes needed to seal and reconstruct one slab of `layers` cell layers holding
/// `intercepts` intercept records (all three families): the records as read back (16 B),
/// the sorted tables (8 B), `bytes_per_line` per line of the three families; with
/// `attribute_bytes` per record, their payload as read back and in the tables.
uint64_t estimateSlabBytes(const GridSpec& grid, int32_t layers, uint64_t intercepts, uint32_t attribute_bytes = 0,
                           uint32_t bytes_per_line = kSlabBytesPerLine);

/// What the reconstructor keeps for the hole closer from one node plane while the slab above it
/// is sealed: every triangle with a corner on the plane (ids and positions, 84 B; measured two
/// per intercept of the plane), until the non-canonical cells above the plane are known
/// (reconstruct.h, deferred_triangles_). `plane_intercepts`: the X and Y records of the plane.
uint64_t estimateKeptSurfaceBytes(uint64_t plane_intercepts);

/// Output side: the reconstructor's vertex ids of one shared plane and the writer's buffers.
uint64_t estimateOutputBytes(const GridSpec& grid);

}  // namespace mi::ooc
