#include "mi/ooc/external_dereference.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <vector>

#include "mi/parallel.h"

namespace mi::ooc {

namespace {

constexpr size_t kStlHeaderBytes = 84, kStlRecordBytes = 50;
// Faces per batch: the same batch the mapped reader's window estimate assumes.
constexpr size_t kBatchFaces = 8192;

struct Scratch {
  std::vector<std::array<uint32_t, 3>> corners;
  std::vector<char> records;
};

Status writeError(const std::string& path, const char* what, int err) {
  const std::string message = "dereferenced faces " + path + ": " + what + ": " + std::strerror(err);
  if (err == ENOSPC || err == EDQUOT) return {StatusCode::kNoSpace, message};
  return ioError(message);
}

Status writeAll(int fd, const char* data, size_t bytes, uint64_t offset, const std::string& path) {
  while (bytes > 0) {
    const ssize_t n = ::pwrite(fd, data, bytes, off_t(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return writeError(path, "cannot write", n < 0 ? errno : ENOSPC);
    data += n;
    bytes -= size_t(n);
    offset += uint64_t(n);
  }
  return Status::ok();
}

Status readAll(int fd, char* data, size_t bytes, uint64_t offset, const std::string& path) {
  while (bytes > 0) {
    const ssize_t n = ::pread(fd, data, bytes, off_t(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return ioError("dereferenced faces " + path + ": cannot read back: " +
                               (n < 0 ? std::strerror(errno) : "file shorter than written"));
    data += n;
    bytes -= size_t(n);
    offset += uint64_t(n);
  }
  return Status::ok();
}

// Writes or completes (after the first pass) the STL records of faces [first, first + count)
// with the corners whose vertex lies in [block_first, block_first + block.size()).
Status fillBatch(const MappedMesh& mesh, int fd, const std::string& path, bool first_pass, size_t first, size_t count,
                 size_t block_first, const std::vector<std::array<float, 3>>& block, Scratch& s) {
  s.corners.resize(count);
  s.records.resize(count * kStlRecordBytes);
  const uint64_t offset = kStlHeaderBytes + uint64_t(first) * kStlRecordBytes;
  if (first_pass) std::fill(s.records.begin(), s.records.end(), char(0));
  else MI_RETURN_IF_ERROR(readAll(fd, s.records.data(), s.records.size(), offset, path));
  mesh.faceCorners(first, count, s.corners.data());
  for (size_t i = 0; i < count; ++i)
    for (int c = 0; c < 3; ++c) {
      const uint64_t v = s.corners[i][c];
      if (v < block_first || v - block_first >= block.size()) continue;
      std::memcpy(s.records.data() + i * kStlRecordBytes + 12 + 12 * c, block[v - block_first].data(), 12);
    }
  return writeAll(fd, s.records.data(), s.records.size(), offset, path);
}

}  // namespace

uint64_t estimateDereferenceBufferBytes(int threads) {
  return uint64_t(std::max(threads, 1)) * kBatchFaces * (kStlRecordBytes + 12);
}

Status dereferenceToStl(const MappedMesh& mesh, uint64_t block_bytes, const std::string& path,
                        DereferenceStats& stats, const CancelToken* cancel) {
  stats = DereferenceStats();
  const auto start = std::chrono::steady_clock::now();
  if (!mesh.hasFloatVertices())
    return {StatusCode::kUnsupported, "external dereferencing needs an indexed PLY with float x, y, z"};
  const size_t faces = mesh.triangleCount(), vertices = mesh.vertexCount();
  if (faces > UINT32_MAX) return {StatusCode::kUnsupported, "binary STL cannot hold 2^32 faces or more"};
  const size_t block_vertices = std::clamp<uint64_t>(block_bytes / sizeof(std::array<float, 3>), 1, vertices);
  stats.block_vertices = block_vertices;

  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) return writeError(path, "cannot create", errno);
  char header[kStlHeaderBytes] = "mimesh dereferenced faces";
  const uint32_t count = uint32_t(faces);
  std::memcpy(header + 80, &count, 4);
  Status status = writeAll(fd, header, sizeof header, 0, path);

  PerThread<Scratch> scratch;
  std::vector<std::array<float, 3>> block;
  for (size_t block_first = 0; status.isOk() && block_first < vertices; block_first += block_vertices) {
    block.resize(std::min(block_vertices, vertices - block_first));
    mesh.vertexBlock(block_first, block.size(), block.data());
    const bool first_pass = block_first == 0;
    std::mutex error_mutex;
    Status pass_status;
    // A failed batch records the lowest-numbered failure so the message does not depend on
    // the schedule; the remaining batches still run (a write error does not stop the others).
    size_t failed_batch = SIZE_MAX;
    const Status run = forEachRange(0, faces, kBatchFaces, cancel, [&](size_t lo, size_t hi) {
      for (size_t first = lo; first < hi; first += kBatchFaces) {
        const size_t n = std::min(kBatchFaces, hi - first);
        Status s = fillBatch(mesh, fd, path, first_pass, first, n, block_first, block, scratch.local());
        if (!s.isOk()) {
          std::lock_guard lock(error_mutex);
          if (first < failed_batch) {
            failed_batch = first;
            pass_status = std::move(s);
          }
        }
      }
    });
    status = run.isOk() ? pass_status : run;
    ++stats.passes;
    stats.bytes_written += uint64_t(faces) * kStlRecordBytes;
  }
  block = {};
  if (::close(fd) != 0 && status.isOk()) status = writeError(path, "cannot close", errno);
  stats.bytes_written += kStlHeaderBytes;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  MI_RETURN_IF_ERROR(status);
  return mesh.status();
}

}  // namespace mi::ooc
