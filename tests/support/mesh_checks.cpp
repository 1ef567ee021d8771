#include "support/mesh_checks.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include "mi/intercept.h"
#include "mi/self_intersection.h"
#include "mi/surface_distance.h"

namespace mi {
void PrintTo(const TopologyReport& report, std::ostream* os) { *os << test::describeTopology(report); }
}  // namespace mi

namespace mi::test {
namespace {

std::string describeVec(Vec3d p) {
  std::ostringstream out;
  out.precision(17);
  out << "(" << p.x << ", " << p.y << ", " << p.z << ")";
  return out.str();
}

bool sameBits(Vec3d a, Vec3d b) {
  for (int axis = 0; axis < 3; ++axis)
    if (std::bit_cast<uint64_t>(a[axis]) != std::bit_cast<uint64_t>(b[axis])) return false;
  return true;
}

// Max is exact and associative, so the parallel reduction is deterministic.
template <typename DistanceOf>
double parallelMax(size_t count, DistanceOf distance_of) {
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, count), 0.0,
      [&](const tbb::blocked_range<size_t>& range, double running) {
        for (size_t i = range.begin(); i < range.end(); ++i) running = std::max(running, distance_of(i));
        return running;
      },
      [](double a, double b) { return std::max(a, b); });
}

double maxVertexDistance(const IndexedMesh& from, const SurfaceDistance& to) {
  std::vector<uint8_t> referenced(from.positions.size(), 0);
  for (const TriangleIndices& f : from.triangles)
    for (uint32_t v : f) referenced[v] = 1;
  return parallelMax(from.positions.size(),
                     [&](size_t v) { return referenced[v] ? to.distance(from.positions[v]) : 0.0; });
}

}  // namespace

std::string describeTopology(const TopologyReport& r) {
  std::ostringstream out;
  out << "V=" << r.vertices << " E=" << r.edges << " F=" << r.triangles << " degenerate=" << r.degenerate_triangles
      << " boundary_edges=" << r.boundary_edges << " boundary_loops=" << r.boundary_loops
      << " nonmanifold_edges=" << r.nonmanifold_edges << " nonmanifold_vertices=" << r.nonmanifold_vertices
      << " misoriented_edges=" << r.misoriented_edges << " components=" << r.components << " euler=" << r.euler
      << " genus=" << r.genus << " closed=" << r.closed << " manifold=" << r.manifold << " oriented=" << r.oriented;
  return out.str();
}

::testing::AssertionResult isWatertightManifoldOriented(const IndexedMesh& mesh) {
  const TopologyReport report = analyzeTopology(mesh);
  const double volume = enclosedVolume(mesh);
  if (report.closed && report.manifold && report.oriented && report.degenerate_triangles == 0 && volume > 0)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "mesh is not a closed, manifold, outward-oriented surface: "
                                       << describeTopology(report) << " volume=" << volume;
}

void expectWatertightManifoldOriented(const IndexedMesh& mesh) { EXPECT_TRUE(isWatertightManifoldOriented(mesh)); }

::testing::AssertionResult isFreeOfSelfIntersections(const IndexedMesh& mesh) {
  const SelfIntersectionReport loose = findSelfIntersections(mesh, VertexSharing::kIndexOrPosition);
  const SelfIntersectionReport strict = findSelfIntersections(mesh, VertexSharing::kIndex);
  if (loose.pairs == 0 && strict.pairs == 0 && strict.coincident_vertices == 0) return ::testing::AssertionSuccess();
  auto failure = ::testing::AssertionFailure();
  failure << "self-intersecting: " << loose.pairs << " pair(s) by index or position, " << strict.pairs
          << " by index only, " << strict.coincident_vertices << " vertices at a shared position";
  if (!strict.listed.empty())
    failure << "; first pair by index: triangles " << strict.listed[0].first << " and " << strict.listed[0].second;
  return failure;
}

