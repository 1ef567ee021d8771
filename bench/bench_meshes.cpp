#include "bench_meshes.h"

#include <map>
#include <mutex>

#include "mi/mesh_view.h"
#include "mi/pipeline.h"
#include "support/test_meshes.h"

namespace mi::bench {

const IndexedMesh& sphere(int subdivisions) {
  static std::mutex mutex;
  static std::map<int, IndexedMesh> cache;
  std::lock_guard lock(mutex);
  auto it = cache.find(subdivisions);
  if (it == cache.end()) it = cache.emplace(subdivisions, test::icosphere({0, 0, 0}, 1.0, subdivisions)).first;
  return it->second;
}

GridSpec gridAround(const IndexedMesh& mesh, double cells) {
  const IndexedMeshView view(mesh);
  Aabb bounds;
  GridSpec grid;
  GridOptions options;
  options.value = cells;
  // Both calls only fail on an empty mesh or a non-positive size, which the benches never pass.
  (void)scanBounds(view, bounds);
  (void)makeGrid(bounds, options, grid);
  return grid;
}

}  // namespace mi::bench
