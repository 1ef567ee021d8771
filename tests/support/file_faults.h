// A FileFaultInjector for tests (mi/ooc/file_io.h): short transfers, interrupted calls and a
// full disk or failing device after N bytes, on the files a predicate picks. Installed for its
// lifetime (one at a time).
#pragma once

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include "mi/ooc/file_io.h"

namespace mi::test {

class FileFaults final : public ooc::FileFaultInjector {
 public:
  struct Rule {
    /// The files the rule applies to (by File::name(); the path for an open); empty: all.
    std::function<bool(const std::string& name)> match;
    bool reads = false, writes = true, opens = false;  ///< the calls it applies to
    size_t short_bytes = 0;                            ///< > 0: each transfer moves at most this many bytes
    bool interrupt_every_other = false;                ///< every other call fails with EINTR first
    /// A write of a matching file that would cross this byte of it is cut short at it, and one
    /// that starts there or beyond fails with fail_errno (a disk that fills part-way through
    /// the file). UINT64_MAX: never.
    uint64_t fail_at_byte = UINT64_MAX;
    int fail_errno = ENOSPC;
    int read_errno = 0;  ///< non-zero: every matching read fails with it (a failing device)
    int open_errno = 0;  ///< non-zero: every matching open or mkdir fails with it (EACCES, EMFILE...)
  };

  explicit FileFaults(Rule rule) : rule_(std::move(rule)) { previous_ = ooc::setFileFaultInjector(this); }
  ~FileFaults() override { ooc::setFileFaultInjector(previous_); }
  FileFaults(const FileFaults&) = delete;
  FileFaults& operator=(const FileFaults&) = delete;

  ssize_t before(ooc::FileOp op, const std::string& name, uint64_t offset, size_t bytes) override {
    const bool applies = op == ooc::FileOp::kRead    ? rule_.reads
                         : op == ooc::FileOp::kWrite ? rule_.writes
                                                     : rule_.opens;
    if (!applies || (rule_.match && !rule_.match(name))) return 0;
    std::lock_guard lock(mutex_);
    ++calls_;
    if (rule_.interrupt_every_other && (calls_ & 1)) {
      ++interrupted_;
      return -EINTR;
    }
    if (op == ooc::FileOp::kOpen && rule_.open_errno != 0) {
      ++failed_;
      failed_names_ += name + "\n";
      return -rule_.open_errno;
    }
    if (op == ooc::FileOp::kRead && rule_.read_errno != 0) {
      ++failed_;
      failed_names_ += name + "\n";
      return -rule_.read_errno;
    }
    size_t allowed = bytes;
    if (op == ooc::FileOp::kWrite && rule_.fail_at_byte != UINT64_MAX) {
      if (offset >= rule_.fail_at_byte) {
        ++failed_;
        failed_names_ += name + "\n";
        return -rule_.fail_errno;
      }
      allowed = size_t(std::min<uint64_t>(allowed, rule_.fail_at_byte - offset));
    }
    if (rule_.short_bytes > 0 && op != ooc::FileOp::kOpen) allowed = std::min(allowed, rule_.short_bytes);
    if (allowed < bytes) ++shortened_;
    return allowed < bytes ? ssize_t(allowed) : 0;
  }

  uint64_t calls() const { return locked(calls_); }
  uint64_t interrupted() const { return locked(interrupted_); }
  uint64_t shortened() const { return locked(shortened_); }
  uint64_t failed() const { return locked(failed_); }
  /// The names of the files whose writes failed, one a line.
  std::string failedNames() const {
    std::lock_guard lock(mutex_);
    return failed_names_;
  }

 private:
  uint64_t locked(const uint64_t& v) const {
    std::lock_guard lock(mutex_);
    return v;
  }

  Rule rule_;
  ooc::FileFaultInjector* previous_ = nullptr;
  mutable std::mutex mutex_;
  uint64_t calls_ = 0, interrupted_ = 0, shortened_ = 0, failed_ = 0;
  std::string failed_names_;
};

}  // namespace mi::test
