#include "mi/ooc/spill_file.h"

#include <fcntl.h>
#include <xxhash.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "little_endian.h"
#include "mi/ooc/file_io.h"

namespace mi::ooc {

namespace {

using detail::loadLittleEndian;
using detail::storeLittleEndian;

void putVarint(std::string& out, uint64_t v) {
  char buf[10];
  int n = 0;
  while (v >= 0x80) {
    buf[n++] = char(uint8_t(v) | 0x80);
    v >>= 7;
  }
  buf[n++] = char(v);
  out.append(buf, size_t(n));
}

bool getVarint(const char*& p, const char* end, uint64_t& v) {
  v = 0;
  for (int shift = 0; shift < 64 && p != end; shift += 7) {
    const uint8_t b = uint8_t(*p++);
    v |= uint64_t(b & 0x7f) << shift;
    if (!(b & 0x80)) return true;
  }
  return false;
}

// Header layout (little-endian): magic u32, version u16, family u8, flags u8, slab u32,
// attribute bytes per record u32, record count u64, payload bytes u64, compressed bytes u64,
// checksum u64.
constexpr size_t kChecksumOffset = 40;

uint64_t frameChecksum(const char* header, const char* compressed, size_t compressed_bytes) {
  XXH64_state_t* state = XXH64_createState();
  XXH64_reset(state, 0);
  XXH64_update(state, header, kChecksumOffset);
  XXH64_update(state, compressed, compressed_bytes);
  const uint64_t h = XXH64_digest(state);
  XXH64_freeState(state);
  return h;
}

Status corrupt(std::string_view name, uint64_t offset, const std::string& what) {
  return {StatusCode::kCorruption,
          "spill file " + std::string(name) + ": byte " + std::to_string(offset) + ": " + what};
}

// Decodes one payload: a varint with the structure stream's size, the structure stream, four
// bytes of position per record, then `stride` byte planes of attributes (to `attributes`).
bool decodePayload(std::string_view payload, uint64_t count, const SpillKey& key, std::vector<LineRecord>& out,
                   std::vector<uint8_t>* attributes) {
  const uint32_t line_count = key.line_count;
  const char* p = payload.data();
  const char* end = p + payload.size();
  uint64_t structure_bytes = 0;
  if (!getVarint(p, end, structure_bytes) || structure_bytes > uint64_t(end - p)) return false;
  const char* s_end = p + structure_bytes;
  const char* frac = s_end;
  if (uint64_t(end - frac) != count * (4 + uint64_t(key.stride))) return false;
  if (key.stride) {
    const char* planes = frac + count * 4;
    const size_t base = attributes->size();
    attributes->resize(base + count * key.stride);
    uint8_t* dst = attributes->data() + base;
    for (uint32_t j = 0; j < key.stride; ++j)
      for (uint64_t i = 0; i < count; ++i) dst[i * key.stride + j] = uint8_t(planes[j * count + i]);
  }
  uint64_t next_line = 0, decoded = 0;
  while (p != s_end) {
    uint64_t line_delta = 0, run = 0;
    if (!getVarint(p, s_end, line_delta) || !getVarint(p, s_end, run)) return false;
    const uint64_t line = next_line + line_delta;
    ++run;
    if (line >= line_count || run > count - decoded) return false;
    uint64_t edge = 0;
    for (uint64_t i = 0; i < run; ++i) {
      uint64_t code = 0;
      if (!getVarint(p, s_end, code)) return false;
      edge += code >> 1;
      const uint32_t f = loadLittleEndian<uint32_t>(frac);
      frac += 4;
      if (edge > 0x7fffffffu || f > kInterceptFracOne) return false;
      out.push_back({uint32_t(line), makeIntercept(uint32_t(edge), f, (code & 1) != 0)});
    }
    decoded += run;
    next_line = line + 1;
  }
  return decoded == count;
}

}  // namespace

SpillFrameEncoder::SpillFrameEncoder(int zstd_level) : cctx_(ZSTD_createCCtx()), level_(zstd_level) {}

SpillFrameEncoder::~SpillFrameEncoder() { ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(cctx_)); }

