#include "mi/ooc/spill_slab_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>

#include "mi/ooc/stale_temporaries.h"

namespace mi::ooc {

namespace {

constexpr char kFamilyLetter[kAxisCount] = {'x', 'y', 'z'};

std::atomic<uint64_t> g_dir_counter{0};

}  // namespace

SpillManager::SpillManager(std::string dir, uint64_t cap) : dir_(std::move(dir)), cap_(cap) {}

std::string tmpDirOrDefault(const std::string& tmp_dir) {
  if (!tmp_dir.empty()) return tmp_dir;
  const char* env = std::getenv("TMPDIR");
  return env && *env ? env : "/tmp";
}

Status SpillManager::create(const std::string& requested_tmp_dir, uint64_t disk_cap_bytes,
                            std::unique_ptr<SpillManager>& out) {
  const std::string tmp_dir = tmpDirOrDefault(requested_tmp_dir);
  struct stat st {};
  if (::stat(tmp_dir.c_str(), &st) != 0) return ioError("temporary directory " + tmp_dir + ": " + std::strerror(errno));
  if (!S_ISDIR(st.st_mode)) return ioError("temporary directory " + tmp_dir + ": not a directory");
  removeStaleSpillDirectories(tmp_dir);
  const std::string dir = spillDirectoryPath(tmp_dir, ::getpid(), g_dir_counter.fetch_add(1));
  if (dir.size() + 32 >= PATH_MAX) return ioError("temporary directory " + tmp_dir + ": path too long");
  MI_RETURN_IF_ERROR(makeDirectory(dir, "spill directory " + dir));
  out.reset(new SpillManager(dir, disk_cap_bytes));
  return Status::ok();
}

SpillManager::~SpillManager() { removeAll(); }

std::string SpillManager::filePath(uint32_t slab, Axis family) const {
  return dir_ + "/s" + std::to_string(slab) + "-" + kFamilyLetter[int(family)] + ".spill";
}

Status SpillManager::append(uint32_t slab, Axis family, std::string_view frame) {
  const size_t index = size_t(slab) * kAxisCount + size_t(family);
  {
    std::lock_guard lock(mutex_);
    if (exists_.size() <= index) exists_.resize(index + 1, 0);
    if (!exists_[index]) ++files_;
    exists_[index] = 1;
  }
  MI_RETURN_IF_ERROR(chargeDisk(frame.size()));
  return appendToFile(filePath(slab, family), frame);
}

Status SpillManager::chargeDisk(uint64_t bytes) {
  const uint64_t after = on_disk_.fetch_add(bytes) + bytes;
  if (cap_ != 0 && after > cap_)
    return {StatusCode::kNoSpace, "spill directory " + dir_ + " is full: " + formatByteSize(after) +
                                      " would pass the cap of " + formatByteSize(cap_)};
  uint64_t peak = peak_on_disk_.load();
  while (after > peak && !peak_on_disk_.compare_exchange_weak(peak, after)) {
  }
  written_ += bytes;
  return Status::ok();
}

void SpillManager::releaseDisk(uint64_t bytes) { on_disk_ -= std::min<uint64_t>(on_disk_.load(), bytes); }

Status SpillManager::createUnnamedFile(const std::string& what, File& out) const {
  File file;
  MI_RETURN_IF_ERROR(
      File::open(dir_, O_TMPFILE | O_RDWR, file, 0600, "spill directory " + dir_, "creating an unnamed file"));
  out = File(file.release(), what + " in " + dir_);
  return Status::ok();
}

Status SpillManager::takeFile(uint32_t slab, Axis family, std::string& bytes) {
  bytes.clear();
  const size_t index = size_t(slab) * kAxisCount + size_t(family);
  {
    std::lock_guard lock(mutex_);
    if (index >= exists_.size() || !exists_[index]) return Status::ok();
  }
  const std::string path = filePath(slab, family);
  MI_RETURN_IF_ERROR(readWholeFile(path, bytes));
  removePath(path);
  std::lock_guard lock(mutex_);
  exists_[index] = 0;
  on_disk_ -= std::min<uint64_t>(on_disk_.load(), bytes.size());
  return Status::ok();
}

void SpillManager::removeAll() {
  std::lock_guard lock(mutex_);
  for (size_t i = 0; i < exists_.size(); ++i)
    if (exists_[i]) removePath(filePath(uint32_t(i / kAxisCount), Axis(i % kAxisCount)));
  exists_.clear();
  removePath(dir_);
}

struct SpillSlabStore::Bucket {
  RecordBatch records;
  std::mutex file_mutex;  // one writer per file at a time
  uint64_t spilled = 0;
};

SpillSlabStore::SpillSlabStore(const GridSpec& grid, const SlabPlan& plan, SpillManager& manager, uint64_t buffer_bytes,
                               uint32_t attribute_stride)
    : grid_(grid),
      plan_(plan),
      manager_(manager),
      stride_(attribute_stride),
      buffer_records_(std::max<uint64_t>(buffer_bytes / (sizeof(LineRecord) + attribute_stride), 1)) {
  buckets_.resize(size_t(plan.slabCount()) * kAxisCount);
  for (auto& b : buckets_) b = std::make_unique<Bucket>();
}

SpillSlabStore::~SpillSlabStore() = default;

SpillKey SpillSlabStore::key(int slab, Axis family) const {
  const LineLayout layout(grid_, plan_.begin(slab), plan_.end(slab));
  return {uint32_t(slab), family, layout.lineCount(family), stride_};
}

Status SpillSlabStore::append(int slab, Axis family, RecordBatch& records) {
  std::unique_lock lock(mutex_);
  Bucket& b = *buckets_[size_t(slab) * kAxisCount + size_t(family)];
  // The buffers are bounded by what they hold allocated, so growth is by a quarter, not the
  // doubling of insert (which left up to half of each bucket allocated and unused).
  const size_t capacity = b.records.records.capacity();
  const size_t needed = b.records.size() + records.size();
  if (!b.records.empty() && needed > capacity) {
    const size_t grown = std::max(needed, capacity + capacity / 4);
    b.records.records.reserve(grown);
    b.records.payload.reserve(grown * stride_);
  }
  b.records.append(records);
  buffered_records_ = buffered_records_ - capacity + b.records.records.capacity();
  while (buffered_records_ > buffer_records_) MI_RETURN_IF_ERROR(flushLargest(lock));
  return Status::ok();
}

Status SpillSlabStore::flushLargest(std::unique_lock<std::mutex>& lock) {
  size_t largest = 0;
  for (size_t i = 1; i < buckets_.size(); ++i)
    if (buckets_[i]->records.records.capacity() > buckets_[largest]->records.records.capacity()) largest = i;
  Bucket& b = *buckets_[largest];
  RecordBatch records;
  std::swap(records, b.records);
  buffered_records_ -= records.records.capacity();
  const int slab = int(largest / kAxisCount);
  const Axis family = Axis(largest % kAxisCount);
  const SpillKey spill_key = key(slab, family);
  lock.unlock();
  // Encoding and writing run outside the store's lock so that threads flush in parallel.
  thread_local SpillFrameEncoder encoder;
  thread_local std::string frame;
  Status status = encoder.encode(spill_key, records.records, records.payload, frame);
  if (status.isOk()) {
    std::lock_guard file_lock(b.file_mutex);
    status = manager_.append(uint32_t(slab), family, frame);
  }
  const uint64_t frame_bytes = frame.size();
  frame.clear();
  frame.shrink_to_fit();
  lock.lock();
  MI_RETURN_IF_ERROR(status);
  b.spilled += records.size();
  stats_.records_spilled += records.size();
  stats_.frames += 1;
  stats_.encoded_bytes += frame_bytes;
  return Status::ok();
}

Status SpillSlabStore::take(int slab, Axis family, RecordBatch& out) {
  Bucket& b = *buckets_[size_t(slab) * kAxisCount + size_t(family)];
  {
    std::lock_guard lock(mutex_);
    buffered_records_ -= b.records.records.capacity();
    stats_.records_in_ram += b.records.size();
    out = std::move(b.records);
    b.records = {};
  }
  if (b.spilled == 0) return Status::ok();
  std::string bytes;
  MI_RETURN_IF_ERROR(manager_.takeFile(uint32_t(slab), family, bytes));
  out.records.reserve(out.size() + b.spilled);
  out.payload.reserve((out.size() + b.spilled) * stride_);
  return decodeSpillFile(manager_.filePath(uint32_t(slab), family), bytes, key(slab, family), b.spilled, out.records,
                         &out.payload);
}

SpillStoreStats SpillSlabStore::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace mi::ooc
