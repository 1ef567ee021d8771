// Implicit surfaces f(p) = 0, inside where f < 0, converted through their line intersections
// found numerically (Rocchini et al. 2001, section 3.2).
//
// Along a line, the nodes are classified by the sign of f (see node_field_source.h); on each
// edge whose two nodes differ, f is sampled at `substeps` equal sub-steps, the first
// sub-interval whose signs change in the edge's direction brackets the crossing, and the
// Illinois variant of regula falsi refines it until the bracket is below kLocateTolerance,
// finer than the intercept's fixed-point step (for a continuous f).
//
// Limits. A part of the surface that changes no node's sign is lost: blobs, shells and tubes
// thinner than one cell along every grid line through them vanish, and two crossings of the
// same edge cancel (a fin thinner than a cell leaves at most a notch). Sub-steps only choose
// which of several crossings of an edge is kept; they do not recover features. f must be
// finite where evaluated; a NaN counts as outside.
#pragma once

#include <vector>

#include "mi/sources/affine.h"
#include "mi/sources/node_field_source.h"

namespace mi {

/// A scalar field of local coordinates; negative inside.
class ScalarField {
 public:
  virtual ~ScalarField() = default;
  /// Safe to call concurrently.
  virtual double value(const Vec3d& local) const = 0;
  /// Local box outside of which the field is positive; infinite when unknown (the default).
  virtual Aabb bounds() const;
};

struct ImplicitOptions {
  int substeps = 4;                     ///< samples per cell edge when bracketing (>= 1)
  const CancelToken* cancel = nullptr;  ///< slab() fails with kCancelled once it is requested
};

class ImplicitSource final : public NodeFieldSource {
 public:
  /// The field is evaluated at to_world^-1(p). Preconditions: to_world invertible,
  /// options.substeps >= 1. Every reference (and options.cancel) must outlive the source.
  ImplicitSource(const ScalarField& field, const Affine& to_world, const GridSpec& grid, const SlabPlan& plan,
                 ImplicitOptions options = {});

  bool inside(const Vec3d& world) const override { return field_.value(to_local_.applyPoint(world)) < 0; }
  Aabb bounds() const override { return bounds_; }

 protected:
  void locate(const GridLine& line, std::span<const EdgeFlip> flips, double* positions,
              std::vector<double>& scratch) const override;

 private:
  double valueAt(const GridLine& line, double t) const { return field_.value(to_local_.applyPoint(line.at(t))); }

  const ScalarField& field_;
  Affine to_local_;
  Aabb bounds_;
  ImplicitOptions options_;
};

}  // namespace mi
