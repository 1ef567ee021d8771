#include "mi/intercept_table.h"

#include <algorithm>
#include <atomic>

#include "mi/parallel.h"

namespace mi {

namespace {

constexpr size_t kLineGrain = 4096;

}  // namespace

Intercept* removeDiscordantPairs(Intercept* begin, Intercept* end) {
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
    *top++ = *it;
  }
  return top;
}

void rewriteLines(FamilyTable& table, const std::function<Intercept*(uint32_t, Intercept*, Intercept*)>& rewrite) {
  const uint32_t lines = table.lineCount();
  std::vector<uint32_t> kept(lines);
  std::atomic<bool> shrank{false};
  forEachRange(0, lines, kLineGrain, [&](size_t lo, size_t hi) {
    bool any = false;
    for (size_t l = lo; l < hi; ++l) {
      Intercept* b = table.values.data() + table.offsets[l];
      Intercept* e = table.values.data() + table.offsets[l + 1];
      kept[l] = uint32_t((b == e ? e : rewrite(uint32_t(l), b, e)) - b);
      any = any || b + kept[l] != e;
    }
    if (any) shrank = true;
  });
  if (!shrank) return;
  uint32_t write = 0;
  for (uint32_t l = 0; l < lines; ++l) {
    const uint32_t read = table.offsets[l];
    table.offsets[l] = write;
    if (kept[l] && read != write) std::copy_n(table.values.begin() + read, kept[l], table.values.begin() + write);
    write += kept[l];
  }
  table.offsets[lines] = write;
  table.values.resize(write);
}

void buildFamilyTable(uint32_t line_count, std::vector<LineRecord>&& records, FamilyTable& out) {
  // Counting sort by line: offsets[l + 1] counts line l - 1 first, becomes the start of line l
  // after the prefix sum, and the end of line l (the start of l + 1) after the scatter.
  std::vector<uint32_t> offsets(size_t(line_count) + 1, 0);
  for (const LineRecord& r : records)
    if (r.line + 1 < line_count) ++offsets[r.line + 2];
  for (uint32_t l = 1; l < line_count; ++l) offsets[l + 1] += offsets[l];
  out.values.resize(records.size());
  for (const LineRecord& r : records) out.values[offsets[r.line + 1]++] = r.intercept;
  records.clear();
  records.shrink_to_fit();
  out.offsets = std::move(offsets);

  // Sort and clean each line; lines are independent.
  rewriteLines(out, [](uint32_t, Intercept* b, Intercept* e) {
    std::sort(b, e);
    return removeDiscordantPairs(b, e);
  });
  out.values.shrink_to_fit();
}

}  // namespace mi
