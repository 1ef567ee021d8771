#include "mesh_ref_view.h"

#include <string>
#include <type_traits>

namespace mi::api {

namespace {

using Scalar = MeshRef::Scalar;

// Calls f(T{}) with the C++ type of an index scalar; false for a non-integer type.
template <class F>
bool withIndexType(Scalar s, F&& f) {
  switch (s) {
    case Scalar::kInt8:
      f(int8_t{});
      return true;
    case Scalar::kUInt8:
      f(uint8_t{});
      return true;
    case Scalar::kInt16:
      f(int16_t{});
      return true;
    case Scalar::kUInt16:
      f(uint16_t{});
      return true;
    case Scalar::kInt32:
      f(int32_t{});
      return true;
    case Scalar::kUInt32:
      f(uint32_t{});
      return true;
    case Scalar::kInt64:
      f(int64_t{});
      return true;
    case Scalar::kUInt64:
      f(uint64_t{});
      return true;
    default:
      return false;
  }
}

Vec3d vertexAt(const MeshRef& m, uint64_t v) {
  const size_t stride = m.vertex_stride ? m.vertex_stride : (m.vertex_type == Scalar::kFloat ? 12 : 24);
  const char* p = static_cast<const char*>(m.vertices) + v * stride;
  if (m.vertex_type == Scalar::kFloat) {
    const float* f = reinterpret_cast<const float*>(p);
    return {f[0], f[1], f[2]};
  }
  const double* d = reinterpret_cast<const double*>(p);
  return {d[0], d[1], d[2]};
}

}  // namespace

Status MeshRefView::validate() const {
  const MeshRef& m = mesh_;
  if (m.vertex_type != Scalar::kFloat && m.vertex_type != Scalar::kDouble)
    return invalidArgument("vertices must be float or double");
  if (m.index_count % 3 != 0)
    return invalidArgument("the index count " + std::to_string(m.index_count) + " is not a multiple of 3");
  if ((m.vertex_count > 0 && !m.vertices) || (m.index_count > 0 && !m.indices))
    return invalidArgument("null vertex or index array");
  Status status;
  const bool integral = withIndexType(m.index_type, [&](auto zero) {
    using T = decltype(zero);
    const T* idx = static_cast<const T*>(m.indices);
    for (size_t i = 0; i < m.index_count; ++i) {
      const bool negative = std::is_signed_v<T> && idx[i] < 0;
      if (negative || uint64_t(idx[i]) >= m.vertex_count) {
        status =
            invalidArgument("triangle " + std::to_string(i / 3) + " has vertex index " +
                            std::to_string(int64_t(idx[i])) + ", outside [0, " + std::to_string(m.vertex_count) + ")");
        return;
      }
    }
  });
  if (!integral) return invalidArgument("indices must be integers");
  return status;
}

void MeshRefView::triangles(size_t first, size_t count, Triangle* out) const {
  withIndexType(mesh_.index_type, [&](auto zero) {
    using T = decltype(zero);
    const T* idx = static_cast<const T*>(mesh_.indices) + 3 * first;
    for (size_t t = 0; t < count; ++t)
      for (int c = 0; c < 3; ++c) out[t][size_t(c)] = vertexAt(mesh_, uint64_t(idx[3 * t + size_t(c)]));
  });
  advanceStage(progress_, count);
}

Status toIndexedMesh(const MeshRef& mesh, IndexedMesh& out) {
  const MeshRefView view(mesh);
  MI_RETURN_IF_ERROR(view.validate());
  if (mesh.vertex_count > UINT32_MAX) return {StatusCode::kUnsupported, "more than 2^32 vertices"};
  out = IndexedMesh();
  out.positions.resize(mesh.vertex_count);
  for (size_t v = 0; v < mesh.vertex_count; ++v) out.positions[v] = vertexAt(mesh, v);
  out.triangles.resize(view.triangleCount());
  withIndexType(mesh.index_type, [&](auto zero) {
    using T = decltype(zero);
    const T* idx = static_cast<const T*>(mesh.indices);
    for (size_t t = 0; t < out.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) out.triangles[t][size_t(c)] = uint32_t(idx[3 * t + size_t(c)]);
  });
  return Status::ok();
}

}  // namespace mi::api