::testing::AssertionResult areIdenticalMeshes(const IndexedMesh& actual, const IndexedMesh& expected) {
  if (actual.positions.size() != expected.positions.size() || actual.triangles.size() != expected.triangles.size())
    return ::testing::AssertionFailure() << "sizes differ: " << actual.positions.size() << " vertices and "
                                         << actual.triangles.size() << " triangles, expected "
                                         << expected.positions.size() << " and " << expected.triangles.size();
  for (size_t v = 0; v < actual.positions.size(); ++v)
    if (!sameBits(actual.positions[v], expected.positions[v]))
      return ::testing::AssertionFailure() << "vertex " << v << " is " << describeVec(actual.positions[v])
                                           << ", expected " << describeVec(expected.positions[v]);
  for (size_t t = 0; t < actual.triangles.size(); ++t) {
    const TriangleIndices& a = actual.triangles[t];
    const TriangleIndices& e = expected.triangles[t];
    if (a != e)
      return ::testing::AssertionFailure() << "triangle " << t << " is {" << a[0] << ", " << a[1] << ", " << a[2]
                                           << "}, expected {" << e[0] << ", " << e[1] << ", " << e[2] << "}";
  }
  if (!(actual.attributes.layout == expected.attributes.layout))
    return ::testing::AssertionFailure() << "vertex attribute layouts differ";
  const size_t stride = actual.attributes.layout.stride();
  for (size_t v = 0; stride && v < actual.positions.size(); ++v)
    if (std::memcmp(actual.attributes.vertex(v), expected.attributes.vertex(v), stride) != 0)
      return ::testing::AssertionFailure() << "vertex " << v << " has other attribute bytes";
  return ::testing::AssertionSuccess();
}

void expectIdenticalMeshes(const IndexedMesh& actual, const IndexedMesh& expected) {
  EXPECT_TRUE(areIdenticalMeshes(actual, expected));
}

double nodeClearanceBound(double cell_size, const IndexedMesh& mesh) {
  double magnitude = 0;
  for (const Vec3d& p : mesh.positions)
    for (int axis = 0; axis < 3; ++axis) magnitude = std::max(magnitude, std::abs(p[axis]));
  const float m = float(magnitude);
  const double float_step = double(std::nextafter(m, INFINITY)) - double(m);
  // The node's float may be half a step off the node, and the vertex one step further.
  return std::max(cell_size * std::ldexp(double(kNodeClearance), -kInterceptFracBits), 1.5 * float_step);
}

double maxDistanceToSurface(const IndexedMesh& from, const IndexedMesh& to) {
  return maxVertexDistance(from, SurfaceDistance(to));
}

double oneSidedHausdorff(const IndexedMesh& from, const IndexedMesh& to, int samples_per_triangle) {
  const SurfaceDistance surface(to);
  // The R2 sequence (Roberts 2018) folded into the unit triangle spreads any number of samples
  // evenly without a random generator.
  const double plastic = 1.32471795724474602596;
  std::vector<std::array<double, 2>> barycentric;
  for (int k = 1; k <= samples_per_triangle; ++k) {
    double u = std::fmod(0.5 + k / plastic, 1.0), v = std::fmod(0.5 + k / (plastic * plastic), 1.0);
    if (u + v > 1) {
      u = 1 - u;
      v = 1 - v;
    }
    barycentric.push_back({u, v});
  }
  const double interior = parallelMax(from.triangles.size(), [&](size_t t) {
    const Triangle tri = from.triangle(t);
    double worst = 0;
    for (const auto& [u, v] : barycentric)
      worst = std::max(worst, surface.distance(tri[0] + (tri[1] - tri[0]) * u + (tri[2] - tri[0]) * v));
    return worst;
  });
  return std::max(interior, maxVertexDistance(from, surface));
}

std::vector<double> componentVolumes(const IndexedMesh& mesh) {
  const MeshComponents components = findComponents(mesh);
  std::vector<double> volume(components.count, 0);
  for (const TriangleIndices& t : mesh.triangles) {
    if (components.of[t[0]] == MeshComponents::kNone) continue;  // degenerate
    const Vec3d a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
    volume[components.of[t[0]]] += dot(a, cross(b, c)) / 6;
  }
  std::vector<double> out;
  for (double v : volume)
    if (v != 0) out.push_back(v);
  return out;
}

}  // namespace mi::test
