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
  double relative_error = 0;      ///< meshoptimizer's error estimate, relative to the mesh extent
};

/// Reduces `in` to about `target_triangles` triangles. The rule that keeps the result sound:
/// an attempt is accepted only when analyzeTopology finds it no worse than the input (no new
/// boundary, non-manifold or misoriented edge, no non-manifold vertex, no degenerate triangle)
/// with the same Euler characteristic and component count, so a closed, manifold, oriented
/// input of genus g stays closed, manifold, oriented and of genus g. A rejected attempt is
/// retried with a less aggressive target: attempt k = 0, 1, ..., 7 aims at
/// min(F, T + ceil(T * k^2 / 64)) for target T and input count F, i.e. +1.6%, +6%, +14% ...
/// +77% (small steps first, since a rejected result usually comes from one unlucky collapse);
/// when all 8 fail the input is returned unchanged. An input with boundary edges is simplified
/// with its border locked (meshopt_SimplifyLockBorder), so holes keep their outline.
/// The simplifier may stop above the target when no collapse preserves the topology.
/// Vertices of `out` are those of `in` still used, in their input order, at their input
/// positions (collapses only pick among existing vertices). Deterministic.
/// Fails with kInvalidArgument when target_triangles is 0, and kUnsupported beyond 2^32 - 1
/// indices. Preconditions: every index is < in.positions.size().
/// kCancelled once `cancel` (may be null) is requested, checked before each attempt.
Status simplifyMesh(const IndexedMesh& in, uint64_t target_triangles, IndexedMesh& out, SimplifyReport& report,
                    const CancelToken* cancel = nullptr);

}  // namespace mi
