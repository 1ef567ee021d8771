#include "mi/self_intersection.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "mi/parallel.h"

namespace mi {

namespace {

// Vertices used by a triangle that share their position with another used vertex.
uint64_t coincidentVertices(const IndexedMesh& mesh) {
  std::vector<uint32_t> used;
  used.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles) used.insert(used.end(), t.begin(), t.end());
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  auto less = [&](uint32_t a, uint32_t b) {
    const Vec3d &p = mesh.positions[a], &q = mesh.positions[b];
    return p.x != q.x ? p.x < q.x : p.y != q.y ? p.y < q.y : p.z < q.z;
  };
  std::sort(used.begin(), used.end(), less);
  uint64_t count = 0;
  for (size_t i = 0, j; i < used.size(); i = j) {
    for (j = i + 1; j < used.size() && mesh.positions[used[j]] == mesh.positions[used[i]];) ++j;
    if (j - i > 1) count += j - i;
  }
  return count;
}

}  // namespace

uint64_t findSelfIntersectionsWorkingBytes(uint64_t vertices, uint64_t triangles) {
  // Per triangle: its box and size (48 + 8 B), a copy of the sizes for the median, its level,
  // and its grid entries (16 B each, up to 8, typically 1-2) with the cells' starts. Measured
  // peaks beyond the mesh: 130-158 B a triangle on meshgen blobs (1M, 4M faces) and a 2M-face
  // statue. The strict rule's coincident-vertex check sorts 4 B per corner and 24 B positions.
  return 160 * triangles + 32 * vertices;
}

