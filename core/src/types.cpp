#include "mi/types.h"

namespace mi {

Aabb IndexedMesh::bounds() const {
  Aabb box;
  for (const TriangleIndices& f : triangles)
    for (uint32_t v : f) box.add(positions[v]);
  return box;
}

}  // namespace mi
