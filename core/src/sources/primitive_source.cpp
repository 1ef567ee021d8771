#include "mi/sources/primitive_source.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

namespace mi {

namespace {

constexpr int kMaxConstraints = 6;
constexpr int kMaxDegree = 4;

// A univariate polynomial along a line, c[i] the coefficient of t^i.
struct Poly {
  std::array<double, kMaxDegree + 1> c{};

  int degree() const {
    int d = kMaxDegree;
    while (d > 0 && c[size_t(d)] == 0) --d;
    return d;
  }
  double operator()(double t) const {
    double v = 0;
    for (int i = kMaxDegree; i >= 0; --i) v = v * t + c[size_t(i)];
    return v;
  }
  friend Poly operator+(Poly a, const Poly& b) {
    for (size_t i = 0; i <= kMaxDegree; ++i) a.c[i] += b.c[i];
    return a;
  }
  friend Poly operator-(Poly a, const Poly& b) {
    for (size_t i = 0; i <= kMaxDegree; ++i) a.c[i] -= b.c[i];
    return a;
  }
  friend Poly operator*(const Poly& a, const Poly& b) {
    Poly r;
    for (size_t i = 0; i <= kMaxDegree; ++i)
      for (size_t j = 0; i + j <= kMaxDegree; ++j) r.c[i + j] += a.c[i] * b.c[j];
    return r;
  }
  friend Poly operator*(double s, Poly a) {
    for (double& v : a.c) v *= s;
    return a;
  }
  static Poly constant(double v) {
    Poly p;
    p.c[0] = v;
    return p;
  }
};

Poly operator-(const Poly& a, double v) { return a - Poly::constant(v); }

// Simple (sign-changing) roots of p in (lo, hi), sorted; at most the degree many. Roots are
// isolated between consecutive roots of the derivative, where p is monotone, and bisected
// until the bracket is below kLocateTolerance (or cannot shrink). Double roots (tangencies) never change sign and are
// dropped.
int simpleRoots(const Poly& p, double lo, double hi, double* roots) {
  const int n = p.degree();
  if (n == 0) return 0;
  if (n == 1) {
    const double r = -p.c[0] / p.c[1];
    roots[0] = r;
    return lo < r && r < hi ? 1 : 0;
  }
  Poly derivative;
  for (int i = 1; i <= n; ++i) derivative.c[size_t(i - 1)] = double(i) * p.c[size_t(i)];
  double points[kMaxDegree + 2];
  points[0] = lo;
  const int critical = simpleRoots(derivative, lo, hi, points + 1);
  points[critical + 1] = hi;
  int count = 0;
  for (int i = 0; i <= critical; ++i) {
    double a = points[i], b = points[i + 1];
    const double fa = p(a), fb = p(b);
    if (!((fa < 0 && fb > 0) || (fa > 0 && fb < 0))) continue;
    const bool rising = fa < 0;
    for (int step = 0; step < 200; ++step) {
      const double mid = 0.5 * (a + b);
      if (mid <= a || mid >= b || b - a < kLocateTolerance) break;
      ((p(mid) < 0) == rising ? a : b) = mid;
    }
    roots[count++] = 0.5 * (a + b);
  }
  return count;
}

// The boundary constraints g_k(q(t)) < 0 of a primitive along q(t) = o + t d (local frame).
int constraints(const Primitive& prim, const Vec3d& o, const Vec3d& d, Poly* g) {
  Poly q[3];
  for (int a = 0; a < 3; ++a) {
    q[a].c[0] = o[a];
    q[a].c[1] = d[a];
  }
  const Poly rho2 = q[0] * q[0] + q[1] * q[1];
  switch (prim.kind) {
    case PrimitiveKind::kSphere:
      g[0] = rho2 + q[2] * q[2] - prim.radius * prim.radius;
      return 1;
    case PrimitiveKind::kEllipsoid: {
      Poly s;
      for (int a = 0; a < 3; ++a) s = s + (1.0 / (prim.radii[a] * prim.radii[a])) * (q[a] * q[a]);
      g[0] = s - 1.0;
      return 1;
    }
    case PrimitiveKind::kBox:
      for (int a = 0; a < 3; ++a) {
        g[2 * a] = q[a] - prim.half_extents[a];
        g[2 * a + 1] = -1.0 * q[a] - prim.half_extents[a];
      }
      return 6;
    case PrimitiveKind::kCylinder:
      g[0] = rho2 - prim.radius * prim.radius;
      g[1] = q[2] - 0.5 * prim.height;
      g[2] = -1.0 * q[2] - 0.5 * prim.height;
      return 3;
    case PrimitiveKind::kCone: {
      const double slope = prim.radius / prim.height;
      const Poly below_apex = Poly::constant(prim.height) - q[2];
      g[0] = rho2 - (slope * slope) * (below_apex * below_apex);
      g[1] = q[2] - prim.height;
      g[2] = -1.0 * q[2];
      return 3;
    }
    case PrimitiveKind::kTorus: {
      const double R2 = prim.major * prim.major, r2 = prim.minor * prim.minor;
      const Poly s = rho2 + q[2] * q[2] + Poly::constant(R2 - r2);
      g[0] = s * s - (4 * R2) * rho2;
      return 1;
    }
  }
  return 0;
}

// The same solid as a distance-like field in the local frame: negative inside, zero exactly on
// the boundary, about the distance to it near the boundary (exact for sphere, box faces,
// cylinder and torus).
double localField(const Primitive& prim, const Vec3d& q) {
  const double rho = std::hypot(q.x, q.y);
  switch (prim.kind) {
    case PrimitiveKind::kSphere:
      return length(q) - prim.radius;
    case PrimitiveKind::kEllipsoid: {
      const Vec3d s{q.x / prim.radii.x, q.y / prim.radii.y, q.z / prim.radii.z};
      return (length(s) - 1) * std::min({prim.radii.x, prim.radii.y, prim.radii.z});
    }
    case PrimitiveKind::kBox:
      return std::max({std::abs(q.x) - prim.half_extents.x, std::abs(q.y) - prim.half_extents.y,
                       std::abs(q.z) - prim.half_extents.z});
    case PrimitiveKind::kCylinder:
      return std::max(rho - prim.radius, std::abs(q.z) - 0.5 * prim.height);
    case PrimitiveKind::kCone: {
      const double cos_half = prim.height / std::hypot(prim.height, prim.radius);
      const double lateral = (rho - prim.radius * (1 - q.z / prim.height)) * cos_half;
      return std::max({lateral, q.z - prim.height, -q.z});
    }
    case PrimitiveKind::kTorus:
      return std::hypot(rho - prim.major, q.z) - prim.minor;
  }
  return 0;
}

Aabb localBounds(const Primitive& prim) {
  Vec3d h;
  double z0 = 0, z1 = 0;
  switch (prim.kind) {
    case PrimitiveKind::kSphere:
      h = {prim.radius, prim.radius, prim.radius};
      break;
    case PrimitiveKind::kEllipsoid:
      h = prim.radii;
      break;
    case PrimitiveKind::kBox:
      h = prim.half_extents;
      break;
    case PrimitiveKind::kCylinder:
      h = {prim.radius, prim.radius, 0.5 * prim.height};
      break;
    case PrimitiveKind::kCone:
      h = {prim.radius, prim.radius, 0};
      z1 = prim.height;
      break;
    case PrimitiveKind::kTorus:
      h = {prim.major + prim.minor, prim.major + prim.minor, prim.minor};
      break;
  }
  Aabb b;
  b.add(Vec3d{-h.x, -h.y, -h.z + z0});
  b.add(Vec3d{h.x, h.y, h.z + z1});
  return b;
}

bool positiveLength(double v) { return v > 0 && std::isfinite(v); }

}  // namespace

Primitive Primitive::sphere(const Vec3d& center, double radius) {
  Primitive p;
  p.kind = PrimitiveKind::kSphere;
  p.radius = radius;
  p.to_world = Affine::translation(center);
  return p;
}

Primitive Primitive::box(const Vec3d& min, const Vec3d& max) {
  Primitive p;
  p.kind = PrimitiveKind::kBox;
  p.half_extents = (max - min) * 0.5;
  p.to_world = Affine::translation((min + max) * 0.5);
  return p;
}

Primitive Primitive::cylinder(double radius, double height, const Affine& to_world) {
  Primitive p;
  p.kind = PrimitiveKind::kCylinder;
  p.radius = radius;
  p.height = height;
  p.to_world = to_world;
  return p;
}

Primitive Primitive::cone(double radius, double height, const Affine& to_world) {
  Primitive p = cylinder(radius, height, to_world);
  p.kind = PrimitiveKind::kCone;
  return p;
}

Primitive Primitive::torus(double major, double minor, const Affine& to_world) {
  Primitive p;
  p.kind = PrimitiveKind::kTorus;
  p.major = major;
  p.minor = minor;
  p.to_world = to_world;
  return p;
}

Primitive Primitive::ellipsoid(const Vec3d& radii, const Affine& to_world) {
  Primitive p;
  p.kind = PrimitiveKind::kEllipsoid;
  p.radii = radii;
  p.to_world = to_world;
  return p;
}

Status Primitive::validate() const {
  auto bad = [](const std::string& what) { return invalidArgument(what + " must be a positive finite number"); };
  switch (kind) {
    case PrimitiveKind::kSphere:
      if (!positiveLength(radius)) return bad("sphere radius");
      break;
    case PrimitiveKind::kEllipsoid:
      for (int a = 0; a < 3; ++a)
        if (!positiveLength(radii[a])) return bad("ellipsoid radii");
      break;
    case PrimitiveKind::kBox:
      for (int a = 0; a < 3; ++a)
        if (!positiveLength(half_extents[a])) return bad("box size");
      break;
    case PrimitiveKind::kCylinder:
    case PrimitiveKind::kCone:
      if (!positiveLength(radius)) return bad("radius");
      if (!positiveLength(height)) return bad("height");
      break;
    case PrimitiveKind::kTorus:
      if (!positiveLength(major)) return bad("torus major radius");
      if (!positiveLength(minor)) return bad("torus minor radius");
      if (minor >= major) return invalidArgument("torus minor radius must be smaller than the major radius");
      break;
  }
  const double det = to_world.determinant();
  if (!(std::abs(det) > 0) || !std::isfinite(det)) return invalidArgument("primitive transform is singular");
  return Status::ok();
}

double Primitive::volume() const {
  constexpr double pi = std::numbers::pi;
  double local = 0;
  switch (kind) {
    case PrimitiveKind::kSphere:
      local = 4.0 / 3.0 * pi * radius * radius * radius;
      break;
    case PrimitiveKind::kEllipsoid:
      local = 4.0 / 3.0 * pi * radii.x * radii.y * radii.z;
      break;
    case PrimitiveKind::kBox:
      local = 8 * half_extents.x * half_extents.y * half_extents.z;
      break;
    case PrimitiveKind::kCylinder:
      local = pi * radius * radius * height;
      break;
    case PrimitiveKind::kCone:
      local = pi * radius * radius * height / 3;
      break;
    case PrimitiveKind::kTorus:
      local = 2 * pi * pi * major * minor * minor;
      break;
  }
  return local * std::abs(to_world.determinant());
}

Aabb Primitive::bounds() const { return to_world.applyBounds(localBounds(*this)); }

double primitiveSurfaceResidual(const Primitive& primitive, const Vec3d& world) {
  return std::abs(localField(primitive, primitive.to_world.inverse().applyPoint(world)));
}

PrimitiveSource::PrimitiveSource(const Primitive& primitive, const GridSpec& grid, const SlabPlan& plan,
                                 const CancelToken* cancel)
    : NodeFieldSource(grid, plan, cancel),
      primitive_(primitive),
      to_local_(primitive.to_world.inverse()),
      bounds_(primitive.bounds()) {}

bool PrimitiveSource::inside(const Vec3d& world) const {
  return localField(primitive_, to_local_.applyPoint(world)) < 0;
}

void PrimitiveSource::locate(const GridLine& line, std::span<const EdgeFlip> flips, double* positions,
                             std::vector<double>& crossings) const {
  const Vec3d o = to_local_.applyPoint(line.at(0));
  Vec3d step;
  step[int(line.axis)] = grid_.cell_size;
  const Vec3d d = to_local_.applyVector(step);
  Poly g[kMaxConstraints];
  const int count = constraints(primitive_, o, d, g);

  // Crossings of the solid's boundary around the flipped edges: the constraint roots where
  // membership (every constraint negative) changes, stored as (t, +1 entering / -1 leaving).
  const double lo = double(flips.front().edge) - 1, hi = double(flips.back().edge) + 2;
  double roots[kMaxConstraints * kMaxDegree + 2];
  int n = 0;
  roots[n++] = lo;
  for (int k = 0; k < count; ++k) n += simpleRoots(g[k], lo, hi, roots + n);
  roots[n++] = hi;
  std::sort(roots + 1, roots + n - 1);
  auto member = [&](double t) {
    for (int k = 0; k < count; ++k)
      if (!(g[k](t) < 0)) return false;
    return true;
  };
  crossings.clear();
  bool was_inside = member(0.5 * (roots[0] + roots[1]));
  for (int i = 1; i + 1 < n; ++i) {
    const bool now_inside = member(0.5 * (roots[i] + roots[i + 1]));
    if (now_inside == was_inside) continue;
    crossings.push_back(roots[i]);
    crossings.push_back(now_inside ? 1 : -1);
    was_inside = now_inside;
  }

  for (size_t f = 0; f < flips.size(); ++f) {
    const double e0 = flips[f].edge, e1 = e0 + 1;
    double best = -1, best_gap = 0.5;  // a crossing more than half a cell away is not this one
    for (size_t c = 0; c < crossings.size(); c += 2) {
      if ((crossings[c + 1] > 0) != flips[f].entering) continue;
      const double t = crossings[c];
      const double gap = t < e0 ? e0 - t : t > e1 ? t - e1 : 0;
      if (gap <= best_gap) {
        best = t;
        best_gap = gap;
      }
    }
    positions[f] = best_gap < 0.5 ? best : bisectFlip(line, flips[f]);
  }
}

}  // namespace mi