SelfIntersectionReport findSelfIntersections(const IndexedMesh& mesh, VertexSharing sharing, size_t max_listed) {
  SelfIntersectionReport report;
  if (sharing == VertexSharing::kIndex) report.coincident_vertices = coincidentVertices(mesh);
  const size_t n = mesh.triangles.size();
  if (n < 2) return report;
  std::vector<Aabb> boxes(n);
  std::vector<double> sizes(n);
  Aabb all;
  for (size_t t = 0; t < n; ++t) {
    for (const Vec3d& p : mesh.triangle(t)) boxes[t].add(p);
    all.add(boxes[t]);
    const Vec3d e = boxes[t].extent();
    sizes[t] = std::max({e.x, e.y, e.z});
  }

  // A hierarchy of sparse grids: level L has cells of size h * 4^L, and a triangle is put in
  // the finest level whose cells are at least as large as its box, so it overlaps at most 2 x 2
  // x 2 cells there. h is twice the median triangle size: most triangles sit on level 0 with a
  // few neighbours per cell, and the rare large ones (hole caps) do not blow up the cell count.
  const Vec3d extent = all.extent();
  const double longest = std::max({extent.x, extent.y, extent.z, 1e-300});
  std::vector<double> sorted_sizes = sizes;
  std::nth_element(sorted_sizes.begin(), sorted_sizes.begin() + std::ptrdiff_t(n / 2), sorted_sizes.end());
  constexpr int kLevels = 12, kAxisBits = 20;
  const double h = std::max(2 * sorted_sizes[n / 2], longest * std::ldexp(1.0, -(kAxisBits - 2)));
  double inverse_size[kLevels];
  for (int l = 0; l < kLevels; ++l) inverse_size[l] = 1 / (h * std::ldexp(1.0, 2 * l));
  auto cellOf = [&](double v, int axis, int l) {
    return uint64_t(std::clamp((v - all.min[axis]) * inverse_size[l], 0.0, double((1 << kAxisBits) - 1)));
  };
  std::vector<uint8_t> level(n);
  for (size_t t = 0; t < n; ++t) {
    int l = 0;
    while (l + 1 < kLevels && sizes[t] * inverse_size[l] > 1) ++l;
    level[t] = uint8_t(l);
  }
  auto cellKey = [&](uint64_t x, uint64_t y, uint64_t z, int l) {
    return uint64_t(l) << (3 * kAxisBits) | z << (2 * kAxisBits) | y << kAxisBits | x;
  };
  // Calls f(key) for each cell of level l overlapping box b.
  auto forCells = [&](const Aabb& b, int l, auto&& f) {
    for (uint64_t z = cellOf(b.min.z, 2, l); z <= cellOf(b.max.z, 2, l); ++z)
      for (uint64_t y = cellOf(b.min.y, 1, l); y <= cellOf(b.max.y, 1, l); ++y)
        for (uint64_t x = cellOf(b.min.x, 0, l); x <= cellOf(b.max.x, 0, l); ++x) f(cellKey(x, y, z, l));
  };
  // The cell of level l holding the lowest corner of the overlap of two boxes: each pair is
  // tested in that cell only.
  auto ownerCell = [&](const Aabb& a, const Aabb& b, int l) {
    return cellKey(cellOf(std::max(a.min.x, b.min.x), 0, l), cellOf(std::max(a.min.y, b.min.y), 1, l),
                   cellOf(std::max(a.min.z, b.min.z), 2, l), l);
  };

  struct Entry {
    uint64_t cell;
    uint32_t triangle;
    bool operator<(const Entry& o) const { return cell != o.cell ? cell < o.cell : triangle < o.triangle; }
  };
  std::vector<Entry> entries;
  uint32_t levels_used = 0;
  for (size_t t = 0; t < n; ++t) {
    forCells(boxes[t], level[t], [&](uint64_t key) { entries.push_back({key, uint32_t(t)}); });
    levels_used |= 1u << level[t];
  }
  std::sort(entries.begin(), entries.end());
  std::vector<size_t> starts;  // first entry of each occupied cell
  for (size_t e = 0; e < entries.size(); ++e)
    if (e == 0 || entries[e].cell != entries[e - 1].cell) starts.push_back(e);
  starts.push_back(entries.size());
  auto members = [&](uint64_t key) {
    const auto it = std::lower_bound(entries.begin(), entries.end(), Entry{key, 0});
    auto end = it;
    while (end != entries.end() && end->cell == key) ++end;
    return std::pair(it, end);
  };

  // shared[c]: the corner of triangle j that is corner c of triangle i by the rule `sharing`, or -1.
  auto sharedCorners = [&](uint32_t i, uint32_t j) {
    std::array<int, 3> shared{-1, -1, -1};
    bool any = false;
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 3; ++d) {
        const uint32_t a = mesh.triangles[i][c], b = mesh.triangles[j][d];
        if (a == b || (sharing == VertexSharing::kIndexOrPosition && mesh.positions[a] == mesh.positions[b])) {
          shared[c] = d;
          any = true;
          break;
        }
      }
    return std::pair(any, shared);
  };
  auto overlap = [](const Aabb& a, const Aabb& b) {
    for (int k = 0; k < 3; ++k)
      if (a.max[k] < b.min[k] || b.max[k] < a.min[k]) return false;
    return true;
  };
  auto test = [&](uint32_t i, uint32_t j, auto& out) {
    if (i > j) std::swap(i, j);
    const auto [adjacent, shared] = sharedCorners(i, j);
    if (adjacent ? adjacentTrianglesIntersect(mesh.triangle(i), mesh.triangle(j), shared)
                 : trianglesIntersect(mesh.triangle(i), mesh.triangle(j)))
      out.emplace_back(i, j);
  };

  PerThread<std::vector<std::pair<uint32_t, uint32_t>>> found;
  // Pairs within one level, cell by cell.
  forEachRange(0, starts.size() - 1, 64, [&](size_t lo, size_t hi) {
    auto& out = found.local();
    for (size_t c = lo; c < hi; ++c)
      for (size_t p = starts[c]; p < starts[c + 1]; ++p)
        for (size_t q = p + 1; q < starts[c + 1]; ++q) {
          const uint32_t i = entries[p].triangle, j = entries[q].triangle;
          if (!overlap(boxes[i], boxes[j]) || ownerCell(boxes[i], boxes[j], level[i]) != entries[p].cell) continue;
          test(i, j, out);
        }
  });
  // Pairs across levels: each triangle against the coarser levels' cells its box overlaps.
  forEachRange(0, n, 1024, [&](size_t lo, size_t hi) {
    auto& out = found.local();
    for (size_t t = lo; t < hi; ++t)
      for (int l = level[t] + 1; l < kLevels; ++l) {
        if (!(levels_used >> l & 1)) continue;
        forCells(boxes[t], l, [&](uint64_t key) {
          const auto [begin, end] = members(key);
          for (auto e = begin; e != end; ++e) {
            const uint32_t u = e->triangle;
            if (!overlap(boxes[t], boxes[u]) || ownerCell(boxes[t], boxes[u], l) != key) continue;
            test(uint32_t(t), u, out);
          }
        });
      }
  });
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (const auto& part : found) pairs.insert(pairs.end(), part.begin(), part.end());
  std::sort(pairs.begin(), pairs.end());
  report.pairs = pairs.size();
  std::vector<uint32_t> involved;
  for (const auto& [i, j] : pairs) {
    involved.push_back(i);
    involved.push_back(j);
  }
  std::sort(involved.begin(), involved.end());
  report.triangles = uint64_t(std::unique(involved.begin(), involved.end()) - involved.begin());
  pairs.resize(std::min(pairs.size(), max_listed));
  report.listed = std::move(pairs);
  return report;
}

}  // namespace mi
