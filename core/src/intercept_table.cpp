#include "mi/intercept_table.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <numeric>

#include "mi/parallel.h"

namespace mi {

namespace {

constexpr size_t kLineGrain = 4096;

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

void rewriteLines(FamilyTable& table,
                  const std::function<Intercept*(uint32_t, Intercept*, Intercept*, uint8_t*)>& rewrite) {
  const uint32_t lines = table.lineCount();
  const size_t stride = table.stride;
  std::vector<uint32_t> kept(lines);
  std::atomic<bool> shrank{false};
  forEachRange(0, lines, kLineGrain, [&](size_t lo, size_t hi) {
    bool any = false;
    for (size_t l = lo; l < hi; ++l) {
      Intercept* b = table.values.data() + table.offsets[l];
      Intercept* e = table.values.data() + table.offsets[l + 1];
      uint8_t* payload = stride ? table.payload.data() + size_t(table.offsets[l]) * stride : nullptr;
      kept[l] = uint32_t((b == e ? e : rewrite(uint32_t(l), b, e, payload)) - b);
      any = any || b + kept[l] != e;
    }
    if (any) shrank = true;
  });
  if (!shrank) return;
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
  // Counting sort by line: offsets[l + 1] counts line l - 1 first, becomes the start of line l
  // after the prefix sum, and the end of line l (the start of l + 1) after the scatter.
  std::vector<uint32_t> offsets(size_t(line_count) + 1, 0);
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
  out.offsets = std::move(offsets);

  // Sort and clean each line; lines are independent.
  rewriteLines(out, [stride](uint32_t, Intercept* b, Intercept* e, uint8_t* payload) {
    sortLine(b, e, payload, stride);
    return removeDiscordantPairs(b, e, payload, stride);
  });
  out.values.shrink_to_fit();
  out.payload.shrink_to_fit();
}

}  // namespace mi