namespace {

// Sorts a slab's records by (line, intercept); with attributes (`stride` bytes each in
// `payload`) through a permutation, so that each record's attributes follow it. `order`,
// `sorted` and `attributes` are the encoder's scratch.
void sortRecords(std::span<LineRecord> records, std::span<uint8_t> payload, size_t stride, std::vector<uint32_t>& order,
                 std::vector<LineRecord>& sorted, std::vector<uint8_t>& attributes) {
  auto before = [](const LineRecord& a, const LineRecord& b) {
    return a.line != b.line ? a.line < b.line : a.intercept < b.intercept;
  };
  if (stride == 0) {
    std::sort(records.begin(), records.end(), before);
    return;
  }
  order.resize(records.size());
  for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return before(records[a], records[b]); });
  sorted.assign(records.begin(), records.end());
  attributes.assign(payload.begin(), payload.end());
  for (size_t i = 0; i < order.size(); ++i) {
    records[i] = sorted[order[i]];
    std::memcpy(payload.data() + i * stride, attributes.data() + order[i] * stride, stride);
  }
}

// The structure stream of sorted records (per line: the line gap, the record count - 1, then
// per record the edge gap and the entering bit, as varints) and their fractions, 4 bytes each
// little-endian (docs/spill_format.md).
void encodeStructure(std::span<const LineRecord> records, std::string& structure, std::string& fracs) {
  structure.clear();
  fracs.resize(records.size() * 4);
  uint64_t next_line = 0;
  for (size_t i = 0; i < records.size();) {
    const uint32_t line = records[i].line;
    size_t j = i;
    while (j < records.size() && records[j].line == line) ++j;
    putVarint(structure, line - next_line);
    putVarint(structure, j - i - 1);
    uint32_t edge = 0;
    for (size_t k = i; k < j; ++k) {
      const Intercept v = records[k].intercept;
      putVarint(structure, (uint64_t(interceptEdge(v) - edge) << 1) | uint64_t(isEntering(v)));
      edge = interceptEdge(v);
      storeLittleEndian<uint32_t>(fracs.data() + 4 * k, interceptFrac(v));
    }
    next_line = uint64_t(line) + 1;
    i = j;
  }
}

// The frame's header (docs/spill_format.md) in front of `compressed` bytes of a payload of
// `payload_bytes`, with its checksum.
void writeHeader(const SpillKey& key, uint64_t records, uint64_t payload_bytes, size_t compressed, char* h) {
  storeLittleEndian<uint32_t>(h + 0, kSpillMagic);
  storeLittleEndian<uint16_t>(h + 4, kSpillVersion);
  h[6] = char(key.family);
  h[7] = 0;
  storeLittleEndian<uint32_t>(h + 8, key.slab);
  storeLittleEndian<uint32_t>(h + 12, key.stride);
  storeLittleEndian<uint64_t>(h + 16, records);
  storeLittleEndian<uint64_t>(h + 24, payload_bytes);
  storeLittleEndian<uint64_t>(h + 32, compressed);
  storeLittleEndian<uint64_t>(h + kChecksumOffset, frameChecksum(h, h + kSpillHeaderBytes, compressed));
}

}  // namespace

Status SpillFrameEncoder::encode(const SpillKey& key, std::span<LineRecord> records, std::span<uint8_t> payload_in,
                                 std::string& frame) {
  MI_ASSERT(!records.empty() && payload_in.size() == records.size() * key.stride);
  const size_t stride = key.stride;
  sortRecords(records, payload_in, stride, order_, sorted_, attributes_);
  // Structure stream first (it compresses well), positions after (they barely do).
  std::string& structure = payload_;
  encodeStructure(records, structure, fracs_);
  std::string payload;
  payload.reserve(10 + structure.size() + fracs_.size() + payload_in.size());
  putVarint(payload, structure.size());
  payload += structure;
  payload += fracs_;
  // Byte planes: the same byte of every record's attributes together, since neighbouring
  // records along a line have similar attributes.
  const size_t count = records.size();
  const size_t planes_at = payload.size();
  payload.resize(planes_at + payload_in.size());
  for (size_t j = 0; j < stride; ++j)
    for (size_t i = 0; i < count; ++i) payload[planes_at + j * count + i] = char(payload_in[i * stride + j]);

  frame.resize(kSpillHeaderBytes + ZSTD_compressBound(payload.size()));
  const size_t compressed = ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(cctx_), frame.data() + kSpillHeaderBytes,
                                              frame.size() - kSpillHeaderBytes, payload.data(), payload.size(), level_);
  if (ZSTD_isError(compressed))
    return ioError(std::string("zstd compression failed: ") + ZSTD_getErrorName(compressed));
  frame.resize(kSpillHeaderBytes + compressed);
  writeHeader(key, records.size(), payload.size(), compressed, frame.data());
  return Status::ok();
}

