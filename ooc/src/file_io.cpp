// The file layer: POSIX calls behind loops that finish short transfers and retry EINTR, and the
// one place a test's FileFaultInjector is consulted.
#include "mi/ooc/file_io.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <string_view>
#include <utility>

namespace mi::ooc {

namespace {

std::atomic<FileFaultInjector*> g_injector{nullptr};

// The injector's verdict on a call (see FileFaultInjector::before): false with errno set when
// the call is to fail; `bytes` shortened when the transfer is to be short.
bool allowed(FileOp op, const std::string& name, uint64_t offset, size_t& bytes) {
  FileFaultInjector* injector = g_injector.load(std::memory_order_acquire);
  if (injector == nullptr) return true;
  const ssize_t verdict = injector->before(op, name, offset, bytes);
  if (verdict < 0) {
    errno = int(-verdict);
    return false;
  }
  if (verdict > 0) bytes = std::min(bytes, size_t(verdict));
  return true;
}

// One write(2) or pwrite(2) (offset < 0: at the position), through the injector.
ssize_t writeOnce(int fd, const std::string& name, const char* data, size_t bytes, int64_t offset, uint64_t at) {
  if (!allowed(FileOp::kWrite, name, at, bytes)) return -1;
  return offset < 0 ? ::write(fd, data, bytes) : ::pwrite(fd, data, bytes, off_t(offset));
}

ssize_t readOnce(int fd, const std::string& name, char* data, size_t bytes, int64_t offset, uint64_t at) {
  if (!allowed(FileOp::kRead, name, at, bytes)) return -1;
  return offset < 0 ? ::read(fd, data, bytes) : ::pread(fd, data, bytes, off_t(offset));
}

// Writes all `bytes` at byte `at` (positional when `positional`, else at the descriptor's own
// position, which is `at`). A write of 0 bytes is taken as a full disk, as a kernel that
// cannot place a byte says nothing else.
Status writeLoop(int fd, const std::string& name, const void* data, size_t bytes, uint64_t at, bool positional) {
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = writeOnce(fd, name, p, bytes, positional ? int64_t(at) : -1, at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fileErrorAt(name, "write", at, n < 0 ? errno : ENOSPC);
    p += n;
    bytes -= size_t(n);
    at += uint64_t(n);
  }
  return Status::ok();
}

// Reads up to `bytes` at byte `at`; `got` < `bytes` only at the end of the file.
Status readLoop(int fd, const std::string& name, void* data, size_t bytes, uint64_t at, bool positional, size_t& got) {
  char* p = static_cast<char*>(data);
  got = 0;
  while (got < bytes) {
    const ssize_t n = readOnce(fd, name, p + got, bytes - got, positional ? int64_t(at) : -1, at);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fileErrorAt(name, "read", at, errno);
    if (n == 0) break;
    got += size_t(n);
    at += uint64_t(n);
  }
  return Status::ok();
}

Status endsShort(const std::string& name, uint64_t end, size_t missing, const char* what) {
  return {StatusCode::kCorruption, name + ": byte " + std::to_string(end) + ": the file ends " +
                                       std::to_string(missing) + " bytes short of " + what};
}

}  // namespace

namespace {

Status fileFailure(const std::string& message, int err) {
  if (err == ENOSPC || err == EDQUOT) return {StatusCode::kNoSpace, message};
  return ioError(message);
}

}  // namespace

Status fileError(const std::string& name, const std::string& action, int err) {
  return fileFailure(name + ": " + action + " failed: " + std::strerror(err), err);
}

Status fileErrorAt(const std::string& name, const std::string& action, uint64_t offset, int err) {
  return fileFailure(name + ": " + action + " failed at byte " + std::to_string(offset) + ": " + std::strerror(err),
                     err);
}

File::File(File&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), position_(other.position_), name_(std::move(other.name_)) {}

File& File::operator=(File&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    position_ = other.position_;
    name_ = std::move(other.name_);
  }
  return *this;
}

File::~File() {
  if (fd_ >= 0) ::close(fd_);
}

Status File::open(const std::string& path, int flags, File& out, mode_t mode, std::string name,
                  const std::string& action) {
  if (name.empty()) name = path;
  int fd = -1;
  for (;;) {
    size_t none = 0;
    if (!allowed(FileOp::kOpen, path, 0, none)) {
      if (errno == EINTR) continue;
      return fileError(name, action, errno);
    }
    fd = ::open(path.c_str(), flags | O_CLOEXEC, mode);
    if (fd >= 0) break;
    if (errno != EINTR) return fileError(name, action, errno);
  }
  uint64_t position = 0;
  if (flags & O_APPEND) {
    const off_t end = ::lseek(fd, 0, SEEK_END);
    position = end > 0 ? uint64_t(end) : 0;
  }
  out = File(fd, std::move(name), position);
  return Status::ok();
}

int File::release() { return std::exchange(fd_, -1); }

Status File::write(const void* data, size_t bytes) {
  MI_RETURN_IF_ERROR(writeLoop(fd_, name_, data, bytes, position_, /*positional=*/false));
  position_ += bytes;
  return Status::ok();
}

Status File::pwrite(const void* data, size_t bytes, uint64_t offset) const {
  return writeLoop(fd_, name_, data, bytes, offset, /*positional=*/true);
}

