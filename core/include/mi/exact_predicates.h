// Exact orientation predicates on double coordinates (Shewchuk 1997, "Adaptive Precision
// Floating-Point Arithmetic and Fast Robust Geometric Predicates"): a floating-point evaluation
// with a proven error bound decides almost every call; the rest are evaluated exactly with
// floating-point expansions. Exact means: the sign of the determinant of the given doubles, as
// if computed with real numbers (barring overflow and underflow).
#pragma once

#include "mi/types.h"

namespace mi {

/// Sign of ((b - a) x (c - a)) . (d - a): +1 when d lies on the side of plane (a, b, c) its
/// counter-clockwise normal points to, -1 on the other side, 0 when the four are coplanar.
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d);

/// Sign of (b - a) x (c - a) in the plane: +1 for a counter-clockwise turn, 0 when collinear.
int orient2d(double au, double av, double bu, double bv, double cu, double cv);

}  // namespace mi
