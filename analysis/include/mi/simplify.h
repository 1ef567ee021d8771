// The in-core second stage after Marching Intersections (Rocchini et al. 2001, section 4: MI's
// output fed to a quadric simplifier): meshoptimizer's edge-collapse simplifier with quadric
// error metrics (Garland and Heckbert 1997), guarded so that the result keeps the topology MI
// guarantees.
#pragma once

#include <cstdint>

#include "mi/cancel.h"
#include "mi/status.h"
#include "mi/types.h"

namespace mi {

struct SimplifyReport {
  uint64_t input_triangles = 0;
  uint64_t output_triangles = 0;
  uint64_t target_triangles = 0;  ///< the target of the attempt that was kept
  int attempts = 0;               ///< simplifier runs, the kept one included
  bool kept_input = false;        ///< no attempt passed the check: the output is the input
  bool met_target = false;        ///< the output is within 5% of the face target (or there is none)
  uint64_t locked_vertices = 0;   ///< input vertices kept in place around earlier attempts' defects
  double relative_error = 0;      ///< meshoptimizer's error estimate, in bounding-box diagonals
};

/// What a simplification aims at: a face count, a largest error, or both (it stops at the
/// first reached).
struct SimplifyGoal {
  uint64_t triangles = 0;  ///< about this many triangles; 0: none, the error alone decides
  double max_error = 0;    ///< the largest error, in bounding-box diagonals of the input; 0: none
};

/// Reduces `in` towards `goal`. The rule that keeps the result sound: an attempt is accepted
/// only when analyzeTopology finds it no worse than the input (no new boundary, non-manifold
/// or misoriented edge, no non-manifold vertex, no degenerate triangle) with the same Euler
/// characteristic and component count, so a closed, manifold, oriented input of genus g stays
/// closed, manifold, oriented and of genus g. A rejected attempt is run again with the
/// vertices at its defects locked in place (with their rings: up to 6 rounds, each locking
/// more), which keeps the target; a defect with no place to lock (a change of genus alone)
/// makes the next attempts aim higher instead: attempt k = 0, 1, ..., 7 of those aims at
/// min(F, T + ceil(T * k^2 / 64)) for target T and input count F; when every attempt fails
/// the input is returned unchanged (kept_input). An input with boundary edges is simplified
/// with its border locked (meshopt_SimplifyLockBorder), so holes keep their outline.
/// The simplifier may stop above the target when no collapse preserves the topology:
/// met_target says whether the output is within 5% of it.
/// Vertices of `out` are those of `in` still used, in their input order, at their input
/// positions (collapses only pick among existing vertices), with their attributes unchanged.
/// Deterministic.
/// Fails with kInvalidArgument when the goal has neither a count nor an error, and
/// kUnsupported beyond 2^31 - 1 vertices or 2^32 - 1 indices. Preconditions: every index is
/// < in.positions.size(). kCancelled once `cancel` (may be null) is requested, checked before
/// each attempt.
Status simplifyMesh(const IndexedMesh& in, const SimplifyGoal& goal, IndexedMesh& out, SimplifyReport& report,
                    const CancelToken* cancel = nullptr);

/// simplifyMesh with a face target alone; kInvalidArgument when target_triangles is 0.
Status simplifyMesh(const IndexedMesh& in, uint64_t target_triangles, IndexedMesh& out, SimplifyReport& report,
                    const CancelToken* cancel = nullptr);

}  // namespace mi
