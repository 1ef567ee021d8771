// Affine maps of world space: how a primitive, an implicit surface or a mesh of a CSG scene is
// placed. Sources hold the map from their local frame to the world and evaluate in the local
// frame through its inverse.
#pragma once

#include <array>

#include "mi/types.h"

namespace mi {

/// p -> linear * p + offset, with `linear` stored by rows.
struct Affine {
  std::array<std::array<double, 3>, 3> linear{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  Vec3d offset;

  static Affine translation(const Vec3d& t);
  /// Per-axis scale; every factor must be non-zero for the map to be invertible.
  static Affine scaling(const Vec3d& s);
  /// Rotation by `degrees` about `axis` (any non-zero vector), right-handed.
  static Affine rotation(const Vec3d& axis, double degrees);

  Vec3d applyPoint(const Vec3d& p) const;
  Vec3d applyVector(const Vec3d& v) const;
  double determinant() const;
  /// The inverse map. Precondition: determinant() != 0 (callers validate user transforms).
  Affine inverse() const;
  /// World bounds of the image of `local` (its eight corners mapped).
  Aabb applyBounds(const Aabb& local) const;
};

/// `outer` after `inner`: p -> outer(inner(p)).
Affine compose(const Affine& outer, const Affine& inner);

}  // namespace mi
