#include "mi/sources/affine.h"

#include <cmath>
#include <numbers>

namespace mi {

Affine Affine::translation(const Vec3d& t) {
  Affine a;
  a.offset = t;
  return a;
}

Affine Affine::scaling(const Vec3d& s) {
  Affine a;
  for (int i = 0; i < 3; ++i) a.linear[i][i] = s[i];
  return a;
}

Affine Affine::rotation(const Vec3d& axis, double degrees) {
  const Vec3d u = axis * (1.0 / length(axis));
  const double angle = degrees * std::numbers::pi / 180.0;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  Affine a;
  a.linear = {{{t * u.x * u.x + c, t * u.x * u.y - s * u.z, t * u.x * u.z + s * u.y},
               {t * u.x * u.y + s * u.z, t * u.y * u.y + c, t * u.y * u.z - s * u.x},
               {t * u.x * u.z - s * u.y, t * u.y * u.z + s * u.x, t * u.z * u.z + c}}};
  return a;
}

Vec3d Affine::applyVector(const Vec3d& v) const {
  Vec3d r;
  for (int i = 0; i < 3; ++i) r[i] = linear[i][0] * v.x + linear[i][1] * v.y + linear[i][2] * v.z;
  return r;
}

Vec3d Affine::applyPoint(const Vec3d& p) const { return applyVector(p) + offset; }

double Affine::determinant() const {
  const auto& m = linear;
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

Affine Affine::inverse() const {
  const auto& m = linear;
  const double inv_det = 1.0 / determinant();
  Affine r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      // Cofactor of m[j][i] (the adjugate is the transposed cofactor matrix).
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3, i1 = (i + 1) % 3, i2 = (i + 2) % 3;
      r.linear[i][j] = (m[j1][i1] * m[j2][i2] - m[j1][i2] * m[j2][i1]) * inv_det;
    }
  r.offset = r.applyVector(offset) * -1.0;
  return r;
}

Aabb Affine::applyBounds(const Aabb& local) const {
  Aabb out;
  if (local.empty()) return out;
  for (int corner = 0; corner < 8; ++corner)
    out.add(applyPoint({corner & 1 ? local.max.x : local.min.x, corner & 2 ? local.max.y : local.min.y,
                        corner & 4 ? local.max.z : local.min.z}));
  return out;
}

Affine compose(const Affine& outer, const Affine& inner) {
  Affine r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r.linear[i][j] = outer.linear[i][0] * inner.linear[0][j] + outer.linear[i][1] * inner.linear[1][j] +
                       outer.linear[i][2] * inner.linear[2][j];
  r.offset = outer.applyPoint(inner.offset);
  return r;
}

}  // namespace mi