Status decodeSpillFile(std::string_view name, std::string_view bytes, const SpillKey& key, uint64_t expected_records,
                       std::vector<LineRecord>& out, std::vector<uint8_t>* attributes) {
  MI_ASSERT(key.stride == 0 || attributes);
  uint64_t total = 0;
  std::string payload;
  size_t at = 0;
  while (at < bytes.size()) {
    const char* h = bytes.data() + at;
    if (bytes.size() - at < kSpillHeaderBytes)
      return corrupt(name, at, "truncated frame header (" + std::to_string(bytes.size() - at) + " bytes left)");
    if (loadLittleEndian<uint32_t>(h) != kSpillMagic)
      return corrupt(name, at, "bad frame magic (trailing or overwritten bytes)");
    if (loadLittleEndian<uint16_t>(h + 4) != kSpillVersion)
      return corrupt(name, at, "unsupported format version " + std::to_string(loadLittleEndian<uint16_t>(h + 4)));
    const uint64_t count = loadLittleEndian<uint64_t>(h + 16), payload_bytes = loadLittleEndian<uint64_t>(h + 24),
                   compressed = loadLittleEndian<uint64_t>(h + 32);
    if (compressed > bytes.size() - at - kSpillHeaderBytes)
      return corrupt(name, at,
                     "truncated frame (" + std::to_string(compressed) + " compressed bytes announced, " +
                         std::to_string(bytes.size() - at - kSpillHeaderBytes) + " present)");
    if (loadLittleEndian<uint64_t>(h + kChecksumOffset) != frameChecksum(h, h + kSpillHeaderBytes, compressed))
      return corrupt(name, at, "checksum mismatch");
    if (uint8_t(h[6]) != uint8_t(key.family) || loadLittleEndian<uint32_t>(h + 8) != key.slab)
      return corrupt(name, at, "frame belongs to another slab or family");
    if (loadLittleEndian<uint32_t>(h + 12) != key.stride)
      return corrupt(name, at,
                     "frame holds " + std::to_string(loadLittleEndian<uint32_t>(h + 12)) +
                         " attribute bytes per record, not " + std::to_string(key.stride));
    // Checked before allocating: a record takes at least five payload bytes besides its
    // attributes. No buffer holds 2^40 records, and below that the products cannot overflow.
    const uint64_t per_record = 5 + uint64_t(key.stride);
    if (count == 0 || count > (uint64_t(1) << 40) || payload_bytes < count * per_record ||
        payload_bytes > count * (per_record + 15) + 16)
      return corrupt(name, at, "implausible record count or payload size");
    payload.resize(payload_bytes);
    const size_t got = ZSTD_decompress(payload.data(), payload.size(), h + kSpillHeaderBytes, compressed);
    if (ZSTD_isError(got) || got != payload_bytes) return corrupt(name, at, "zstd frame does not decode");
    const size_t before = out.size();
    const size_t attributes_before = attributes ? attributes->size() : 0;
    if (!decodePayload(payload, count, key, out, attributes)) {
      out.resize(before);
      if (attributes) attributes->resize(attributes_before);
      return corrupt(name, at, "records do not decode");
    }
    total += count;
    at += kSpillHeaderBytes + compressed;
  }
  if (total != expected_records)
    return corrupt(name, at,
                   "holds " + std::to_string(total) + " records, " + std::to_string(expected_records) +
                       " were written (truncated file?)");
  return Status::ok();
}

Status appendToFile(const std::string& path, std::string_view frame) {
  File file;
  MI_RETURN_IF_ERROR(File::open(path, O_WRONLY | O_CREAT | O_APPEND, file, 0600, "spill file " + path));
  MI_RETURN_IF_ERROR(file.write(frame.data(), frame.size()));
  return file.close();
}

Status readWholeFile(const std::string& path, std::string& bytes) {
  File file;
  MI_RETURN_IF_ERROR(File::open(path, O_RDONLY, file, 0, "spill file " + path));
  return file.readToEnd(bytes);
}

}  // namespace mi::ooc
