// readMesh: opening, decompression, format detection and the helpers shared by the readers.
#include "mi/ooc/mesh_reader.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <memory>
#include <new>

#include "compressed_input.h"
#include "mi/ooc/ram_budget.h"
#include "reader_detail.h"
#include "stl_layout.h"

namespace mi::ooc {
namespace {

/// The whole input file, mmapped read-only so large meshes are not copied.
class MappedFile {
 public:
  Status open(const std::string& path) {
    MI_RETURN_IF_ERROR(openRegularInput(path, file_));
    return map();
  }

  /// Maps `file` (a decompressed input), which it then owns.
  Status adopt(File file) {
    file_ = std::move(file);
    return map();
  }

  std::string_view bytes() const { return {region_.data(), region_.size()}; }

  /// Gives back the pages read so far; they are read again from the file if touched.
  void releasePages() const { region_.advise(0, region_.size(), Access::kDrop); }

 private:
  Status map() {
    uint64_t size = 0;
    MI_RETURN_IF_ERROR(file_.size(size));
    MI_RETURN_IF_ERROR(MappedRegion::map(file_, size_t(size), /*shared=*/false, region_));
    region_.advise(0, region_.size(), Access::kSequential);
    return Status::ok();
  }

  File file_;
  MappedRegion region_;
};

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

// A compressed input stops decompressing when its output would pass `max_bytes` (a
// decompression bomb is stopped at the budget, not at the end of its output).
Status tooLargeInflated(const std::string& path, uint64_t max_bytes) {
  return {StatusCode::kBudgetExceeded, path + ": decompresses to more than " + formatByteSize(max_bytes) +
                                           ", more than the RAM budget leaves for the input"};
}

// The most a decompressed input can hold when its first bytes (at least kHeaderBytes of them)
// make it a binary STL: the header, the count and 50 bytes per triangle. PLY and the text
// formats are not bounded. So a bomb of zeros stops after its first chunk instead of filling
// the spill disk.
uint64_t inflatedSizeBound(std::string_view head) {
  if (startsWith(head, "ply")) return UINT64_MAX;
  detail::TextCursor cursor(head, /*hash_comments=*/true);
  std::string_view first;
  if (cursor.nextToken(first) &&
      (detail::isOffKeyword(first) || detail::equalsNoCase(first, "solid") || detail::isObjKeyword(first)))
    return UINT64_MAX;
  if (head.size() < detail::stl::kHeaderBytes) return UINT64_MAX;
  return detail::stl::kHeaderBytes + detail::stl::kRecordBytes * uint64_t(detail::stl::storedCount(head.data()));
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

Status parseDetected(const std::string& path, std::string_view bytes, IndexedMesh& out, ReadReport& report) {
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

// Parses the uncompressed mesh `bytes` of `file` with its passed pages given back
// (reader_detail.h), so that it costs a window of RAM and not its size.
Status parseMapped(const std::string& name, const MappedFile& file, uint64_t max_mesh_bytes, IndexedMesh& out,
                   ReadReport& report) {
  const detail::MappedInputScope mapped_input(file.bytes(), out, max_mesh_bytes);
  MI_RETURN_IF_ERROR(parseDetected(name, file.bytes(), out, report));
  if (out.triangles.empty()) return parseError(name + ": no triangles");
  return Status::ok();
}

Status readMeshUnguarded(const std::string& path, uint64_t max_bytes, IndexedMesh& out, ReadReport& report) {
  MappedFile file;
  MI_RETURN_IF_ERROR(file.open(path));
  const detail::Compression compression = detail::detectCompression(file.bytes());
  if (compression == detail::Compression::kNone) return parseMapped(path, file, max_bytes, out, report);
  // The string inflated into may double while it grows, and the mesh comes on top of it.
  const uint64_t max_inflated_bytes = max_bytes == UINT64_MAX ? max_bytes : max_bytes / 3;
  report.compression = detail::compressionName(compression);
  std::string inflated;
  MI_RETURN_IF_ERROR(detail::inflate(path, file.bytes(), compression, [&](std::string_view chunk) {
    if (inflated.size() + chunk.size() > max_inflated_bytes) return tooLargeInflated(path, max_inflated_bytes);
    inflated.append(chunk);
    return Status::ok();
  }));
  file.releasePages();
  MI_RETURN_IF_ERROR(parseDetected(path, inflated, out, report));
  if (out.triangles.empty()) return parseError(path + ": no triangles");
  return Status::ok();
}

// readMesh's guard: a failed read leaves `out` empty, and running out of RAM is an error.
template <typename Read>
Status guardedRead(const std::string& name, IndexedMesh& out, ReadReport* report, Read&& read) {
  ReadReport local_report;
  ReadReport& rep = report ? *report : local_report;
  rep = ReadReport{};
  out = IndexedMesh{};
  Status status;
  try {
    status = read(rep);
  } catch (const std::bad_alloc&) {
    status = Status(StatusCode::kBudgetExceeded, name + ": out of memory while reading");
  } catch (const detail::MeshOverCap& over) {
    rep.mesh_over_cap_bytes = over.mesh_bytes;
    rep.mesh_over_cap_offset = over.offset;
    status = Status(StatusCode::kBudgetExceeded, name + ": byte " + std::to_string(over.offset) +
                                                     ": the mesh read so far (" + formatByteSize(over.mesh_bytes) +
                                                     ") would grow past what the RAM budget leaves for the input");
  }
  if (!status.isOk()) out = IndexedMesh{};
  return status;
}

}  // namespace

const char* meshFormatName(MeshFormat format) {
  switch (format) {
    case MeshFormat::kPly:
      return "PLY";
    case MeshFormat::kObj:
      return "OBJ";
    case MeshFormat::kStl:
      return "STL";
    case MeshFormat::kOff:
      return "OFF";
  }
  return "?";
}

Status openRegularInput(const std::string& path, File& out) {
  // Non-blocking, so that opening a FIFO returns at once instead of waiting for a writer.
  File file;
  MI_RETURN_IF_ERROR(File::open(path, O_RDONLY | O_NONBLOCK, file));
  struct stat st {};
  const char* kind = nullptr;
  if (::fstat(file.fd(), &st) != 0) return fileError(path, "stat", errno);
  if (S_ISFIFO(st.st_mode)) kind = "a FIFO";
  else if (S_ISDIR(st.st_mode)) kind = "a directory";
  else if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) kind = "a device";
  else if (S_ISSOCK(st.st_mode)) kind = "a socket";
  if (kind) return ioError(path + ": not a regular file (" + kind + "): inputs are read at random, give a file");
  ::fcntl(file.fd(), F_SETFL, ::fcntl(file.fd(), F_GETFL) & ~O_NONBLOCK);
  out = std::move(file);
  return Status::ok();
}

Status checkRegularInput(const std::string& path) {
  File file;
  return openRegularInput(path, file);
}

uint64_t heldMeshBytes(const IndexedMesh& mesh) {
  return mesh.positions.capacity() * sizeof(Vec3d) + mesh.triangles.capacity() * sizeof(TriangleIndices) +
         mesh.attributes.values.capacity();
}

Status readMesh(const std::string& path, IndexedMesh& out, ReadReport* report, uint64_t max_bytes) {
  return guardedRead(path, out, report, [&](ReadReport& rep) { return readMeshUnguarded(path, max_bytes, out, rep); });
}

Status readMeshWithinCap(const std::string& path, File input, const std::string& name, uint64_t max_mesh_bytes,
                         IndexedMesh& out, ReadReport* report) {
  MappedFile file;
  const Status opened = input.isOpen() ? file.adopt(std::move(input)) : file.open(path);
  return guardedRead(name, out, report, [&](ReadReport& rep) {
    MI_RETURN_IF_ERROR(opened);
    return parseMapped(name, file, max_mesh_bytes, out, rep);
  });
}

Status inputCompression(const std::string& path, std::string& compression) {
  File file;
  MI_RETURN_IF_ERROR(openRegularInput(path, file));
  char head[4] = {};
  size_t n = 0;
  MI_RETURN_IF_ERROR(file.preadSome(head, sizeof head, 0, n));
  compression = detail::compressionName(detail::detectCompression(std::string_view(head, n)));
  return Status::ok();
}

Status inflateToFile(const std::string& path, const File& out, const InflatedFileSink& sink, uint64_t& bytes) {
  bytes = 0;
  MappedFile file;
  MI_RETURN_IF_ERROR(file.open(path));
  // The compressed pages read so far are given back every so often: the input may be larger
  // than the budget too.
  constexpr uint64_t kReleaseEvery = uint64_t(16) << 20;
  uint64_t released_at = 0;
  std::string head;
  uint64_t bound = UINT64_MAX;
  return detail::inflate(path, file.bytes(), detail::detectCompression(file.bytes()), [&](std::string_view chunk) {
    MI_RETURN_IF_ERROR(checkCancel(sink.cancel));
    if (head.size() < detail::stl::kHeaderBytes) {
      head.append(chunk.substr(0, detail::stl::kHeaderBytes - head.size()));
      if (head.size() == detail::stl::kHeaderBytes) bound = inflatedSizeBound(head);
    }
    if (bytes + chunk.size() > bound)
      return parseError(path + ": decompresses to more than the " + std::to_string(bound) +
                        " bytes of the binary STL its first bytes describe (not PLY, OBJ, OFF or ASCII STL)");
    MI_RETURN_IF_ERROR(sink.charge(chunk.size()));
    MI_RETURN_IF_ERROR(out.pwrite(chunk.data(), chunk.size(), bytes));
    bytes += chunk.size();
    if (bytes - released_at >= kReleaseEvery) {
      file.releasePages();
      released_at = bytes;
    }
    return Status::ok();
  });
}

namespace detail {

thread_local MappedInputScope::Marked MappedInputScope::current_;

void MappedInputScope::passed(const char* from, const char* to) {
  dropPagesWithin(from, to);
  const IndexedMesh& mesh = *current_.mesh;
  const uint64_t positions = mesh.positions.capacity() * sizeof(Vec3d);
  const uint64_t triangles = mesh.triangles.capacity() * sizeof(TriangleIndices);
  const uint64_t growth = 2 * std::max({positions, triangles, uint64_t(mesh.attributes.values.capacity())});
  if (heldMeshBytes(mesh) + growth > current_.max_mesh_bytes) {
    const uint64_t data = mesh.positions.size() * sizeof(Vec3d) + mesh.triangles.size() * sizeof(TriangleIndices) +
                          mesh.attributes.values.size();
    throw MeshOverCap{data, uint64_t(to - current_.bytes.data())};
  }
}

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
