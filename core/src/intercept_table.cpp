#include "mi/intercept_table.h"

#include <algorithm>
#include <cstring>
#include <numeric>

#include "mi/parallel.h"

namespace mi {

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
  if (!payload) {
    std::sort(begin, end);
    return;
  }
  const size_t n = size_t(end - begin);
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

void compactLines(std::span<const uint32_t> kept, FamilyTable& table) {
  const uint32_t lines = uint32_t(kept.size());
  const size_t stride = table.stride;
  uint32_t write = 0;
  for (uint32_t l = 0; l < lines; ++l) {
    const uint32_t read = table.offsets[l];
    table.offsets[l] = write;
    if (kept[l] && read != write) {
      std::copy_n(table.values.begin() + read, kept[l], table.values.begin() + write);
      if (stride)
        std::memmove(table.payload.data() + size_t(write) * stride, table.payload.data() + size_t(read) * stride,
                     size_t(kept[l]) * stride);
    }
    write += kept[l];
  }
  table.offsets[lines] = write;
  table.values.resize(write);
  table.payload.resize(size_t(write) * stride);
}

void buildFamilyTable(uint32_t line_count, RecordBatch&& records, uint32_t stride, FamilyTable& out) {
  std::vector<uint32_t> offsets(size_t(line_count) + 1, 0);
  for (const LineRecord& r : records.records) ++offsets[r.line + 1];
  for (uint32_t l = 0; l < line_count; ++l) offsets[l + 1] += offsets[l];

  std::vector<Intercept> values(records.size());
  std::vector<uint8_t> payload(records.size() * stride);
  {
    std::vector<uint32_t> cursor(offsets.begin(), offsets.end() - 1);
    for (size_t i = 0; i < records.size(); ++i) {
      const uint32_t at = cursor[records.records[i].line]++;
      values[at] = records.records[i].intercept;
      if (stride) std::memcpy(payload.data() + size_t(at) * stride, records.payload.data() + i * stride, stride);
    }
  }
  records = RecordBatch();

  // Sort and clean each line in parallel; lines are independent. Kept lengths are written to
  // `kept` and compacted afterwards in line order, so the result does not depend on threads.
  std::vector<uint32_t> kept(line_count, 0);
  forEachRange(0, line_count, 4096, [&](size_t lo, size_t hi) {
    for (size_t l = lo; l < hi; ++l) {
      Intercept* b = values.data() + offsets[l];
      Intercept* e = values.data() + offsets[l + 1];
      if (b == e) continue;
      uint8_t* p = stride ? payload.data() + size_t(offsets[l]) * stride : nullptr;
      sortLine(b, e, p, stride);
      kept[l] = uint32_t(removeDiscordantPairs(b, e, p, stride) - b);
    }
  });

  out.offsets = std::move(offsets);
  out.values = std::move(values);
  out.stride = stride;
  out.payload = std::move(payload);
  compactLines(kept, out);
  out.values.shrink_to_fit();
  out.payload.shrink_to_fit();
}

}  // namespace mi
