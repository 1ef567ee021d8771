#include "mi/sources/implicit_source.h"

#include <cmath>
#include <limits>

namespace mi {

namespace {

Aabb unbounded() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Aabb b;
  b.min = {-inf, -inf, -inf};
  b.max = {inf, inf, inf};
  return b;
}

bool isFinite(const Aabb& b) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(b.min[a]) || !std::isfinite(b.max[a])) return false;
  return true;
}

}  // namespace

Aabb ScalarField::bounds() const { return unbounded(); }

ImplicitSource::ImplicitSource(const ScalarField& field, const Affine& to_world, const GridSpec& grid,
                               const SlabPlan& plan, ImplicitOptions options)
    : NodeFieldSource(grid, plan, options.cancel), field_(field), to_local_(to_world.inverse()), options_(options) {
  const Aabb local = field.bounds();
  bounds_ = isFinite(local) ? to_world.applyBounds(local) : unbounded();
}

void ImplicitSource::locate(const GridLine& line, std::span<const EdgeFlip> flips, double* positions,
                            std::vector<double>&) const {
  const int steps = options_.substeps;
  for (size_t f = 0; f < flips.size(); ++f) {
    const EdgeFlip& flip = flips[f];
    // Bracket: the node classification fixes the signs at the edge's ends; a NaN counts as
    // outside, like in inside().
    auto isInside = [](double v) { return v < 0; };
    double a = flip.edge, fa = valueAt(line, a);
    double b = a + 1, fb = 0;
    bool bracketed = false;
    for (int s = 1; s <= steps && !bracketed; ++s) {
      b = s == steps ? double(flip.edge) + 1 : double(flip.edge) + double(s) / steps;
      fb = valueAt(line, b);
      if (s == steps || isInside(fb) == flip.entering) bracketed = true;
      else {
        a = b;
        fa = fb;
      }
    }
    if (isInside(fa) == isInside(fb) || !std::isfinite(fa) || !std::isfinite(fb)) {
      // The field disagrees with the node classification at a shared point (it is not a pure
      // function of the position, or is NaN there): fall back to the membership test.
      positions[f] = bisectFlip(line, flip);
      continue;
    }
    // Illinois: regula falsi that halves the stale end's value when one end is kept twice.
    int kept_side = 0;
    for (int i = 0; i < 200; ++i) {
      double t = (a * fb - b * fa) / (fb - fa);
      if (!(t > a && t < b)) t = 0.5 * (a + b);
      if (t <= a || t >= b || b - a < kLocateTolerance) break;
      const double ft = valueAt(line, t);
      if (ft == 0) {
        a = b = t;
        break;
      }
      if (isInside(ft) == isInside(fa)) {
        a = t;
        fa = ft;
        if (kept_side == 1) fb *= 0.5;
        kept_side = 1;
      } else {
        b = t;
        fb = ft;
        if (kept_side == -1) fa *= 0.5;
        kept_side = -1;
      }
    }
    positions[f] = 0.5 * (a + b);
  }
}

}  // namespace mi
