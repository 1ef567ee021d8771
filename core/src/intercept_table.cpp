#include "mi/intercept_table.h"

#include <algorithm>

#include "mi/parallel.h"

namespace mi {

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

void buildFamilyTable(uint32_t line_count, std::vector<LineRecord>&& records, FamilyTable& out) {
  std::vector<uint32_t> offsets(size_t(line_count) + 1, 0);
  for (const LineRecord& r : records) ++offsets[r.line + 1];
  for (uint32_t l = 0; l < line_count; ++l) offsets[l + 1] += offsets[l];

  std::vector<Intercept> values(records.size());
  {
    std::vector<uint32_t> cursor(offsets.begin(), offsets.end() - 1);
    for (const LineRecord& r : records) values[cursor[r.line]++] = r.intercept;
  }
  records.clear();
  records.shrink_to_fit();

  // Sort and clean each line in parallel; lines are independent. Kept lengths are written to
  // `kept` and compacted afterwards in line order, so the result does not depend on threads.
  std::vector<uint32_t> kept(line_count, 0);
  forEachRange(0, line_count, 4096, [&](size_t lo, size_t hi) {
    for (size_t l = lo; l < hi; ++l) {
      Intercept* b = values.data() + offsets[l];
      Intercept* e = values.data() + offsets[l + 1];
      if (b == e) continue;
      std::sort(b, e);
      kept[l] = uint32_t(removeDiscordantPairs(b, e) - b);
    }
  });

  uint32_t write = 0;
  for (uint32_t l = 0; l < line_count; ++l) {
    const uint32_t read = offsets[l];
    offsets[l] = write;
    if (kept[l] && read != write) std::copy_n(values.begin() + read, kept[l], values.begin() + write);
    write += kept[l];
  }
  offsets[line_count] = write;
  values.resize(write);
  values.shrink_to_fit();
  out.offsets = std::move(offsets);
  out.values = std::move(values);
}

}  // namespace mi
