// Spill files: the intercept records of one slab and line family, parked on disk between the
// discretization pass and the slab's turn to be sealed. Layout in docs/spill_format.md.
//
// A file is a sequence of frames, each self-checking: a 48-byte header (magic, version, slab,
// family, attribute bytes per record, record count, payload and compressed sizes, XXH64
// checksum) and a zstd frame. The records of a frame are sorted by (line, intercept) and
// encoded before compression in two streams: a varint stream (line deltas, counts per line,
// edge deltas with the entering bit) and a stream of the raw 32-bit positions within the
// edge; records with vertex attributes add a third, their attribute bytes in byte planes
// (runs without attributes write none of it). Encoding is lossless, so a
// spilled run produces the same bytes as the in-memory run; see docs/spill_format.md for the
// measured size per intercept.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mi/intercept.h"
#include "mi/status.h"

namespace mi::ooc {

inline constexpr uint32_t kSpillMagic = 0x4c50534d;  ///< "MSPL" in file byte order
inline constexpr uint16_t kSpillVersion = 2;
inline constexpr size_t kSpillHeaderBytes = 48;

/// Which slab and family a spill file belongs to; every frame header repeats it.
struct SpillKey {
  uint32_t slab = 0;
  Axis family = Axis::kX;
  uint32_t line_count = 0;  ///< lines of the family in the slab: decoded line ids must be below
  uint32_t stride = 0;      ///< attribute bytes per record (0 without attributes)
};

/// Turns records into frames. Holds a zstd context and scratch; one encoder per thread.
class SpillFrameEncoder {
 public:
  explicit SpillFrameEncoder(int zstd_level = 1);
  ~SpillFrameEncoder();
  SpillFrameEncoder(const SpillFrameEncoder&) = delete;
  SpillFrameEncoder& operator=(const SpillFrameEncoder&) = delete;

  /// Sorts `records` in place and replaces `frame` with one complete frame holding them and
  /// their attributes (`payload`: key.stride bytes per record, permuted with the records).
  /// Precondition: records.size() > 0, every line < key.line_count, payload.size() ==
  /// records.size() * key.stride. Fails with kIoError only if zstd itself fails.
  Status encode(const SpillKey& key, std::span<LineRecord> records, std::span<uint8_t> payload, std::string& frame);
  /// A frame of records without attributes (key.stride == 0).
  Status encode(const SpillKey& key, std::span<LineRecord> records, std::string& frame) {
    return encode(key, records, {}, frame);
  }

 private:
  void* cctx_;
  int level_;
  std::string payload_;
  std::string fracs_;
  std::vector<uint32_t> order_;
  std::vector<LineRecord> sorted_;
  std::vector<uint8_t> attributes_;
};

/// Appends the decoded records of every frame in `bytes` (a whole spill file) to `out`, and
/// their attributes to `payload` (key.stride bytes each; may be null when key.stride is 0).
/// Fails with kCorruption, naming `name` and the byte offset, on a bad magic, an unknown
/// version, a header that does not match `key`, a checksum mismatch, a truncated frame,
/// trailing bytes, a payload that does not decode to its record count, or a total other than
/// `expected_records` (which catches a file cut at a frame boundary).
Status decodeSpillFile(std::string_view name, std::string_view bytes, const SpillKey& key, uint64_t expected_records,
                       std::vector<LineRecord>& out, std::vector<uint8_t>* payload = nullptr);

/// Appends `frame` to the file at `path` (created with mode 0600 if missing). Fails with
/// kNoSpace when the disk is full and kIoError otherwise, naming the path; a failed append
/// may leave a partial frame, which the spill manager deletes with the file.
Status appendToFile(const std::string& path, std::string_view frame);

/// Reads the whole file at `path` into `bytes`. kIoError naming the path on failure.
Status readWholeFile(const std::string& path, std::string& bytes);

}  // namespace mi::ooc
