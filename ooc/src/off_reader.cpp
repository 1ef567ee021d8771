// OFF reader (Geomview object file format): [ST][C][N][4][n]OFF headers, ascii only.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "mi/ooc/mesh_reader.h"
#include "reader_detail.h"

namespace mi::ooc::detail {
namespace {

bool consumePrefix(std::string_view& s, std::string_view prefix) {
  if (s.substr(0, prefix.size()) != prefix) return false;
  s.remove_prefix(prefix.size());
  return true;
}

/// Shortest text of one vertex ("0 0 0\n") and of any face line ("0\n"): bounds lying
/// counts without pre-empting the message about a short face.
constexpr uint64_t kMinVertexBytes = 6;
constexpr uint64_t kMinFaceBytes = 2;
constexpr uint64_t kMinTriangleBytes = 8;  ///< "3 0 1 2\n", for sizing the reservation

}  // namespace

bool isOffKeyword(std::string_view token) {
  for (std::string_view prefix : {"ST", "C", "N", "4", "n"}) consumePrefix(token, prefix);
  return token == "OFF";
}

Status parseOff(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report) {
  report.format = MeshFormat::kOff;
  TextCursor cursor(bytes, /*hash_comments=*/true);
  auto fail = [&](const std::string& what) { return lineError(name, cursor.line(), what); };
  std::string_view tok;
  if (!cursor.nextToken(tok) || !isOffKeyword(tok)) return fail("missing OFF header");
  report.variant = std::string(tok);
  std::string_view flags = tok.substr(0, tok.size() - 3);
  const bool homogeneous = flags.find('4') != std::string_view::npos;
  const bool any_dimension = !flags.empty() && flags.back() == 'n';

  auto readCount = [&](const char* what, int64_t& value) -> Status {
    if (!cursor.nextToken(tok) || !parseInt64(tok, value) || value < 0) {
      return fail(std::string("malformed OFF header: expected the ") + what);
    }
    return Status::ok();
  };
  if (any_dimension) {
    int64_t dimension = 0;
    MI_RETURN_IF_ERROR(readCount("vertex dimension", dimension));
    if (dimension != 3) {
      return {StatusCode::kUnsupported, std::string(name) + ": line " + std::to_string(cursor.line()) +
                                            ": OFF vertex dimension " + std::to_string(dimension) + " (only 3)"};
    }
  }
  const uint64_t header_line = cursor.line();
  std::string_view next;
  const bool counts_on_header_line = cursor.lineToken(next);
  if (counts_on_header_line && next == "BINARY") {
    return {StatusCode::kUnsupported,
            std::string(name) + ": line " + std::to_string(header_line) + ": binary OFF is not supported"};
  }
  int64_t vertex_count = 0;
  int64_t face_count = 0;
  if (counts_on_header_line) {
    if (!parseInt64(next, vertex_count) || vertex_count < 0) {
      return lineError(name, header_line, "malformed OFF header: expected the vertex count");
    }
  } else {
    MI_RETURN_IF_ERROR(readCount("vertex count", vertex_count));
  }
  MI_RETURN_IF_ERROR(readCount("face count", face_count));
  const uint64_t count_line = cursor.line();
  cursor.lineToken(tok);  // the edge count, optional and unused
  cursor.skipLine();

  const uint64_t nv = static_cast<uint64_t>(vertex_count);
  const uint64_t nf = static_cast<uint64_t>(face_count);
  if (nv > kMaxVertices) {
    return lineError(name, count_line, std::to_string(nv) + " vertices exceed the limit of 2^32-1 (uint32 indices)");
  }
  const uint64_t available = cursor.remaining() + 1;  // the last line needs no newline
  if (nv > available / kMinVertexBytes || nf > (available - nv * kMinVertexBytes) / kMinFaceBytes) {
    return lineError(name, count_line,
                     "header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                         " faces but only " + std::to_string(cursor.remaining()) + " bytes follow");
  }

  report.declared_vertices = nv;
  report.declared_triangles = nf;
  report.declared_mesh_bytes = nv * sizeof(Vec3d) + nf * sizeof(TriangleIndices);
  out.positions.reserve(nv);
  for (uint64_t v = 0; v < nv; ++v) {
    Vec3d p;
    double w = 1;
    for (int axis = 0; axis < (homogeneous ? 4 : 3); ++axis) {
      double& value = axis < 3 ? p[axis] : w;
      if (!cursor.nextToken(tok)) {
        return fail("file ends after " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
      }
      if (!parseDouble(tok, value)) return fail("malformed vertex coordinate " + quoted(tok));
    }
    if (homogeneous) p = p * (1.0 / w);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return fail("non-finite vertex coordinate");
    }
    out.positions.push_back(p);
    cursor.skipLine();  // normals, colours, texture coordinates
  }

  out.triangles.reserve(std::min<uint64_t>(nf, cursor.remaining() / kMinTriangleBytes + 1));
  std::vector<uint32_t> polygon;
  for (uint64_t f = 0; f < nf; ++f) {
    int64_t n = 0;
    if (!cursor.nextToken(tok)) {
      return fail("file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    }
    if (!parseInt64(tok, n)) return fail("malformed face vertex count " + quoted(tok));
    if (n < 3) return fail("face with " + std::to_string(n) + " vertices (at least 3 needed)");
    polygon.clear();
    for (int64_t k = 0; k < n; ++k) {
      int64_t index = 0;
      if (!cursor.lineToken(tok)) {
        return fail("face lists " + std::to_string(k) + " of its " + std::to_string(n) + " vertex indices");
      }
      if (!parseInt64(tok, index)) return fail("malformed face index " + quoted(tok));
      if (index < 0 || static_cast<uint64_t>(index) >= nv) {
        return fail("face index " + std::to_string(index) + " out of range (" + std::to_string(nv) + " vertices)");
      }
      polygon.push_back(static_cast<uint32_t>(index));
    }
    addPolygon(polygon, out, report);
    cursor.skipLine();  // per-face colour
  }
  return Status::ok();
}

}  // namespace mi::ooc::detail