Status File::read(void* data, size_t bytes, const char* what) {
  size_t got = 0;
  MI_RETURN_IF_ERROR(readLoop(fd_, name_, data, bytes, position_, /*positional=*/false, got));
  position_ += got;
  return got == bytes ? Status::ok() : endsShort(name_, position_, bytes - got, what);
}

Status File::pread(void* data, size_t bytes, uint64_t offset, const char* what) const {
  size_t got = 0;
  MI_RETURN_IF_ERROR(readLoop(fd_, name_, data, bytes, offset, /*positional=*/true, got));
  return got == bytes ? Status::ok() : endsShort(name_, offset + got, bytes - got, what);
}

Status File::preadSome(void* data, size_t bytes, uint64_t offset, size_t& got) const {
  return readLoop(fd_, name_, data, bytes, offset, /*positional=*/true, got);
}

Status File::readToEnd(std::string& out) {
  uint64_t end = 0;
  MI_RETURN_IF_ERROR(size(end));
  out.resize(size_t(end > position_ ? end - position_ : 0));
  size_t got = 0;
  MI_RETURN_IF_ERROR(readLoop(fd_, name_, out.data(), out.size(), position_, /*positional=*/false, got));
  position_ += got;
  out.resize(got);
  return Status::ok();
}

Status File::size(uint64_t& out) const {
  struct stat st {};
  if (::fstat(fd_, &st) != 0) return fileError(name_, "stat", errno);
  out = uint64_t(st.st_size);
  return Status::ok();
}

Status File::sync() const {
  while (::fsync(fd_) != 0)
    if (errno != EINTR) return fileError(name_, "fsync", errno);
  return Status::ok();
}

Status File::close() {
  const int fd = std::exchange(fd_, -1);
  // Linux closes the descriptor also when close(2) says EINTR: it is not retried.
  if (fd >= 0 && ::close(fd) != 0 && errno != EINTR) return fileError(name_, "close", errno);
  return Status::ok();
}

Status renameFile(const std::string& from, const std::string& to, const std::string& name) {
  if (::rename(from.c_str(), to.c_str()) != 0) return fileError(name, "rename onto " + to, errno);
  return Status::ok();
}

uint64_t fileBytes(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? uint64_t(st.st_size) : 0;
}

Status makeDirectory(const std::string& path, const std::string& name) {
  for (;;) {
    size_t none = 0;
    if (allowed(FileOp::kOpen, path, 0, none) && ::mkdir(path.c_str(), 0700) == 0) return Status::ok();
    if (errno != EINTR) return fileError(name.empty() ? path : name, "create directory", errno);
  }
}

bool removePath(const std::string& path) { return ::unlink(path.c_str()) == 0 || ::rmdir(path.c_str()) == 0; }

Status listDirectory(const std::string& path, std::vector<std::string>& names) {
  names.clear();
  File dir;
  MI_RETURN_IF_ERROR(File::open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW, dir, 0, path, "list directory"));
  DIR* stream = ::fdopendir(dir.fd());
  if (stream == nullptr) return fileError(path, "list directory", errno);
  dir.release();  // closedir closes it
  errno = 0;
  while (const dirent* entry = ::readdir(stream)) {
    const std::string_view name = entry->d_name;
    if (name != "." && name != "..") names.emplace_back(name);
  }
  const int err = errno;
  ::closedir(stream);
  if (err != 0) return fileError(path, "list directory", err);
  return Status::ok();
}

MappedRegion::MappedRegion(MappedRegion&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}

MappedRegion& MappedRegion::operator=(MappedRegion&& other) noexcept {
  if (this != &other) {
    if (data_ != nullptr) ::munmap(const_cast<char*>(data_), size_);
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

MappedRegion::~MappedRegion() {
  if (data_ != nullptr) ::munmap(const_cast<char*>(data_), size_);
}

Status MappedRegion::map(const File& file, size_t bytes, bool shared, MappedRegion& out) {
  out = MappedRegion();
  if (bytes == 0) return Status::ok();
  void* p = ::mmap(nullptr, bytes, PROT_READ, shared ? MAP_SHARED : MAP_PRIVATE, file.fd(), 0);
  if (p == MAP_FAILED) return ioError(file.name() + ": cannot map: " + std::strerror(errno));
  out.data_ = static_cast<const char*>(p);
  out.size_ = bytes;
  return Status::ok();
}

void MappedRegion::advise(size_t lo, size_t hi, Access access) const {
  if (data_ == nullptr) return;
  lo &= ~(pageSize() - 1);
  hi = std::min(size_, hi);
  if (hi <= lo) return;
  const int advice = access == Access::kSequential ? MADV_SEQUENTIAL
                     : access == Access::kPopulate ? MADV_POPULATE_READ
                                                   : MADV_DONTNEED;
  ::madvise(const_cast<char*>(data_) + lo, hi - lo, advice);
}

size_t pageSize() {
  static const size_t page = size_t(::sysconf(_SC_PAGESIZE));
  return page;
}

void dropPagesWithin(const char* from, const char* to) {
  const uintptr_t page = uintptr_t(pageSize());
  const uintptr_t begin = (uintptr_t(from) + page - 1) & ~(page - 1), end = uintptr_t(to) & ~(page - 1);
  if (begin < end) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_DONTNEED);
}

FileFaultInjector* setFileFaultInjector(FileFaultInjector* injector) {
  return g_injector.exchange(injector, std::memory_order_acq_rel);
}

}  // namespace mi::ooc
