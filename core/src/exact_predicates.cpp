#include "mi/exact_predicates.h"

#include <cmath>

namespace mi {

namespace {

// Shewchuk's epsilon: half an ulp of 1.
constexpr double kEpsilon = 0x1p-53;
constexpr double kOrient2dBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;
constexpr double kOrient3dBound = (7.0 + 56.0 * kEpsilon) * kEpsilon;

// A floating-point expansion: nonoverlapping components in increasing magnitude, zeros
// removed, whose exact sum is the value. Its sign is the sign of its largest component. The
// capacity fits the largest one built here (the orient3d determinant: 3 x 2 x 16 x 2 terms),
// so the exact path, taken for every coplanar quadruple, never allocates.
struct Expansion {
  static constexpr int kCapacity = 192;
  double c[kCapacity];
  int size = 0;
};

void twoSum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a, av = x - bv;
  y = (a - av) + (b - bv);
}

// a - b, exactly.
Expansion difference(double a, double b) {
  double x, y;
  twoSum(a, -b, x, y);
  Expansion e;
  if (y != 0) e.c[e.size++] = y;
  if (x != 0) e.c[e.size++] = x;
  return e;
}

// e + b (Shewchuk's GROW-EXPANSION with zero elimination).
void grow(Expansion& e, double b) {
  double q = b;
  int k = 0;
  for (int i = 0; i < e.size; ++i) {
    double sum, err;
    twoSum(q, e.c[i], sum, err);
    q = sum;
    if (err != 0) e.c[k++] = err;
  }
  e.size = k;
  if (q != 0) e.c[e.size++] = q;
}

void add(Expansion& e, const Expansion& f) {
  for (int i = 0; i < f.size; ++i) grow(e, f.c[i]);
}

Expansion product(const Expansion& e, const Expansion& f) {
  Expansion result;
  for (int j = 0; j < f.size; ++j)
    for (int i = 0; i < e.size; ++i) {
      const double x = e.c[i] * f.c[j], y = std::fma(e.c[i], f.c[j], -x);  // x + y == product exactly
      grow(result, y);
      grow(result, x);
    }
  return result;
}

int signOf(const Expansion& e) { return e.size == 0 ? 0 : (e.c[e.size - 1] > 0) - (e.c[e.size - 1] < 0); }
int signOf(double v) { return (v > 0) - (v < 0); }

// Exact 2x2 determinant p * s - q * r of expansions.
Expansion det2(const Expansion& p, const Expansion& q, const Expansion& r, const Expansion& s) {
  Expansion result = product(p, s), qr = product(q, r);
  for (int i = 0; i < qr.size; ++i) qr.c[i] = -qr.c[i];
  add(result, qr);
  return result;
}

}  // namespace

int orient2d(double au, double av, double bu, double bv, double cu, double cv) {
  const double left = (bu - au) * (cv - av), right = (bv - av) * (cu - au);
  const double det = left - right;
  if (std::fabs(det) > kOrient2dBound * (std::fabs(left) + std::fabs(right))) return signOf(det);
  return signOf(det2(difference(bu, au), difference(bv, av), difference(cu, au), difference(cv, av)));
}

int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  const double bx = b.x - a.x, by = b.y - a.y, bz = b.z - a.z;
  const double cx = c.x - a.x, cy = c.y - a.y, cz = c.z - a.z;
  const double dx = d.x - a.x, dy = d.y - a.y, dz = d.z - a.z;
  const double cydz = cy * dz, czdy = cz * dy, czdx = cz * dx, cxdz = cx * dz, cxdy = cx * dy, cydx = cy * dx;
  const double det = bx * (cydz - czdy) + by * (czdx - cxdz) + bz * (cxdy - cydx);
  const double permanent = (std::fabs(cydz) + std::fabs(czdy)) * std::fabs(bx) +
                           (std::fabs(czdx) + std::fabs(cxdz)) * std::fabs(by) +
                           (std::fabs(cxdy) + std::fabs(cydx)) * std::fabs(bz);
  if (std::fabs(det) > kOrient3dBound * permanent) return signOf(det);
  const Expansion ex[3] = {difference(b.x, a.x), difference(c.x, a.x), difference(d.x, a.x)};
  const Expansion ey[3] = {difference(b.y, a.y), difference(c.y, a.y), difference(d.y, a.y)};
  const Expansion ez[3] = {difference(b.z, a.z), difference(c.z, a.z), difference(d.z, a.z)};
  Expansion total = product(ex[0], det2(ey[1], ez[1], ey[2], ez[2]));
  add(total, product(ey[0], det2(ez[1], ex[1], ez[2], ex[2])));
  add(total, product(ez[0], det2(ex[1], ey[1], ex[2], ey[2])));
  return signOf(total);
}

}  // namespace mi
