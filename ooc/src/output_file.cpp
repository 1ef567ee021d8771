// OutputFile: the temporary-and-rename of regular outputs, in-place writes for the others.
#include "mi/ooc/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <climits>
#include <cstring>
#include <filesystem>
#include <thread>

#include "mi/ooc/stale_temporaries.h"

namespace mi::ooc {

namespace {

namespace fs = std::filesystem;

constexpr size_t kBufferBytes = size_t{1} << 20;
constexpr int kMaxLinkHops = 40;  // as the kernel's own limit (ELOOP)

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// Where `path` leads: the regular file (existing or new) a rename may replace, or a file to
// write in place. The folder of each hop is resolved first, so that a link under /proc (the
// descriptors behind /dev/stdout and /dev/fd/N) is never taken for a path to rename onto.
struct Destination {
  std::string target;
  bool in_place = false;
};

Status resolveDestination(const std::string& path, Destination& out) {
  fs::path p = path;
  for (int hop = 0; hop < kMaxLinkHops; ++hop) {
    if (!p.has_filename()) return ioError(path + ": is a directory, not an output file");
    std::error_code ec;
    const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
    const fs::path folder = fs::canonical(parent, ec);
    if (ec) return ioError(path + ": the folder " + parent.string() + " cannot be used: " + ec.message());
    p = folder / p.filename();
    if (folder == "/proc" || startsWith(folder.string(), "/proc/")) {
      out = {p.string(), true};
      return Status::ok();
    }
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno != ENOENT) return fileError(path, "stat", errno);
      out = {p.string(), false};  // a new file (also at the end of a dangling link)
      return Status::ok();
    }
    if (S_ISLNK(st.st_mode)) {
      char link[PATH_MAX];
      const ssize_t n = ::readlink(p.c_str(), link, sizeof link - 1);
      if (n < 0) return fileError(path, "readlink", errno);
      const fs::path next(std::string(link, size_t(n)));
      p = next.is_absolute() ? next : folder / next;
      continue;
    }
    if (S_ISDIR(st.st_mode)) return ioError(path + ": is a directory, not an output file");
    out = {p.string(), !S_ISREG(st.st_mode)};
    return Status::ok();
  }
  return ioError(path + ": too many levels of symbolic links");
}

// Opens a file to write in place. A FIFO opened for writing blocks until it has a reader: the
// open is retried without blocking, so that an interrupt still ends the wait.
Status openInPlace(const std::string& path, const CancelToken* cancel, int& fd) {
  for (;;) {
    fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd >= 0) break;
    if (errno == EINTR) continue;
    if (errno != ENXIO) return fileError(path, "open", errno);
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  struct stat st {};
  // A regular file reached through /proc (stdout redirected to a file) holds this output alone.
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && ::ftruncate(fd, 0) != 0) {
    const int err = errno;
    ::close(fd);
    fd = -1;
    return fileError(path, "truncate", err);
  }
  return Status::ok();
}

}  // namespace

bool isSameFile(const std::string& a, const std::string& b) {
  if (a == "-" || b == "-") return a == b;
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  std::error_code ec_a, ec_b;
  const fs::path pa = fs::weakly_canonical(fs::absolute(a, ec_a), ec_a);
  const fs::path pb = fs::weakly_canonical(fs::absolute(b, ec_b), ec_b);
  return !ec_a && !ec_b && pa == pb;
}

Status refuseSameFile(const std::string& output, const std::string& other, const std::string& role) {
  if (output.empty() || other.empty() || !isSameFile(output, other)) return Status::ok();
  // Two outputs into the null device lose nothing to each other (a dry run).
  struct stat st {};
  if (::stat(output.c_str(), &st) == 0 && S_ISCHR(st.st_mode) && st.st_rdev == makedev(1, 3)) return Status::ok();
  return invalidArgument("the output " + output + " is the " + role + " " + other +
                         " (the same file): the run would replace it; name another output");
}

OutputFile::OutputFile(std::string path, std::string target, bool in_place, File file, std::string tmp_path)
    : path_(std::move(path)),
      target_(std::move(target)),
      in_place_(in_place),
      file_(std::move(file)),
      tmp_path_(std::move(tmp_path)) {
  buffer_.reserve(kBufferBytes + 256);
}

OutputFile::~OutputFile() {
  file_ = File();
  if (!committed_ && !tmp_path_.empty()) removePath(tmp_path_);
}

Status OutputFile::open(const std::string& path, std::unique_ptr<OutputFile>& out, const CancelToken* cancel) {
  if (path == "-") {
    const int fd = ::fcntl(STDOUT_FILENO, F_DUPFD_CLOEXEC, 0);
    if (fd < 0) return fileError("standard output", "dup", errno);
    out.reset(new OutputFile(path, path, true, File(fd, path), ""));
    return Status::ok();
  }
  Destination d;
  MI_RETURN_IF_ERROR(resolveDestination(path, d));
  if (d.in_place) {
    int fd = -1;
    MI_RETURN_IF_ERROR(openInPlace(path, cancel, fd));
    out.reset(new OutputFile(path, d.target, true, File(fd, path), ""));
    return Status::ok();
  }
  removeStaleOutputTemporaries(d.target);
  const std::string tmp = outputTemporaryPath(d.target, ::getpid());
  File file;
  MI_RETURN_IF_ERROR(
      File::open(tmp, O_WRONLY | O_CREAT | O_TRUNC, file, 0666, path, "creating the temporary file " + tmp));
  out.reset(new OutputFile(path, d.target, false, std::move(file), tmp));
  return Status::ok();
}

Status OutputFile::append(const void* data, size_t bytes) {
  buffer_.append(static_cast<const char*>(data), bytes);
  return maybeFlush();
}

Status OutputFile::maybeFlush() { return buffer_.size() >= kBufferBytes ? flush() : Status::ok(); }

Status OutputFile::flush() {
  MI_RETURN_IF_ERROR(file_.write(buffer_.data(), buffer_.size()));
  bytes_written_ += buffer_.size();
  buffer_.clear();
  return Status::ok();
}

Status OutputFile::close() {
  if (closed_) return invalidArgument(path_ + ": output closed twice");
  closed_ = true;
  MI_RETURN_IF_ERROR(flush());
  return file_.close();
}

Status OutputFile::commit() {
  if (!closed_) return invalidArgument(path_ + ": commit before close");
  if (in_place_ || committed_) return Status::ok();
  MI_RETURN_IF_ERROR(renameFile(tmp_path_, target_, path_));
  committed_ = true;
  return Status::ok();
}

void OutputFile::removeCommitted() {
  if (committed_ && !in_place_) removePath(target_);
}

Status writeOutputFile(const std::string& path, const std::string& text) {
  std::unique_ptr<OutputFile> out;
  MI_RETURN_IF_ERROR(OutputFile::open(path, out));
  MI_RETURN_IF_ERROR(out->append(text));
  MI_RETURN_IF_ERROR(out->close());
  return out->commit();
}

}  // namespace mi::ooc
