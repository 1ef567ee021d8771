// Sorted, cleaned intercept lists of one slab, in compressed-row form per line family.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "mi/intercept.h"
#include "mi/slab.h"

namespace mi {

/// Intercepts of every line of one family: line l owns values[offsets[l] .. offsets[l + 1]),
/// sorted along the line. With vertex attributes (stride > 0), value i's attributes are
/// payload[i * stride .. (i + 1) * stride); without, payload is empty.
struct FamilyTable {
  std::vector<uint32_t> offsets;
  std::vector<Intercept> values;
  uint32_t stride = 0;
  std::vector<uint8_t> payload;

  uint32_t lineCount() const { return offsets.empty() ? 0 : uint32_t(offsets.size() - 1); }
  std::span<const Intercept> line(uint32_t l) const {
    return {values.data() + offsets[l], values.data() + offsets[l + 1]};
  }
  const uint8_t* attributes(size_t value) const { return payload.data() + value * stride; }

  /// Calls f(l) for every line l in [lo, hi) that holds an intercept, in order. Runs of empty
  /// lines are skipped a block at a time (a slab holds every Z line of the grid, most of them
  /// empty), so a sparse family costs about one offset read per block, not per line.
  template <class F>
  void forEachOccupiedLine(uint32_t lo, uint32_t hi, F&& f) const {
    constexpr uint32_t kCoarse = 1024, kFine = 64;
    for (uint32_t l = lo; l < hi;) {
      const uint32_t coarse_end = hi - l > kCoarse ? l + kCoarse : hi;
      if (offsets[l] == offsets[coarse_end]) {
        l = coarse_end;
        continue;
      }
      while (l < coarse_end) {
        const uint32_t fine_end = coarse_end - l > kFine ? l + kFine : coarse_end;
        if (offsets[l] == offsets[fine_end]) {
          l = fine_end;
          continue;
        }
        for (; l < fine_end; ++l)
          if (offsets[l] != offsets[l + 1]) f(l);
      }
    }
  }
};

/// Removes, along one sorted line, every pair of consecutive intercepts that lie on the same
/// cell edge with discordant signs, repeatedly, until no such pair remains (the paper's
/// "removal", Figure 2). Works in place; returns the new end. `payload`, when not null, holds
/// `stride` bytes per intercept of [begin, end) and is compacted along with them.
Intercept* removeDiscordantPairs(Intercept* begin, Intercept* end, uint8_t* payload = nullptr, uint32_t stride = 0);

/// Sorts one line along itself. Equal intercepts with different payloads (two surface points
/// closer than the 2^-31-cell resolution) are ordered by their payload bytes, so which one
/// survives removal does not depend on the order records arrived in.
void sortLine(Intercept* begin, Intercept* end, uint8_t* payload, uint32_t stride);

/// Rewrites each line of `table` in place, in parallel: `rewrite(line, begin, end, payload)`
/// returns the line's new end; `payload` (null when table.stride is 0) holds the line's
/// attributes, to be kept in step with its intercepts. The lines that shrank are then closed
/// up in line order, payloads with them, so the result does not depend on threads; when none
/// shrank nothing moves.
void rewriteLines(FamilyTable& table,
                  const std::function<Intercept*(uint32_t, Intercept*, Intercept*, uint8_t*)>& rewrite);

/// Builds a family table from unsorted records (consumed) carrying `stride` payload bytes
/// each: counting sort by line, sort along each line (sortLine), then removal.
void buildFamilyTable(uint32_t line_count, RecordBatch&& records, uint32_t stride, FamilyTable& out);

/// The three family tables of one slab.
struct SlabTables {
  int32_t begin = 0, end = 0;  ///< cell layers [begin, end)
  FamilyTable family[kAxisCount];

  const FamilyTable& x() const { return family[0]; }
  const FamilyTable& y() const { return family[1]; }
  const FamilyTable& z() const { return family[2]; }
};

}  // namespace mi
