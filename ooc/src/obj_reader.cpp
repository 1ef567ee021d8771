// Wavefront OBJ reader: only `v` and `f` matter; other statements are recognised and skipped.
// Vertex colours, the common extension "v x y z r g b", are kept as float red, green, blue
// (in the file's own scale) when every vertex has them.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "mi/ooc/mesh_reader.h"
#include "reader_detail.h"

namespace mi::ooc::detail {
namespace {

// Recognised so that anything else (including binary garbage) is reported, not skipped.
constexpr std::string_view kSkippedStatements[] = {
    "vt",     "vn",         "vp",        "g",     "o",     "s",     "usemtl",   "mtllib",   "l",    "p",
    "cstype", "deg",        "bmat",      "step",  "curv",  "curv2", "surf",     "parm",     "trim", "hole",
    "scrv",   "sp",         "end",       "con",   "mg",    "bevel", "c_interp", "d_interp", "lod",  "maplib",
    "usemap", "shadow_obj", "trace_obj", "ctech", "stech", "call",  "csh"};

bool isSkippedStatement(std::string_view token) {
  return std::find(std::begin(kSkippedStatements), std::end(kSkippedStatements), token) != std::end(kSkippedStatements);
}

}  // namespace

bool isObjKeyword(std::string_view token) { return token == "v" || token == "f" || isSkippedStatement(token); }

Status parseObj(std::string_view name, std::string_view bytes, IndexedMesh& out, ReadReport& report) {
  report.format = MeshFormat::kObj;
  TextCursor cursor(bytes, /*hash_comments=*/true);
  std::vector<uint32_t> polygon;
  // Positive indices may refer forward; the largest one is checked once all `v` are known.
  int64_t max_index = -1;
  uint64_t max_index_line = 0;
  VertexAttributes colours;  // emptied for good at the first vertex without a colour
  std::string_view tok;
  while (cursor.remaining() > 0) {
    if (!cursor.lineToken(tok)) {
      cursor.skipLine();
      continue;
    }
    const uint64_t line = cursor.line();
    if (tok == "v") {
      Vec3d p;
      for (int axis = 0; axis < 3; ++axis) {
        if (!cursor.lineToken(tok) || !parseDouble(tok, p[axis])) {
          return lineError(name, line, "vertex needs 3 numeric coordinates");
        }
      }
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        return lineError(name, line, "non-finite vertex coordinate");
      }
      if (out.positions.size() == kMaxVertices) {
        return lineError(name, line, "more than 2^32-1 vertices (uint32 indices)");
      }
      // Three more numbers are a colour; one is the homogeneous weight, which MI ignores.
      float rgb[3];
      int numbers = 0;
      for (double value = 0; numbers < 4 && cursor.lineToken(tok) && parseDouble(tok, value); ++numbers)
        if (numbers < 3) rgb[numbers] = float(value);
      if (out.positions.empty() && numbers == 3)
        for (const char* channel : {"red", "green", "blue"}) colours.layout.add(channel, AttributeType::kFloat32);
      if (!colours.empty() && numbers != 3) {
        report.warnings.push_back(std::string(name) + ": line " + std::to_string(line) +
                                  ": vertex without a colour; the vertex colours are ignored");
        colours = VertexAttributes();
      }
      if (!colours.empty()) {
        const auto* bytes = reinterpret_cast<const uint8_t*>(rgb);
        colours.values.insert(colours.values.end(), bytes, bytes + sizeof rgb);
      }
      out.positions.push_back(p);
    } else if (tok == "f") {
      polygon.clear();
      const int64_t defined = static_cast<int64_t>(out.positions.size());
      while (cursor.lineToken(tok)) {
        int64_t k = 0;
        if (!parseInt64(tok.substr(0, tok.find('/')), k)) {
          return lineError(name, line, "malformed face vertex " + quoted(tok));
        }
        int64_t index = 0;
        if (k > 0) {
          index = k - 1;
          if (index >= static_cast<int64_t>(kMaxVertices)) {
            return lineError(name, line, "face index " + std::to_string(k) + " out of range");
          }
          if (index > max_index) {
            max_index = index;
            max_index_line = line;
          }
        } else if (k < 0) {
          if (-k > defined) {
            return lineError(name, line,
                             "relative face index " + std::to_string(k) + " out of range (" + std::to_string(defined) +
                                 " vertices so far)");
          }
          index = defined + k;
        } else {
          return lineError(name, line, "face index 0 (OBJ indices start at 1)");
        }
        polygon.push_back(static_cast<uint32_t>(index));
      }
      if (polygon.size() < 3) {
        return lineError(name, line, "face with " + std::to_string(polygon.size()) + " vertices (at least 3 needed)");
      }
      addPolygon(polygon, out, report);
    } else if (!isSkippedStatement(tok)) {
      return lineError(name, line, "unknown OBJ statement " + quoted(tok));
    }
    cursor.skipLine();
  }
  if (max_index >= static_cast<int64_t>(out.positions.size())) {
    return lineError(name, max_index_line,
                     "face index " + std::to_string(max_index + 1) + " out of range (" +
                         std::to_string(out.positions.size()) + " vertices)");
  }
  out.attributes = std::move(colours);
  return Status::ok();
}

}  // namespace mi::ooc::detail
