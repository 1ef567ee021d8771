// Analytic solids with exact line intersections (Rocchini et al. 2001, section 3.2: any
// representation with a line intersection function converts to a mesh). Each primitive is
// defined in its own local frame and placed by an affine map; along a grid line its
// boundary constraints are univariate polynomials (degree <= 4), whose roots are isolated
// between the roots of their derivatives and refined by bisection to kLocateTolerance.
#pragma once

#include <vector>

#include "mi/sources/affine.h"
#include "mi/sources/node_field_source.h"

namespace mi {

enum class PrimitiveKind {
  kSphere,     ///< |q| < radius
  kEllipsoid,  ///< sum (q_i / radii_i)^2 < 1
  kBox,        ///< |q_i| < half_extents_i (centered on the origin)
  kCylinder,   ///< q_x^2 + q_y^2 < radius^2 and |q_z| < height / 2 (axis z, centered)
  kCone,       ///< base disc of `radius` at z = 0, apex at z = height (axis z)
  kTorus,      ///< (sqrt(q_x^2 + q_y^2) - major)^2 + q_z^2 < minor^2 (around the z axis)
};

/// A primitive in its local frame; the lengths are in world units before `to_world`.
struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kSphere;
  double radius = 1;               ///< sphere, cylinder, cone
  double height = 1;               ///< cylinder, cone
  double major = 1, minor = 0.25;  ///< torus
  Vec3d radii{1, 1, 1};            ///< ellipsoid
  Vec3d half_extents{1, 1, 1};     ///< box
  Affine to_world;

  static Primitive sphere(const Vec3d& center, double radius);
  static Primitive box(const Vec3d& min, const Vec3d& max);
  static Primitive cylinder(double radius, double height, const Affine& to_world = {});
  static Primitive cone(double radius, double height, const Affine& to_world = {});
  static Primitive torus(double major, double minor, const Affine& to_world = {});
  static Primitive ellipsoid(const Vec3d& radii, const Affine& to_world = {});

  /// kInvalidArgument naming the bad parameter: non-positive or non-finite lengths, a torus
  /// with minor >= major, a singular transform.
  Status validate() const;
  /// Exact volume (|det| of the transform times the local volume).
  double volume() const;
  /// World bounds.
  Aabb bounds() const;
};

/// Unsigned distance-like residual of a world point to the primitive's boundary, in world
/// units for rigid transforms: 0 on the surface. For tests and reports.
double primitiveSurfaceResidual(const Primitive& primitive, const Vec3d& world);

class PrimitiveSource final : public NodeFieldSource {
 public:
  /// Precondition: primitive.validate() is ok. `grid`, `plan` and `cancel` (may be null) must
  /// outlive the source; slab() fails with kCancelled once `cancel` is requested.
  PrimitiveSource(const Primitive& primitive, const GridSpec& grid, const SlabPlan& plan,
                  const CancelToken* cancel = nullptr);

  bool inside(const Vec3d& world) const override;
  Aabb bounds() const override { return bounds_; }

 protected:
  void locate(const GridLine& line, std::span<const EdgeFlip> flips, double* positions,
              std::vector<double>& scratch) const override;

 private:
  Primitive primitive_;
  Affine to_local_;
  Aabb bounds_;
};

}  // namespace mi
