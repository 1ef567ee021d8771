// Which parts of a grid line are inside, for inputs that are not clean closed surfaces: the
// rule applied along every line when a slab is sealed, after the paper's removal.
//
// Along a line, the winding number w starts at 0 before the first intercept and each
// intercept adds +1 when entering and -1 when leaving. A clean closed surface gives w in
// {0, 1} and the rules leave its intercepts unchanged. Real scans do not:
// - kNonZero (default): inside where w != 0. Overlapping, unmerged range-map sheets and
//   self-intersecting or doubled surfaces (w reaching 2 or more) give their union; only the
//   intercepts where w changes between zero and non-zero are kept, with their sign rewritten.
//   A line that does not return to w = 0 after an even number of crossings went through a
//   flipped patch (orientation is the least reliable thing in a scan): it is sealed by
//   even-odd, which ignores orientation.
// - kEvenOdd: inside where w is odd, i.e. after an odd number of crossings. Ignores the
//   orientation of every triangle: for inputs whose orientation is unreliable (flipped
//   patches, inconsistently oriented soups); overlapping sheets cancel instead.
// A line with an odd number of crossings (under either rule) crossed the surface through a
// hole: its intercepts are not trustworthy as a whole, so the rule leaves it as the removal
// left it. The cells around the defect then come out non-canonical and the
// hole closer (hole_closer.h) repairs the surface there from the neighbouring lines' triangles.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "mi/intercept.h"
#include "mi/intercept_table.h"

namespace mi {

enum class InsideRule : uint8_t { kNonZero, kEvenOdd };

/// "nonzero" or "evenodd"; false for anything else.
bool parseInsideRule(std::string_view name, InsideRule& rule);
const char* insideRuleName(InsideRule rule);

/// Entering minus leaving intercepts of one line (its winding change).
int32_t windingChange(std::span<const Intercept> line);

/// Applies `rule` to every line of `table` (sorted and reduced). `winding[l]` is line l's
/// winding before its first intercept here and becomes the winding after its last one (a line
/// cut by slabs carries it to the next table); an empty span means every line starts at 0.
/// `total[l]` is the winding change of the whole line l, all tables together; an empty span
/// means the lines are complete in this table. Lines with an odd total are left unchanged. Sizes must
/// be 0 or table.lineCount(). Output does not depend on the thread count.
void applyInsideRule(InsideRule rule, std::span<int32_t> winding, std::span<const int32_t> total, FamilyTable& table);

}  // namespace mi
