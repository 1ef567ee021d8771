// The file layer of mi_ooc: every read, write, rename, removal and mapping of a file mimesh makes,
// and the directories it makes and lists, go through here (outputs and their part files, spill
// files and their directory, the dereference's unnamed files, decompressed inputs, mapped inputs,
// the sweep for a dead run's temporaries). The loops continue short transfers and interrupted calls
// (EINTR); a refusal of the system is a Status naming the file and the byte it happened at
// (kNoSpace for a full disk or quota, else kIoError). Tests make the layer fail through a
// FileFaultInjector (below). Internal to mi_ooc: not an installed header.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mi/status.h"

namespace mi::ooc {

/// kIoError "<name>: <action> failed: <reason>", or kNoSpace when `err` says the disk is full
/// (ENOSPC, EDQUOT).
Status fileError(const std::string& name, const std::string& action, int err);
/// The same for a transfer: "<name>: <action> failed at byte <offset>: <reason>".
Status fileErrorAt(const std::string& name, const std::string& action, uint64_t offset, int err);

/// An open file descriptor, owned (closed on destruction), with the name its errors give: a
/// path, or a description for a file without one ("dereference spill file in <dir>"). Sequential
/// calls (write, read) move a position the file keeps for its messages; positional calls
/// (pwrite, pread) leave it and are safe from several threads at once. Move-only.
class File {
 public:
  File() = default;
  /// Adopts `fd` (which may be -1); `position` is where sequential calls start.
  File(int fd, std::string name, uint64_t position = 0) : fd_(fd), position_(position), name_(std::move(name)) {}
  File(File&& other) noexcept;
  File& operator=(File&& other) noexcept;
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  ~File();

  /// open(2) of `path` with `flags` (O_CLOEXEC added), retried on EINTR; errors say
  /// "<name>: <action> failed: <reason>" (name defaults to the path, action to "open").
  /// With O_APPEND the position starts at the file's end.
  static Status open(const std::string& path, int flags, File& out, mode_t mode = 0644, std::string name = {},
                     const std::string& action = "open");

  bool isOpen() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& name() const { return name_; }
  uint64_t position() const { return position_; }
  /// Gives up the descriptor without closing it.
  int release();

  /// Writes all `bytes` at the position (or the end, with O_APPEND) and moves it past them.
  Status write(const void* data, size_t bytes);
  /// Writes all `bytes` at `offset`.
  Status pwrite(const void* data, size_t bytes, uint64_t offset) const;
  /// Reads exactly `bytes` at the position and moves it past them; a file that ends first is
  /// kCorruption "<name>: byte <end>: the file ends <n> bytes short of <what>".
  Status read(void* data, size_t bytes, const char* what = "what was written");
  /// Reads exactly `bytes` at `offset`; a file that ends first fails as read() does.
  Status pread(void* data, size_t bytes, uint64_t offset, const char* what = "what was written") const;
  /// Reads up to `bytes` at `offset`: `got` < `bytes` only where the file ends.
  Status preadSome(void* data, size_t bytes, uint64_t offset, size_t& got) const;
  /// Reads from the position to the end of the file into `out`.
  Status readToEnd(std::string& out);
  /// The file's size (fstat).
  Status size(uint64_t& out) const;
  /// fsync(2): the content written so far is on the disk.
  Status sync() const;
  /// Closes the descriptor, reporting what close(2) says (a deferred write error). Once.
  Status close();

 private:
  int fd_ = -1;
  uint64_t position_ = 0;
  std::string name_;
};

/// rename(2) `from` onto `to`; errors name `name` ("<name>: rename onto <to> failed: ...").
Status renameFile(const std::string& from, const std::string& to, const std::string& name);

/// The size of the file at `path` by stat(2), 0 when it cannot be had (for estimates only).
uint64_t fileBytes(const std::string& path);

/// mkdir(2) of `path`, private to the user (0700); errors name `name` (default: the path).
Status makeDirectory(const std::string& path, const std::string& name = {});
/// Removes the file, or else the empty directory, at `path` (unlink(2), then rmdir(2)): true
/// when it did. For cleanup after a run succeeded or failed, where a failure has no one to be
/// reported to: a missing path or a directory still holding files is left as it is.
bool removePath(const std::string& path);
/// The names of the entries of the directory `path` (without "." and ".."), in the order the
/// file system gives them. A symbolic link is not followed: it fails as a non-directory does
/// ("<path>: list directory failed: ...").
Status listDirectory(const std::string& path, std::vector<std::string>& names);

/// How a mapping will be read (madvise(2) advice).
enum class Access { kSequential, kPopulate, kDrop };

/// A read-only mapping of a whole file; unmapped on destruction. Move-only. Advice is a hint:
/// a kernel that refuses one (MADV_POPULATE_READ before Linux 5.14) leaves reads as they are.
class MappedRegion {
 public:
  MappedRegion() = default;
  MappedRegion(MappedRegion&& other) noexcept;
  MappedRegion& operator=(MappedRegion&& other) noexcept;
  MappedRegion(const MappedRegion&) = delete;
  MappedRegion& operator=(const MappedRegion&) = delete;
  ~MappedRegion();

  /// Maps the `bytes` first bytes of `file` (nothing when 0); `shared` maps MAP_SHARED, else
  /// MAP_PRIVATE. kIoError "<name>: cannot map: <reason>".
  static Status map(const File& file, size_t bytes, bool shared, MappedRegion& out);

  const char* data() const { return data_; }
  size_t size() const { return size_; }
  /// Advice for bytes [lo, hi) of the mapping: lo is rounded down to its page, hi is clamped to
  /// the size.
  void advise(size_t lo, size_t hi, Access access) const;

 private:
  const char* data_ = nullptr;
  size_t size_ = 0;
};

/// The page size of the system.
size_t pageSize();
/// Drops the whole pages within [from, to) of any mapping (they are read again if touched).
void dropPagesWithin(const char* from, const char* to);

// ---- Fault injection (tests) -----------------------------------------------------------------

/// The call about to be made: kOpen for open(2) and mkdir(2), which make or find a file.
enum class FileOp { kOpen, kRead, kWrite };

/// A test's way to make the layer fail. Installed, it is asked before every system call of the
/// layer that opens, reads or writes (once per call, never per byte); production code installs
/// none. Called from any thread at once: an implementation synchronizes itself.
class FileFaultInjector {
 public:
  virtual ~FileFaultInjector() = default;
  /// Before `op` of up to `bytes` at byte `offset` of the file `name` (File::name(); the path
  /// for kOpen). Returns 0 to let the call proceed, a positive n to shorten the transfer to n
  /// bytes (a short read or write), or -errno to fail the call with that errno (-EINTR, -ENOSPC,
  /// -EIO...) without making it.
  virtual ssize_t before(FileOp op, const std::string& name, uint64_t offset, size_t bytes) = 0;
};

/// Installs `injector` (null: none) for the whole process and returns the one it replaces.
/// For tests only; the injector must outlive its installation.
FileFaultInjector* setFileFaultInjector(FileFaultInjector* injector);

}  // namespace mi::ooc
