// Self-intersecting pairs of resampled meshes, split by where they come from (docs/defects.md,
// "Patches that fold onto themselves"): for each mesh, resampleInMemory at the given cell
// count (3 slabs), then findSelfIntersections by CGAL's index rule. A pair is patch-surface or
// patch-patch by whether its triangles are among the last holes.triangles of the output (the
// closing ones), and "inside one patch" when both lie in one patch (closing triangles joined
// by edges). Usage: hole_patch_pairs CELLS MESH...; one line per mesh.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "mi/mesh_topology.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/pipeline.h"
#include "mi/self_intersection.h"

namespace {

// Patch number of each closing triangle (triangles first.. of `mesh`), joined across edges.
std::vector<int> patchOf(const mi::IndexedMesh& mesh, size_t first) {
  const size_t h = mesh.triangles.size() - first;
  std::map<std::pair<uint32_t, uint32_t>, std::vector<size_t>> by_edge;
  for (size_t k = 0; k < h; ++k)
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = mesh.triangles[first + k][c], b = mesh.triangles[first + k][(c + 1) % 3];
      by_edge[{std::min(a, b), std::max(a, b)}].push_back(k);
    }
  std::vector<int> patch(h, -1);
  int patches = 0;
  for (size_t seed = 0; seed < h; ++seed) {
    if (patch[seed] >= 0) continue;
    std::vector<size_t> stack{seed};
    patch[seed] = patches;
    while (!stack.empty()) {
      const size_t t = stack.back();
      stack.pop_back();
      for (int c = 0; c < 3; ++c) {
        const uint32_t a = mesh.triangles[first + t][c], b = mesh.triangles[first + t][(c + 1) % 3];
        for (size_t u : by_edge[{std::min(a, b), std::max(a, b)}])
          if (patch[u] < 0) patch[u] = patches, stack.push_back(u);
      }
    }
    ++patches;
  }
  return patch;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CELLS MESH...\n", argv[0]);
    return 2;
  }
  const double cells = std::atof(argv[1]);
  for (int a = 2; a < argc; ++a) {
    mi::IndexedMesh input;
    if (const mi::Status s = mi::ooc::readMesh(argv[a], input); !s.isOk()) {
      std::fprintf(stderr, "%s: %s\n", argv[a], s.toString().c_str());
      return 1;
    }
    mi::GridOptions options;
    options.value = cells;
    mi::MemoryMeshSink sink;
    mi::ResampleStats stats;
    const mi::IndexedMeshView view(input);
    if (const mi::Status s = mi::resampleInMemory(view, options, 3, sink, stats); !s.isOk()) {
      std::fprintf(stderr, "%s: %s\n", argv[a], s.toString().c_str());
      return 1;
    }
    const size_t first = sink.mesh.triangles.size() - stats.reconstruct.holes.triangles;
    const std::vector<int> patch = patchOf(sink.mesh, first);
    const auto report = mi::findSelfIntersections(sink.mesh, mi::VertexSharing::kIndex, size_t(-1));
    uint64_t patch_surface = 0, patch_patch = 0, inside_one = 0;
    for (const auto& [i, j] : report.listed) {
      if (i >= first && j >= first) {
        ++patch_patch;
        inside_one += patch[i - first] == patch[j - first];
      } else if (i >= first || j >= first) {
        ++patch_surface;
      }
    }
    const mi::TopologyReport topology = mi::analyzeTopology(sink.mesh);
    std::printf("%s triangles %zu loops %llu strict_pairs %llu patch_surface %llu patch_patch %llu inside_one_patch %llu "
                "closed %d manifold %d\n",
                argv[a], sink.mesh.triangles.size(), (unsigned long long)stats.reconstruct.holes.loops,
                (unsigned long long)report.pairs, (unsigned long long)patch_surface, (unsigned long long)patch_patch,
                (unsigned long long)inside_one, topology.closed, topology.manifold);
  }
}
