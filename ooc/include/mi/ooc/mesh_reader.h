// Reading whole meshes (PLY, OBJ, STL, OFF; optionally gzip- or zstd-compressed) into RAM.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mi/status.h"
#include "mi/types.h"

namespace mi::ooc {

enum class MeshFormat { kPly, kObj, kStl, kOff };

const char* meshFormatName(MeshFormat format);

/// What readMesh found out about a file besides the mesh itself.
struct ReadReport {
  MeshFormat format = MeshFormat::kPly;
  /// PLY: "ascii", "binary_little_endian", "binary_big_endian"; STL: "ascii", "binary";
  /// OFF: the header keyword ("OFF", "COFF", ...); OBJ: empty.
  std::string variant;
  std::string compression;  ///< "gzip", "zstd" or empty
  std::vector<std::string> warnings;
  uint64_t polygons_triangulated = 0;  ///< source faces with more than 3 vertices
};

/// Reads the mesh at `path` into `out` (replacing its contents).
///
/// The format is detected from the content; the extension is only consulted to report a
/// binary STL with a lying triangle count as such. gzip and zstd inputs are decompressed
/// transparently. Polygons are fan-triangulated (v0, vi, vi+1). Vertex lists of PLY, OBJ and
/// OFF are kept as in the file; STL corners are welded by exact float32 position (with -0 and
/// +0 equal) and stored as those float32 values, which is all STL can represent.
/// Triangles that repeat an index are kept: they are zero-area, which MI ignores.
///
/// Failures: kIoError when the file cannot be opened or read; kParseError for any malformed
/// content, with a message "<path>: line N: ..." (text) or "<path>: byte N: ..." (binary),
/// including a mesh without triangles ("no triangles"); kBudgetExceeded when RAM runs out.
/// On failure `out` is left empty. Never throws.
/// `report` may be null.
Status readMesh(const std::string& path, IndexedMesh& out, ReadReport* report = nullptr);

/// Internals shared by the per-format readers; not part of the stable API.
namespace detail {

/// Parses one format from the whole (already decompressed) file content. `name` is the path
/// used in messages. `out` is empty on entry; the caller checks for "no triangles".
Status parsePly(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);
Status parseObj(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);
Status parseOff(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);
Status parseStlAscii(std::string_view name, std::string_view bytes, IndexedMesh& out,
                     ReadReport& report);
Status parseStlBinary(std::string_view name, std::string_view bytes, IndexedMesh& out,
                      ReadReport& report);

/// True when `bytes` is exactly as long as a binary STL with the count stored at byte 80.
bool hasBinaryStlSize(std::string_view bytes);
/// Content sniffing on the first token of a text file (after '#' comment lines).
bool isOffKeyword(std::string_view token);
bool isObjKeyword(std::string_view token);

/// `token` shortened and with control bytes replaced, for quoting untrusted input in messages.
std::string quoted(std::string_view token);

Status lineError(std::string_view name, uint64_t line, std::string_view what);
Status byteError(std::string_view name, uint64_t offset, std::string_view what);

/// Fan-triangulates `polygon` (at least 3 indices, already range-checked) into `out`.
void addPolygon(std::span<const uint32_t> polygon, IndexedMesh& out, ReadReport& report);

bool equalsNoCase(std::string_view a, std::string_view b);

/// Whole-token number parsing; a leading '+' is accepted, trailing characters are not.
bool parseDouble(std::string_view token, double& value);
bool parseInt64(std::string_view token, int64_t& value);

/// The largest vertex count an IndexedMesh can address with uint32 indices.
inline constexpr uint64_t kMaxVertices = 0xffffffffull;

/// Splits text into whitespace-separated tokens while counting lines, for error messages.
/// Inline because the text readers call it once per number.
class TextCursor {
 public:
  /// With `hash_comments`, a token starting with '#' comments out the rest of its line.
  TextCursor(std::string_view text, bool hash_comments)
      : begin_(text.data()), p_(text.data()), end_(text.data() + text.size()),
        hash_comments_(hash_comments) {}

  uint64_t line() const { return line_; }
  size_t offset() const { return static_cast<size_t>(p_ - begin_); }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }

  /// Next token on the current line; false at the end of the line or file, leaving the
  /// cursor before the newline.
  bool lineToken(std::string_view& token) {
    while (p_ != end_ && isBlank(*p_)) ++p_;
    if (p_ == end_ || *p_ == '\n') return false;
    if (hash_comments_ && *p_ == '#') {
      while (p_ != end_ && *p_ != '\n') ++p_;
      return false;
    }
    const char* start = p_;
    while (p_ != end_ && !isBlank(*p_) && *p_ != '\n') ++p_;
    token = std::string_view(start, static_cast<size_t>(p_ - start));
    return true;
  }

  /// Next token anywhere after the cursor, crossing newlines and comments; false at the end.
  bool nextToken(std::string_view& token) {
    while (!lineToken(token)) {
      if (p_ == end_) return false;
      ++p_;
      ++line_;
    }
    return true;
  }

  /// Moves past the next newline (or to the end).
  void skipLine() {
    while (p_ != end_ && *p_ != '\n') ++p_;
    if (p_ != end_) {
      ++p_;
      ++line_;
    }
  }

 private:
  static bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

  const char* begin_;
  const char* p_;
  const char* end_;
  uint64_t line_ = 1;
  bool hash_comments_;
};

}  // namespace detail
}  // namespace mi::ooc
