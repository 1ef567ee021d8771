// Sources defined by a point membership test: analytic primitives and implicit functions.
//
// Consistency. Every grid node is classified once per slab by the source's inside() test, and
// an intercept is emitted on exactly the cell edges whose two nodes were classified
// differently, with the sign of that change. So the three line families agree on every node,
// no edge carries more than one intercept, and every virtual cell is canonical. The source
// only has to say *where* on such an edge the surface is (locate()); analytic sources answer
// with their exact line intersections, implicit ones by root refinement.
//
// Consequences: a node exactly on the surface is outside (the test is strict); a feature that
// does not change the classification of any node (thinner than a cell between two nodes of a
// line) leaves no trace, as for any MI input; the border nodes of the grid are outside, so the
// output is closed even for an unbounded source (it is then capped just inside the border).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/slab.h"
#include "mi/slab_source.h"

namespace mi {

/// One grid line: it runs along `axis` through the nodes whose other two coordinates are
/// (a, b), in increasing axis order (X-line (y, z), Y-line (x, z), Z-line (x, y)).
struct GridLine {
  const GridSpec* grid;
  Axis axis;
  int32_t a, b;

  /// World position at `t` grid units along the line (t = i is node i, bit-identical to the
  /// node position used for classification).
  Vec3d at(double t) const;
};

/// Root finders stop once the crossing is bracketed this tightly (in cells): 8 times finer
/// than an intercept's fixed-point step of 2^-31 cells, so refining further cannot change
/// the stored position by more than one step.
inline constexpr double kLocateTolerance = 1.0 / double(uint64_t(1) << 34);

/// A change of classification along a line: the surface crosses cell edge [edge, edge + 1],
/// entering the object when walking towards +axis.
struct EdgeFlip {
  uint32_t edge;
  bool entering;
};

class NodeFieldSource : public SlabSource {
 public:
  /// `grid`, `plan` and `cancel` (may be null) must outlive the source. slab() fails with
  /// kCancelled once `cancel` is requested (checked per batch of node rows and per family).
  NodeFieldSource(const GridSpec& grid, const SlabPlan& plan, const CancelToken* cancel)
      : grid_(grid), plan_(plan), cancel_(cancel) {}

  Status slab(int slab, SlabTables& out) final;

  /// Whether a world point is strictly inside. Must be a pure function of the point (it is
  /// called concurrently).
  virtual bool inside(const Vec3d& world) const = 0;
  /// World box outside of which inside() is false; may be infinite.
  virtual Aabb bounds() const = 0;

 protected:
  /// Writes positions[i], the position of flip i along the line in grid units, for the flips
  /// of one line (sorted by edge). A position outside [edge, edge + 1] is clamped to the edge.
  /// `scratch` is per-thread memory the implementation may reuse. Called concurrently.
  virtual void locate(const GridLine& line, std::span<const EdgeFlip> flips, double* positions,
                      std::vector<double>& scratch) const = 0;

  /// Position of a flip by bisection of inside() along its edge: the fallback when a
  /// root finder cannot bracket the crossing.
  double bisectFlip(const GridLine& line, const EdgeFlip& flip) const;

  const GridSpec& grid_;
  const SlabPlan& plan_;
  const CancelToken* const cancel_;
};

}  // namespace mi
