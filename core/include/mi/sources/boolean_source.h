// Booleans of solids as interval logic on the intercept lists of each grid line
// (Rocchini et al. 2001, section 3.2 and Figure 4): the children's sorted lists are merged in
// one pass, the inside state of each child is tracked, and an intercept is kept where the
// combined state changes. Nothing is moved: every result intercept is one of a child's
// intercepts (with its sign flipped for the subtracted children), so result vertices lie on
// the input surfaces.
//
// Inside a child means a positive winding count along the line (entering +1, leaving -1,
// starting outside at the grid border). For a closed, oriented child this is ordinary
// membership; for a soup of overlapping closed shells (nested entering intercepts) it is
// their union, so a one-child union regularizes such a soup.
//
// Attributes. Each result intercept is one child's, so it keeps that child's attributes: those
// of the operand whose surface it lies on. Children with different attributes are brought to
// one layout, their properties merged by name (mergeLayouts); a property a child lacks is 0.
//
// Ties. Equal intercepts are taken leaving first, then in child order, so solids that touch
// along a face are fused by a union and do not overlap in an intersection; the zero-width
// pairs this leaves on one cell edge are removed by removeDiscordantPairs.
#pragma once

#include <span>
#include <vector>

#include "mi/slab_source.h"

namespace mi {

enum class BoolOp {
  kUnion,                ///< inside any child
  kIntersection,         ///< inside every child
  kDifference,           ///< inside the first child and no other
  kSymmetricDifference,  ///< inside an odd number of children
};

/// The attributes of a combineLine: child c's line carries `stride` bytes per intercept from
/// in[c]; the attributes of every intercept appended to the result are appended to `*out`.
struct LinePayloads {
  uint32_t stride = 0;  ///< 0: no attributes (in and out unused)
  std::span<const uint8_t* const> in;
  std::vector<uint8_t>* out = nullptr;
};

/// Combines one line: `lines[c]` is child c's sorted list, the result (sorted, without
/// discordant pairs on one edge) is appended to `out`, which grows by at most
/// combineLineBound(lines). `winding[c]` holds child c's winding count where the line starts
/// (0 at the grid border) and receives it where the line ends, so a Z-line cut into slabs is
/// combined piece by piece. `cursor` is caller scratch. Returns the number of intercepts
/// appended. Precondition: winding.size() == lines.size() (== payloads.in.size() with a stride).
size_t combineLine(BoolOp op, std::span<const std::span<const Intercept>> lines, std::span<int> winding,
                   std::vector<size_t>& cursor, std::vector<Intercept>& out, const LinePayloads& payloads = {});

/// Upper bound of combineLine's output: the total input size.
size_t combineLineBound(std::span<const std::span<const Intercept>> lines);

/// A CSG node: the boolean of its children, slab by slab (only one slab of each child is in
/// memory at a time, plus one winding count per child and Z-line). Children are evaluated line by line, so trees nest.
class BooleanSource final : public SlabSource {
 public:
  /// Children must outlive the source and be made for the same grid and slab plan.
  /// Precondition: at least one child.
  BooleanSource(BoolOp op, std::vector<SlabSource*> children);

  Status slab(int slab, SlabTables& out) override;
  /// The children's attributes merged by name.
  const AttributeLayout& attributeLayout() const override { return layout_; }

 private:
  BoolOp op_;
  std::vector<SlabSource*> children_;
  AttributeLayout layout_;
  /// Winding of every child at the top of the slabs done so far, per Z-line (line-major).
  std::vector<int> z_winding_;
};

}  // namespace mi
