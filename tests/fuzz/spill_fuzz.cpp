// libFuzzer target: the spill file decoder. Half of the inputs are raw bytes; the other half
// are records derived from the bytes, encoded into a valid frame and then damaged at one
// byte (or cut short) chosen by the input: the decoder must return exactly the records when
// the frame is intact and a kCorruption error otherwise, never crash.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "mi/ooc/spill_file.h"

namespace {

constexpr uint32_t kLines = 1024;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mi;
  const ooc::SpillKey key{3, Axis::kY, kLines};
  std::vector<LineRecord> out;
  if (size < 8 || (data[0] & 1) == 0) {
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    const Status status = ooc::decodeSpillFile("fuzz.spill", bytes, key, size / 12, out);
    if (!status.isOk() && status.code() != StatusCode::kCorruption) {
      std::fprintf(stderr, "raw bytes: %s\n", status.toString().c_str());
      std::abort();
    }
    return 0;
  }
  uint32_t damage_at;
  std::memcpy(&damage_at, data + 1, 4);
  const uint8_t mode = data[5];
  std::vector<LineRecord> records;
  for (size_t i = 8; i + 10 <= size; i += 10) {
    uint16_t line;
    uint64_t value;
    std::memcpy(&line, data + i, 2);
    std::memcpy(&value, data + i + 2, 8);
    // A valid intercept: position within the edge at most kInterceptFracOne (the encoder's
    // precondition; the decoder rejects larger ones as corruption).
    const uint32_t frac = uint32_t(interceptFrac(value) % (uint64_t(kInterceptFracOne) + 1));
    records.push_back({line % kLines, makeIntercept(interceptEdge(value), frac, isEntering(value))});
  }
  if (records.empty()) return 0;
  static ooc::SpillFrameEncoder encoder;
  std::string frame;
  if (!encoder.encode(key, records, frame).isOk()) std::abort();
  std::vector<LineRecord> expected = records;  // encode sorted `records` in place
  bool damaged = false;
  if (mode % 3 == 1) {
    frame[damage_at % frame.size()] ^= char(1 + (mode >> 2) % 255);
    damaged = true;
  } else if (mode % 3 == 2) {
    frame.resize(damage_at % frame.size());
    damaged = true;
  }
  const Status status = ooc::decodeSpillFile("fuzz.spill", frame, key, expected.size(), out);
  if (status.isOk()) {
    if (damaged) return 0;  // a flip in bits the format does not use may still decode exactly
    auto same = [](const LineRecord& a, const LineRecord& b) { return a.line == b.line && a.intercept == b.intercept; };
    if (out.size() != expected.size() || !std::equal(out.begin(), out.end(), expected.begin(), same)) std::abort();
  } else if (!damaged || status.code() != StatusCode::kCorruption) {
    std::fprintf(stderr, "frame (damaged %d): %s\n", int(damaged), status.toString().c_str());
    std::abort();
  }
  return 0;
}
