#include "mi/intercept_table.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <numeric>

#include "mi/parallel.h"

namespace mi {

namespace {

constexpr size_t kLineGrain = 4096;
// sortLine sorts lines up to this long, with attributes up to this many bytes, in place.
constexpr size_t kInsertionSortBelow = 16;
constexpr size_t kInsertionSortStride = 64;

}  // namespace

Intercept* removeDiscordantPairs(Intercept* begin, Intercept* end, uint8_t* payload, uint32_t stride) {
  // The kept prefix acts as a stack: a new intercept cancels the top when both share an edge
  // and differ in sign, which also exposes pairs formed by earlier removals.
  Intercept* top = begin;
  for (Intercept* it = begin; it != end; ++it) {
    if (top != begin) {
      const Intercept prev = *(top - 1);
      if (interceptEdge(prev) == interceptEdge(*it) && isEntering(prev) != isEntering(*it)) {
        --top;
        continue;
      }
    }
    if (payload && top != it)
      std::memcpy(payload + size_t(top - begin) * stride, payload + size_t(it - begin) * stride, stride);
    *top++ = *it;
  }
  return top;
}

void sortLine(Intercept* begin, Intercept* end, uint8_t* payload, uint32_t stride) {
  const size_t n = size_t(end - begin);
  if (!payload) {
    std::sort(begin, end);
    return;
  }
  if (n <= kInsertionSortBelow && stride <= kInsertionSortStride) {
    // Lines hold a few intercepts: an insertion sort moves each with its attributes. Records
    // that compare equal have equal values and bytes, so the result is the permutation's.
    uint8_t held[kInsertionSortStride];
    for (size_t i = 1; i < n; ++i) {
      const Intercept v = begin[i];
      const uint8_t* bytes = payload + i * stride;
      auto before = [&](size_t j) {
        return v != begin[j] ? v < begin[j] : std::memcmp(bytes, payload + j * stride, stride) < 0;
      };
      if (!before(i - 1)) continue;
      std::memcpy(held, bytes, stride);
      bytes = held;
      size_t j = i;
      do {
        begin[j] = begin[j - 1];
        std::memcpy(payload + j * stride, payload + (j - 1) * stride, stride);
        --j;
      } while (j > 0 && before(j - 1));
      begin[j] = v;
      std::memcpy(payload + j * stride, held, stride);
    }
    return;
  }
  thread_local std::vector<uint32_t> order;
  thread_local std::vector<Intercept> values;
  thread_local std::vector<uint8_t> bytes;
  order.resize(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    if (begin[a] != begin[b]) return begin[a] < begin[b];
    return std::memcmp(payload + size_t(a) * stride, payload + size_t(b) * stride, stride) < 0;
  });
  values.assign(begin, end);
  bytes.assign(payload, payload + n * stride);
  for (size_t i = 0; i < n; ++i) {
    begin[i] = values[order[i]];
    std::memcpy(payload + i * stride, bytes.data() + size_t(order[i]) * stride, stride);
  }
}

void rewriteLines(FamilyTable& table,
                  const std::function<Intercept*(uint32_t, Intercept*, Intercept*, uint8_t*)>& rewrite) {
  // A line that shrank fills its dropped tail with kDropped (no intercept has that value, its
  // edge being past any grid's): no per-line array is needed, and the lines are closed up
  // only when one shrank.
  constexpr Intercept kDropped = ~Intercept(0);
  const uint32_t lines = table.lineCount();
  const size_t stride = table.stride;
  std::atomic<bool> shrank{false};
  forEachRange(0, lines, kLineGrain, [&](size_t lo, size_t hi) {
    bool any = false;
    table.forEachOccupiedLine(uint32_t(lo), uint32_t(hi), [&](uint32_t l) {
      Intercept* b = table.values.data() + table.offsets[l];
      Intercept* e = table.values.data() + table.offsets[l + 1];
      uint8_t* payload = stride ? table.payload.data() + size_t(table.offsets[l]) * stride : nullptr;
      Intercept* kept = rewrite(l, b, e, payload);
      if (kept == e) return;
      std::fill(kept, e, kDropped);
      any = true;
    });
    if (any) shrank = true;
  });
  if (!shrank) return;
  uint32_t write = 0;
  for (uint32_t l = 0; l < lines; ++l) {
    const uint32_t read = table.offsets[l];
    uint32_t end = table.offsets[l + 1];  // not yet rewritten
    while (end != read && table.values[end - 1] == kDropped) --end;
    const uint32_t kept = end - read;
    table.offsets[l] = write;
    if (kept && read != write) {
      std::copy_n(table.values.begin() + read, kept, table.values.begin() + write);
      if (stride)
        std::memmove(table.payload.data() + size_t(write) * stride, table.payload.data() + size_t(read) * stride,
                     size_t(kept) * stride);
    }
    write += kept;
  }
  table.offsets[lines] = write;
  table.values.resize(write);
  table.payload.resize(size_t(write) * stride);
}

void buildFamilyTable(uint32_t line_count, RecordBatch&& records, uint32_t stride, FamilyTable& out) {
  // Counting sort by line: offsets[l + 1] counts line l - 1 first, becomes the start of line l
  // after the prefix sum, and the end of line l (the start of l + 1) after the scatter.
  // `out`'s buffers are reused: a caller that seals slab after slab into one table allocates
  // the (grid-sized) line offsets once.
  std::vector<uint32_t>& offsets = out.offsets;
  offsets.assign(size_t(line_count) + 1, 0);
  for (const LineRecord& r : records.records)
    if (r.line + 1 < line_count) ++offsets[r.line + 2];
  for (uint32_t l = 1; l < line_count; ++l) offsets[l + 1] += offsets[l];
  out.values.resize(records.size());
  out.stride = stride;
  out.payload.resize(records.size() * stride);
  if (stride == 0) {
    for (const LineRecord& r : records.records) out.values[offsets[r.line + 1]++] = r.intercept;
  } else {
    for (size_t i = 0; i < records.size(); ++i) {
      const uint32_t at = offsets[records.records[i].line + 1]++;
      out.values[at] = records.records[i].intercept;
      std::memcpy(out.payload.data() + size_t(at) * stride, records.payload.data() + i * stride, stride);
    }
  }
  records = RecordBatch();

  // Sort and clean each line; lines are independent.
  rewriteLines(out, [stride](uint32_t, Intercept* b, Intercept* e, uint8_t* payload) {
    sortLine(b, e, payload, stride);
    return removeDiscordantPairs(b, e, payload, stride);
  });
  out.values.shrink_to_fit();
  out.payload.shrink_to_fit();
}

}  // namespace mi
