// readMesh: opening, decompression, format detection and the helpers shared by the readers.
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/ram_budget.h"
#include "reader_detail.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <boost/iostreams/device/array.hpp>
#include <boost/iostreams/filter/gzip.hpp>
#include <boost/iostreams/filtering_streambuf.hpp>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <memory>
#include <new>

namespace mi::ooc {
namespace {

std::string errnoText(int err) { return std::strerror(err); }

/// The whole input file, mmapped read-only so large meshes are not copied.
class MappedFile {
 public:
  MappedFile() = default;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile() {
    if (data_ != nullptr) ::munmap(data_, size_);
    if (fd_ >= 0) ::close(fd_);
  }

  Status open(const std::string& path) {
    MI_RETURN_IF_ERROR(openRegularInput(path, fd_));
    struct stat st {};
    if (::fstat(fd_, &st) != 0) return ioError(path + ": cannot stat: " + errnoText(errno));
    size_ = static_cast<size_t>(st.st_size);
    if (size_ == 0) return Status::ok();
    void* map = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
    if (map == MAP_FAILED) return ioError(path + ": cannot map: " + errnoText(errno));
    data_ = map;
    ::madvise(data_, size_, MADV_SEQUENTIAL);
    return Status::ok();
  }

  std::string_view bytes() const { return {static_cast<const char*>(data_), data_ ? size_ : 0}; }

 private:
  int fd_ = -1;
  void* data_ = nullptr;
  size_t size_ = 0;
};

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

bool isGzip(std::string_view b) { return startsWith(b, "\x1f\x8b"); }
bool isZstd(std::string_view b) { return startsWith(b, "\x28\xb5\x2f\xfd"); }

// A compressed input stops decompressing when its output would pass `max_bytes` (a
// decompression bomb is stopped at the budget, not at the end of its output).
Status tooLargeInflated(const std::string& path, uint64_t max_bytes) {
  return {StatusCode::kBudgetExceeded, path + ": decompresses to more than " + formatByteSize(max_bytes) +
                                           ", more than the RAM budget leaves for the input"};
}

Status gunzip(const std::string& path, std::string_view in, uint64_t max_bytes, std::string& out) {
  namespace bio = boost::iostreams;
  try {
    bio::filtering_istreambuf stream;
    stream.push(bio::gzip_decompressor());
    stream.push(bio::array_source(in.data(), in.size()));
    std::string chunk(size_t(1) << 16, '\0');
    for (;;) {
      const std::streamsize n = stream.sgetn(chunk.data(), std::streamsize(chunk.size()));
      if (n <= 0) break;
      if (out.size() + uint64_t(n) > max_bytes) return tooLargeInflated(path, max_bytes);
      out.append(chunk.data(), size_t(n));
    }
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    return parseError(path + ": byte 0: corrupt or truncated gzip data (" + e.what() + ")");
  }
  return Status::ok();
}

Status unzstd(const std::string& path, std::string_view in, uint64_t max_bytes, std::string& out) {
  std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> dctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
  if (!dctx) throw std::bad_alloc();
  std::string chunk(ZSTD_DStreamOutSize(), '\0');
  ZSTD_inBuffer input{in.data(), in.size(), 0};
  for (;;) {
    ZSTD_outBuffer output{chunk.data(), chunk.size(), 0};
    const size_t pending = ZSTD_decompressStream(dctx.get(), &output, &input);
    if (ZSTD_isError(pending)) {
      return detail::byteError(path, input.pos,
                       std::string("corrupt zstd data (") + ZSTD_getErrorName(pending) + ")");
    }
    if (out.size() + output.pos > max_bytes) return tooLargeInflated(path, max_bytes);
    out.append(chunk.data(), output.pos);
    if (input.pos < input.size) continue;
    if (pending == 0) return Status::ok();
    // All input consumed: the decoder either still holds output or the frame is cut short.
    if (output.pos < output.size) return detail::byteError(path, input.pos, "truncated zstd data");
  }
}

/// The extension used as a hint, lowercased, after any compression suffix.
std::string extensionHint(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* suffix : {".gz", ".zst"}) {
    const size_t n = std::strlen(suffix);
    if (name.size() > n && name.compare(name.size() - n, n, suffix) == 0) name.resize(name.size() - n);
  }
  const size_t dot = name.rfind('.');
  const size_t slash = name.rfind('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  return name.substr(dot + 1);
}

Status parseDetected(const std::string& path, std::string_view bytes, IndexedMesh& out,
                     ReadReport& report) {
  using namespace detail;
  // Binary STL first: its free-form header may well start with "solid".
  if (hasBinaryStlSize(bytes)) return parseStlBinary(path, bytes, out, report);
  if (startsWith(bytes, "ply\n") || startsWith(bytes, "ply\r")) return parsePly(path, bytes, out, report);
  TextCursor cursor(bytes, /*hash_comments=*/true);
  std::string_view first;
  if (cursor.nextToken(first)) {
    if (isOffKeyword(first)) return parseOff(path, bytes, out, report);
    if (equalsNoCase(first, "solid")) return parseStlAscii(path, bytes, out, report);
    if (isObjKeyword(first)) return parseObj(path, bytes, out, report);
  }
  if (extensionHint(path) == "stl") return parseStlBinary(path, bytes, out, report);
  if (bytes.empty()) return parseError(path + ": byte 0: empty file");
  return parseError(path + ": byte 0: unknown mesh format (not PLY, OBJ, STL or OFF)");
}

Status readMeshUnguarded(const std::string& path, uint64_t max_inflated_bytes, IndexedMesh& out, ReadReport& report) {
  MappedFile file;
  MI_RETURN_IF_ERROR(file.open(path));
  std::string_view bytes = file.bytes();
  std::string inflated;
  if (isGzip(bytes)) {
    report.compression = "gzip";
    MI_RETURN_IF_ERROR(gunzip(path, bytes, max_inflated_bytes, inflated));
    bytes = inflated;
  } else if (isZstd(bytes)) {
    report.compression = "zstd";
    MI_RETURN_IF_ERROR(unzstd(path, bytes, max_inflated_bytes, inflated));
    bytes = inflated;
  }
  MI_RETURN_IF_ERROR(parseDetected(path, bytes, out, report));
  if (out.triangles.empty()) return parseError(path + ": no triangles");
  return Status::ok();
}

}  // namespace

const char* meshFormatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::kPly: return "PLY";
    case MeshFormat::kObj: return "OBJ";
    case MeshFormat::kStl: return "STL";
    case MeshFormat::kOff: return "OFF";
  }
  return "?";
}

