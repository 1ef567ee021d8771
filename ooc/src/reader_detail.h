// Internals shared by the per-format mesh readers (not installed, not part of the API).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "mi/ooc/mesh_reader.h"

namespace mi::ooc {

/// Internals shared by the per-format readers; not part of the stable API.
namespace detail {

/// Parses one format from the whole (already decompressed) file content. `name` is the path
/// used in messages. `out` is empty on entry; the caller checks for "no triangles".
Status parsePly(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);
Status parseObj(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);
Status parseOff(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);
Status parseStlAscii(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);
Status parseStlBinary(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report);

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

/// The mesh a reader was building when it passed its cap (MappedInputScope), thrown from
/// PassedPages and turned into kBudgetExceeded by readMesh.
struct MeshOverCap {
  uint64_t mesh_bytes;  ///< the mesh's data bytes (sizes, not capacities) when the cap was passed
  uint64_t offset;      ///< how far into the input
};

/// While alive, marks `bytes` as a read-only file mapping being parsed on this thread into
/// `mesh`: the readers moving through it (PassedPages) give back the pages they have passed
/// (MADV_DONTNEED, after which the kernel reads a page again from the file if it is touched), so
/// an input costs a window of RAM and not its size, and throw MeshOverCap once `mesh` could take
/// more than `max_mesh_bytes`, checked at the same steps: its vectors' capacities and the next
/// growth of the largest (a vector that grows holds its old and its new buffer at once; that
/// margin also covers a reader's index of the vertices, at most a third of the positions' bytes).
/// Bytes in memory are never marked: DONTNEED would zero them.
class MappedInputScope {
 public:
  MappedInputScope(std::string_view bytes, const IndexedMesh& mesh, uint64_t max_mesh_bytes) : previous_(current_) {
    current_ = {bytes, &mesh, max_mesh_bytes};
  }
  ~MappedInputScope() { current_ = previous_; }
  MappedInputScope(const MappedInputScope&) = delete;
  MappedInputScope& operator=(const MappedInputScope&) = delete;

  /// Whether `bytes` lies inside the mapping marked on this thread.
  static bool covers(std::string_view bytes) {
    const std::string_view mapped = current_.bytes;
    return !mapped.empty() && bytes.data() >= mapped.data() &&
           bytes.data() + bytes.size() <= mapped.data() + mapped.size();
  }
  /// Gives back the whole pages of [from, to) of the marked mapping, then checks the cap.
  static void passed(const char* from, const char* to);

 private:
  struct Marked {
    std::string_view bytes;
    const IndexedMesh* mesh = nullptr;
    uint64_t max_mesh_bytes = 0;
  };
  Marked previous_;
  static thread_local Marked current_;
};

/// A reader's progress through `bytes`: once it is two steps past the pages last given back,
/// the pages up to one step behind it go (MappedInputScope::passed). Does nothing unless `bytes`
/// is the marked mapping. Inline: readers call it per line or per record.
class PassedPages {
 public:
  explicit PassedPages(std::string_view bytes) : released_(bytes.data()), active_(MappedInputScope::covers(bytes)) {}

  void reached(const char* at) {
    if (active_ && size_t(at - released_) >= 2 * kStep) {
      MappedInputScope::passed(released_, at - kStep);
      released_ = at - kStep;
    }
  }

 private:
  static constexpr size_t kStep = size_t(4) << 20;
  const char* released_;
  bool active_;
};

/// Splits text into whitespace-separated tokens while counting lines, for error messages.
/// Inline because the text readers call it once per number.
class TextCursor {
 public:
  /// With `hash_comments`, a token starting with '#' comments out the rest of its line.
  TextCursor(std::string_view text, bool hash_comments)
      : begin_(text.data()),
        p_(text.data()),
        end_(text.data() + text.size()),
        hash_comments_(hash_comments),
        passed_(text) {}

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
      newLine();
    }
    return true;
  }

  /// Moves past the next newline (or to the end).
  void skipLine() {
    while (p_ != end_ && *p_ != '\n') ++p_;
    if (p_ != end_) {
      ++p_;
      newLine();
    }
  }

 private:
  void newLine() {
    ++line_;
    passed_.reached(p_);
  }

  static bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

  const char* begin_;
  const char* p_;
  const char* end_;
  uint64_t line_ = 1;
  bool hash_comments_;
  PassedPages passed_;
};

}  // namespace detail

}  // namespace mi::ooc
