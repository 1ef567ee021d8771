// Resamples a mesh held in the caller's arrays: a sphere with a hole, as a raw scan would come,
// with float vertices and 64-bit indices. The output is closed: V - E + F = 2.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "mi/mimesh.h"

int main() {
  // A latitude-longitude sphere of radius 1 without its polar caps' last ring: a hole at the top.
  const int rings = 40, segments = 80;
  std::vector<float> xyz;
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double theta = M_PI * r / rings, phi = 2 * M_PI * s / segments;
      xyz.insert(xyz.end(), {float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)),
                             float(std::cos(theta))});
    }
  std::vector<int64_t> indices;
  for (int r = 1; r + 1 < rings; ++r)  // the band between ring 1 (near the top) and the last ring
    for (int s = 0; s < segments; ++s) {
      const int64_t a = (r - 1) * segments + s, b = (r - 1) * segments + (s + 1) % segments;
      const int64_t c = a + segments, d = b + segments;
      indices.insert(indices.end(), {a, c, d, a, d, b});
    }

  mi::ResampleOptions options;
  options.resolution = 64;  // cells along the longest axis
  mi::Mesh out;
  mi::ResampleReport report;
  const mi::Status status =
      mi::resample(mi::meshRef(xyz.data(), xyz.size() / 3, indices.data(), indices.size()), options, out, &report);
  if (!status) {
    std::fprintf(stderr, "resample failed: %s\n", status.toString().c_str());
    return 1;
  }
  // Closed and 2-manifold: every edge is shared by two triangles, so E = 3F / 2.
  const long long v = (long long)out.vertexCount(), f = (long long)out.triangleCount(), e = 3 * f / 2;
  std::printf("mimesh %s: %zu triangles with a hole -> %lld vertices, %lld triangles, V - E + F = %lld\n",
              mi::libraryVersion(), indices.size() / 3, v, f, v - e + f);
  return v - e + f == 2 ? 0 : 1;
}
