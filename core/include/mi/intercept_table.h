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
/// sorted along the line.
struct FamilyTable {
  std::vector<uint32_t> offsets;
  std::vector<Intercept> values;

  uint32_t lineCount() const { return offsets.empty() ? 0 : uint32_t(offsets.size() - 1); }
  std::span<const Intercept> line(uint32_t l) const {
    return {values.data() + offsets[l], values.data() + offsets[l + 1]};
  }
};

/// Removes, along one sorted line, every pair of consecutive intercepts that lie on the same
/// cell edge with discordant signs, repeatedly, until no such pair remains (the paper's
/// "removal", Figure 2). Works in place; returns the new end.
Intercept* removeDiscordantPairs(Intercept* begin, Intercept* end);

/// Rewrites each line of `table` in place, in parallel: `rewrite(line, begin, end)` returns
/// the line's new end. The lines that shrank are then closed up in line order, so the result
/// does not depend on threads; when none shrank nothing moves.
void rewriteLines(FamilyTable& table, const std::function<Intercept*(uint32_t, Intercept*, Intercept*)>& rewrite);

/// Builds a family table from unsorted records (consumed): counting sort by line, sort along
/// each line, then removal.
void buildFamilyTable(uint32_t line_count, std::vector<LineRecord>&& records, FamilyTable& out);

/// The three family tables of one slab.
struct SlabTables {
  int32_t begin = 0, end = 0;  ///< cell layers [begin, end)
  FamilyTable family[kAxisCount];

  const FamilyTable& x() const { return family[0]; }
  const FamilyTable& y() const { return family[1]; }
  const FamilyTable& z() const { return family[2]; }
};

}  // namespace mi
