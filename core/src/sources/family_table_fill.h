// Private to the sources: builds a FamilyTable line by line in parallel, with the output
// independent of the thread count (lines are cut into fixed blocks, concatenated in order).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "mi/intercept_table.h"
#include "mi/parallel.h"

namespace mi::detail {

/// Calls fill(line, values, payload, scratch) for every line; fill appends that line's sorted
/// intercepts to `values`, their attributes (`stride` bytes each; none when 0) to `payload`,
/// and may keep state in the per-thread `scratch` (a Scratch).
template <class Scratch, class Fill>
void fillFamilyTable(uint32_t line_count, uint32_t stride, const Fill& fill, FamilyTable& out) {
  constexpr uint32_t kBlockLines = 512;
  const uint32_t blocks = (line_count + kBlockLines - 1) / kBlockLines;
  std::vector<std::vector<Intercept>> block_values(blocks);
  std::vector<std::vector<uint8_t>> block_payload(blocks);
  // Line l's count goes to offsets[l + 1] and becomes its end after the prefix sum: no other
  // per-line array (the planner charges 4 B per line, ram_budget.cpp).
  out.offsets.assign(size_t(line_count) + 1, 0);
  PerThread<Scratch> scratch;
  forEachRange(0, blocks, 1, [&](size_t lo, size_t hi) {
    Scratch& s = scratch.local();
    for (size_t block = lo; block < hi; ++block) {
      std::vector<Intercept>& values = block_values[block];
      const uint32_t end = std::min(line_count, uint32_t(block + 1) * kBlockLines);
      for (uint32_t line = uint32_t(block) * kBlockLines; line < end; ++line) {
        const size_t before = values.size();
        fill(line, values, block_payload[block], s);
        out.offsets[size_t(line) + 1] = uint32_t(values.size() - before);
      }
    }
  });
  for (uint32_t l = 0; l < line_count; ++l) out.offsets[l + 1] += out.offsets[l];
  out.values.clear();
  out.values.reserve(out.offsets[line_count]);
  for (const std::vector<Intercept>& v : block_values) out.values.insert(out.values.end(), v.begin(), v.end());
  out.stride = stride;
  out.payload.clear();
  out.payload.reserve(size_t(out.offsets[line_count]) * stride);
  for (const std::vector<uint8_t>& p : block_payload) out.payload.insert(out.payload.end(), p.begin(), p.end());
}

}  // namespace mi::detail
