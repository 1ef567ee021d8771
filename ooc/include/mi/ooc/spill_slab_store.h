// The out-of-core SlabStore: records buffered per slab and family, flushed as compressed
// spill frames when the spill-buffer reservation is full, read back when the slab is sealed.
// One SpillManager owns the directory the files live in.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mi/grid.h"
#include "mi/ooc/file_io.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/spill_file.h"
#include "mi/slab.h"
#include "mi/slab_store.h"

namespace mi::ooc {

/// `tmp_dir` itself, or when it is empty the temporary directory of the environment: $TMPDIR
/// when set and not empty, else /tmp. The one default of every mode's --tmp-dir.
std::string tmpDirOrDefault(const std::string& tmp_dir);

/// Owns one private directory "<tmp_dir>/mimesh-<pid>-<n>" with the spill files of a run:
/// their names, the bytes on disk (with an optional cap), and their removal. The directory and
/// everything in it are removed when the manager is destroyed, whether the run succeeded or
/// failed (a cancelled run unwinds through the same path, cancel.h).
class SpillManager {
 public:
  /// Creates the private directory under tmpDirOrDefault(tmp_dir) (which must exist), after removing the
  /// spill directories of dead processes there (stale_temporaries.h). Fails with kIoError
  /// naming `tmp_dir` when it cannot be created (missing, read-only, not a directory).
  /// `disk_cap_bytes` (0 = none) bounds the bytes on disk: a write beyond it fails with
  /// kNoSpace, as a full disk does.
  static Status create(const std::string& tmp_dir, uint64_t disk_cap_bytes, std::unique_ptr<SpillManager>& out);
  ~SpillManager();
  SpillManager(const SpillManager&) = delete;
  SpillManager& operator=(const SpillManager&) = delete;

  const std::string& directory() const { return dir_; }
  /// Path of the spill file of (slab, family).
  std::string filePath(uint32_t slab, Axis family) const;
  /// An unnamed file in the spill directory (O_TMPFILE), for the dereference of an indexed
  /// input (external_dereference.h) or a decompressed input: it has no name to clean up, and
  /// the kernel frees its blocks when the descriptor is closed, also when the process dies.
  /// Its errors call it `what` followed by " in <directory>". kIoError naming the directory
  /// when the file system cannot make one.
  Status createUnnamedFile(const std::string& what, File& out) const;
  /// Charges `bytes` about to be written to the disk cap (kNoSpace beyond it, as a full disk)
  /// and to bytesWritten(); releaseDisk() gives them back when their file is gone. Thread-safe.
  Status chargeDisk(uint64_t bytes);
  void releaseDisk(uint64_t bytes);

  /// Appends a frame to the file of (slab, family), charging it to the disk cap. Thread-safe
  /// across different files; a caller serializes appends to one file.
  Status append(uint32_t slab, Axis family, std::string_view frame);
  /// Reads and removes the file of (slab, family); `bytes` is empty when nothing was spilled.
  Status takeFile(uint32_t slab, Axis family, std::string& bytes);

  uint64_t bytesOnDisk() const { return on_disk_.load(); }
  uint64_t peakBytesOnDisk() const { return peak_on_disk_.load(); }
  uint64_t bytesWritten() const { return written_.load(); }
  uint64_t filesCreated() const { return files_.load(); }

 private:
  SpillManager(std::string dir, uint64_t cap);
  void removeAll();

  std::string dir_;
  uint64_t cap_;
  std::atomic<uint64_t> on_disk_{0}, peak_on_disk_{0}, written_{0}, files_{0};
  std::mutex mutex_;
  std::vector<uint8_t> exists_;  ///< per (slab, family): whether the file was created
};

struct SpillStoreStats {
  uint64_t records_spilled = 0;
  uint64_t frames = 0;
  uint64_t encoded_bytes = 0;   ///< frame bytes written (headers included)
  uint64_t records_in_ram = 0;  ///< records never spilled (taken straight from the buffers)
};

/// A SlabStore that keeps at most `buffer_bytes` of records in RAM (16 B each, plus their
/// attribute bytes) and spills the largest buffers beyond that. With a buffer as large as the
/// whole run, nothing touches the disk and the store behaves as MemorySlabStore.
class SpillSlabStore final : public SlabStore {
 public:
  /// `manager` outlives the store. `grid` and `plan` give each family's line count for checks;
  /// `attribute_stride` is the attribute bytes of every record (0 without attributes).
  SpillSlabStore(const GridSpec& grid, const SlabPlan& plan, SpillManager& manager, uint64_t buffer_bytes,
                 uint32_t attribute_stride = 0);
  ~SpillSlabStore() override;

  /// Thread-safe. Fails with kNoSpace/kIoError from the manager.
  Status append(int slab, Axis family, RecordBatch& records) override;
  /// Fails with kCorruption when a spill file does not read back exactly as written.
  Status take(int slab, Axis family, RecordBatch& out) override;

  SpillStoreStats stats() const;

 private:
  struct Bucket;
  Status flushLargest(std::unique_lock<std::mutex>& lock);
  SpillKey key(int slab, Axis family) const;

  GridSpec grid_;
  SlabPlan plan_;
  SpillManager& manager_;
  const uint32_t stride_;
  const uint64_t buffer_records_;
  mutable std::mutex mutex_;
  uint64_t buffered_records_ = 0;  // allocated in the buckets (capacity), not only filled
  std::vector<std::unique_ptr<Bucket>> buckets_;
  SpillStoreStats stats_;
};

}  // namespace mi::ooc
