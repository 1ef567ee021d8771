// Private to the sources: builds a FamilyTable line by line in parallel, with the output
// independent of the thread count (lines are cut into fixed blocks, concatenated in order).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "mi/intercept_table.h"
#include "mi/parallel.h"

namespace mi::detail {

/// Calls fill(line, values, scratch) for every line; fill appends that line's sorted
/// intercepts to `values` and may keep state in the per-thread `scratch` (a Scratch).
template <class Scratch, class Fill>
void fillFamilyTable(uint32_t line_count, const Fill& fill, FamilyTable& out) {
  constexpr uint32_t kBlockLines = 512;
  const uint32_t blocks = (line_count + kBlockLines - 1) / kBlockLines;
  std::vector<std::vector<Intercept>> block_values(blocks);
  std::vector<uint32_t> counts(line_count, 0);
  PerThread<Scratch> scratch;
  forEachRange(0, blocks, 1, [&](size_t lo, size_t hi) {
    Scratch& s = scratch.local();
    for (size_t block = lo; block < hi; ++block) {
      std::vector<Intercept>& values = block_values[block];
      const uint32_t end = std::min(line_count, uint32_t(block + 1) * kBlockLines);
      for (uint32_t line = uint32_t(block) * kBlockLines; line < end; ++line) {
        const size_t before = values.size();
        fill(line, values, s);
        counts[line] = uint32_t(values.size() - before);
      }
    }
  });
  out.offsets.assign(size_t(line_count) + 1, 0);
  for (uint32_t l = 0; l < line_count; ++l) out.offsets[l + 1] = out.offsets[l] + counts[l];
  out.values.clear();
  out.values.reserve(out.offsets[line_count]);
  for (const std::vector<Intercept>& v : block_values) out.values.insert(out.values.end(), v.begin(), v.end());
}

}  // namespace mi::detail