Status openRegularInput(const std::string& path, int& fd) {
  // Non-blocking, so that opening a FIFO returns at once instead of waiting for a writer.
  fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return ioError(path + ": cannot open: " + errnoText(errno));
  struct stat st {};
  const char* kind = nullptr;
  if (::fstat(fd, &st) != 0) return ioError(path + ": cannot stat: " + errnoText(errno));
  if (S_ISFIFO(st.st_mode)) kind = "a FIFO";
  else if (S_ISDIR(st.st_mode)) kind = "a directory";
  else if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) kind = "a device";
  else if (S_ISSOCK(st.st_mode)) kind = "a socket";
  if (kind) {
    ::close(fd);
    fd = -1;
    return ioError(path + ": not a regular file (" + kind + "): inputs are read at random, give a file");
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return Status::ok();
}

Status checkRegularInput(const std::string& path) {
  int fd = -1;
  const Status status = openRegularInput(path, fd);
  if (fd >= 0) ::close(fd);
  return status;
}

Status readMesh(const std::string& path, IndexedMesh& out, ReadReport* report, uint64_t max_inflated_bytes) {
  ReadReport local_report;
  ReadReport& rep = report ? *report : local_report;
  rep = ReadReport{};
  out = IndexedMesh{};
  Status status;
  try {
    status = readMeshUnguarded(path, max_inflated_bytes, out, rep);
  } catch (const std::bad_alloc&) {
    status = Status(StatusCode::kBudgetExceeded, path + ": out of memory while reading");
  }
  if (!status.isOk()) out = IndexedMesh{};
  return status;
}

namespace detail {

bool equalsNoCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

std::string quoted(std::string_view token) {
  constexpr size_t kMaxQuoted = 32;
  std::string text = "'";
  for (size_t i = 0; i < token.size() && i < kMaxQuoted; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    text += (c < 0x20 || c >= 0x7f) ? '?' : static_cast<char>(c);
  }
  if (token.size() > kMaxQuoted) text += "...";
  return text + "'";
}

Status lineError(std::string_view name, uint64_t line, std::string_view what) {
  return parseError(std::string(name) + ": line " + std::to_string(line) + ": " + std::string(what));
}

Status byteError(std::string_view name, uint64_t offset, std::string_view what) {
  return parseError(std::string(name) + ": byte " + std::to_string(offset) + ": " + std::string(what));
}

void addPolygon(std::span<const uint32_t> polygon, IndexedMesh& out, ReadReport& report) {
  MI_ASSERT(polygon.size() >= 3);
  if (polygon.size() > 3) ++report.polygons_triangulated;
  for (size_t i = 1; i + 1 < polygon.size(); ++i) out.triangles.push_back({polygon[0], polygon[i], polygon[i + 1]});
}

bool parseDouble(std::string_view token, double& value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end;
}

bool parseInt64(std::string_view token, int64_t& value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end;
}

}  // namespace detail
}  // namespace mi::ooc
