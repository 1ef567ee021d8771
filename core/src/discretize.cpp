#include "mi/discretize.h"

#include <algorithm>
#include <cmath>

namespace mi {

namespace {

// Exact products of grid-space differences need up to 124 bits.
__extension__ typedef __int128 i128;

int signOf(i128 v) { return (v > 0) - (v < 0); }

// Orientation of (p, q, r) in the (u, v) plane: twice the signed area.
i128 orient(int64_t pu, int64_t pv, int64_t qu, int64_t qv, int64_t ru, int64_t rv) {
  return i128(qu - pu) * i128(rv - pv) - i128(qv - pv) * i128(ru - pu);
}

// Sign of orient(p, q, x + d) for the query x on the line through p and q, where d is the
// symbolic grid translation restricted to (u, v). `u_dominant` tells whether the u component
// of the translation is infinitely larger than the v component (true when u is the lower
// world axis). orient(p, q, x + d) - orient(p, q, x) = (q_u - p_u) d_v - (q_v - p_v) d_u.
int perturbedSign(int64_t pu, int64_t pv, int64_t qu, int64_t qv, bool u_dominant) {
  const int64_t du = qu - pu, dv = qv - pv;
  if (u_dominant) return dv != 0 ? (dv > 0 ? -1 : 1) : (du > 0 ? 1 : -1);
  return du != 0 ? (du > 0 ? 1 : -1) : (dv > 0 ? -1 : 1);
}

struct Projected {
  int64_t u, v, w;
};

// Scan conversion of one triangle against the lines parallel to axis w.
// Longer than 60 lines on purpose: it is the exact predicate discretize.h documents, one loop
// nest over the nodes of the triangle's projected box whose every step reads the setup before
// it (projected corners, area and its sign, tie sign); its parts are commented where they are.
// Cut, its parts would pass a dozen of those values per node, in the hottest loop of a run.
void scanFamily(const GridSpec& grid, const std::array<GridPoint, 3>& tri, int w, std::vector<LineHit>& out,
                std::vector<HitWeights>* weights) {
  // (u, v, w) is a cyclic permutation of (x, y, z), so the u-v orientation is the sign of the
  // normal's w component.
  const int u_axis = (w + 1) % 3, v_axis = (w + 2) % 3;
  Projected p[3];
  for (int i = 0; i < 3; ++i) p[i] = {tri[i].c[u_axis], tri[i].c[v_axis], tri[i].c[w]};

  const int shift = grid.frac_bits;
  const int64_t one = int64_t(1) << shift;
  const int64_t umin = std::min({p[0].u, p[1].u, p[2].u}), umax = std::max({p[0].u, p[1].u, p[2].u});
  const int64_t vmin = std::min({p[0].v, p[1].v, p[2].v}), vmax = std::max({p[0].v, p[1].v, p[2].v});
  // Nodes inside the closed projected bounding box (ceil / floor on non-negative values).
  const int64_t iu0 = (umin + one - 1) >> shift, iu1 = umax >> shift;
  const int64_t iv0 = (vmin + one - 1) >> shift, iv1 = vmax >> shift;
  if (iu0 > iu1 || iv0 > iv1) return;

  i128 area = orient(p[0].u, p[0].v, p[1].u, p[1].v, p[2].u, p[2].v);
  if (area == 0) return;
  const int area_sign = signOf(area);
  // The normal points along +w where area > 0: walking along +w the line leaves the object.
  const bool entering = area_sign < 0;
  const bool u_dominant = u_axis < v_axis;

  // Symbolic comparison of the intercept with a node it touches exactly: the sign of
  // t(d) - (node + d_w) = g_u d_u + g_v d_v - d_w, decided by the most dominant axis with a
  // nonzero coefficient, where g = -(n_u, n_v) / n_w is the gradient of the plane's w.
  const i128 e1u = p[1].u - p[0].u, e1v = p[1].v - p[0].v, e1w = p[1].w - p[0].w;
  const i128 e2u = p[2].u - p[0].u, e2v = p[2].v - p[0].v, e2w = p[2].w - p[0].w;
  const int n_u = signOf(e1v * e2w - e1w * e2v);
  const int n_v = signOf(e1w * e2u - e1u * e2w);
  int tie_sign = -1;  // the w term alone: the node moves up by d_w
  for (int axis = 0; axis < 3; ++axis) {
    if (axis == w) break;
    const int n = axis == u_axis ? n_u : n_v;
    if (n != 0) {
      tie_sign = -n * area_sign;
      break;
    }
  }

  // Edge (from -> to) orientations with the query at node (qu, qv).
  const int ea[3] = {1, 2, 0}, eb[3] = {2, 0, 1};  // barycentric weight i uses edge ea[i]->eb[i]
  for (int64_t iv = iv0; iv <= iv1; ++iv) {
    const int64_t qv = iv << shift;
    for (int64_t iu = iu0; iu <= iu1; ++iu) {
      const int64_t qu = iu << shift;
      i128 weight[3];
      bool inside = true;
      for (int i = 0; i < 3 && inside; ++i) {
        const Projected& a = p[ea[i]];
        const Projected& b = p[eb[i]];
        weight[i] = orient(a.u, a.v, b.u, b.v, qu, qv);
        const int s = weight[i] != 0 ? signOf(weight[i]) : perturbedSign(a.u, a.v, b.u, b.v, u_dominant);
        inside = s == area_sign;
      }
      if (!inside) continue;

      // t = sum(weight_i * w_i) / area, exact; all terms keep the sign of area.
      i128 num = weight[0] * p[0].w + weight[1] * p[1].w + weight[2] * p[2].w;
      i128 den = area;
      if (den < 0) {
        num = -num;
        den = -den;
      }
      const i128 q = num / den;  // num >= 0: grid space coordinates are non-negative
      const i128 r = num % den;
      int64_t edge = int64_t(q >> shift);
      const i128 within = q & (one - 1);
      uint32_t frac;
      if (r == 0 && within == 0) {
        // Exactly on node `edge`: the perturbation puts it just below or just above.
        if (tie_sign < 0) {
          --edge;
          frac = kInterceptFracOne;
        } else {
          frac = 0;
        }
      } else if (shift <= kInterceptFracBits) {
        // floor((within + r / den) * 2^(31 - shift)), exact (den < 2^83).
        const int up = kInterceptFracBits - shift;
        frac = uint32_t((within << up) + ((r << up) / den));
      } else {
        // Finer grid space than the intercept (coarse LOD levels, lod.h): r / den < 1 cannot
        // carry the floor of an integer divided by 2^(shift - 31).
        frac = uint32_t(within >> (shift - kInterceptFracBits));
      }
      LineHit hit;
      hit.axis = Axis(w);
      // (a, b) in increasing world-axis order.
      if (u_axis < v_axis) {
        hit.a = int32_t(iu);
        hit.b = int32_t(iv);
      } else {
        hit.a = int32_t(iv);
        hit.b = int32_t(iu);
      }
      hit.intercept = makeIntercept(uint32_t(edge), frac, entering);
      out.push_back(hit);
      // weight[i] / area is corner i's barycentric coordinate (all share area's sign).
      if (weights) {
        const double a = double(area);
        weights->push_back({double(weight[0]) / a, double(weight[1]) / a, double(weight[2]) / a});
      }
    }
  }
}

}  // namespace

void discretizeTriangle(const GridSpec& grid, const std::array<GridPoint, 3>& tri, std::vector<LineHit>& out,
                        std::vector<HitWeights>* weights) {
  for (int w = 0; w < 3; ++w) scanFamily(grid, tri, w, out, weights);
}

void discretizeTriangle(const GridSpec& grid, const Triangle& world, std::vector<LineHit>& out,
                        std::vector<HitWeights>* weights) {
  const double inv_h = 1.0 / grid.cell_size;
  // Snapping moves a coordinate by at most half a grid-space unit; the margin also covers the
  // rounding of this estimate.
  const double margin = (grid.frac_bits >= 0 && grid.frac_bits < 63 ? 1.0 / double(uint64_t(1) << grid.frac_bits)
                                                                    : std::ldexp(1.0, -grid.frac_bits)) +
                        1e-9;
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const double g0 = (world[0][a] - grid.origin[a]) * inv_h;
    const double g1 = (world[1][a] - grid.origin[a]) * inv_h;
    const double g2 = (world[2][a] - grid.origin[a]) * inv_h;
    lo[a] = std::min({g0, g1, g2}) - margin;
    hi[a] = std::max({g0, g1, g2}) + margin;
  }
  auto spansNode = [&](int a) { return std::floor(hi[a]) >= std::ceil(lo[a]); };
  const bool x = spansNode(0), y = spansNode(1), z = spansNode(2);
  // A line of family w needs a node on both other axes.
  if (!((y && z) || (x && z) || (x && y))) return;
  discretizeTriangle(grid, {grid.snap(world[0]), grid.snap(world[1]), grid.snap(world[2])}, out, weights);
}

}  // namespace mi
