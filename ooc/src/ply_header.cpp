#include "ply_header.h"

#include <algorithm>

#include "reader_detail.h"

namespace mi::ooc::detail {

namespace {

bool plyTypeFromName(std::string_view name, PlyType& type) {
  struct Entry {
    std::string_view name;
    PlyType type;
  };
  static constexpr Entry kTypes[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const Entry& e : kTypes) {
    if (e.name == name) {
      type = e.type;
      return true;
    }
  }
  return false;
}

}  // namespace

size_t plyTypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 1;
}

namespace {

// The rest of a "format <format> <version>" line.
Status parseFormatLine(std::string_view name, uint64_t line, TextCursor& cursor, PlyHeader& header) {
  std::string_view tok;
  if (!cursor.lineToken(tok)) return lineError(name, line, "format line without a format");
  header.format = std::string(tok);
  if (tok != "ascii" && tok != "binary_little_endian" && tok != "binary_big_endian")
    return lineError(name, line, "unknown PLY format '" + header.format + "'");
  return Status::ok();
}

// The rest of an "element <name> <count>" line.
Status parseElementLine(std::string_view name, uint64_t line, TextCursor& cursor, PlyHeader& header) {
  PlyElement element;
  std::string_view tok, count_tok;
  int64_t count = 0;
  if (!cursor.lineToken(tok) || !cursor.lineToken(count_tok) || !parseInt64(count_tok, count) || count < 0)
    return lineError(name, line, "malformed element line (expected: element <name> <count>)");
  element.name = std::string(tok);
  element.count = static_cast<uint64_t>(count);
  element.line = line;
  header.elements.push_back(std::move(element));
  return Status::ok();
}

// The rest of a "property <type> <name>" or "property list <count type> <type> <name>" line,
// added to the last element.
Status parsePropertyLine(std::string_view name, uint64_t line, TextCursor& cursor, PlyHeader& header) {
  if (header.elements.empty()) return lineError(name, line, "property before any element");
  PlyProperty prop;
  std::string_view type_tok, tok;
  if (!cursor.lineToken(type_tok)) return lineError(name, line, "property without a type");
  if (type_tok == "list") {
    std::string_view count_tok;
    prop.is_list = true;
    if (!cursor.lineToken(count_tok) || !cursor.lineToken(type_tok))
      return lineError(name, line, "malformed list property (expected: property list <count type> <type> <name>)");
    if (!plyTypeFromName(count_tok, prop.count_type) || isFloatType(prop.count_type))
      return lineError(name, line, "list count type '" + std::string(count_tok) + "' is not an integer type");
  }
  if (!plyTypeFromName(type_tok, prop.type))
    return lineError(name, line, "unknown property type '" + std::string(type_tok) + "'");
  if (!cursor.lineToken(tok)) return lineError(name, line, "property without a name");
  prop.name = std::string(tok);
  header.elements.back().props.push_back(std::move(prop));
  return Status::ok();
}

}  // namespace

Status parseHeader(std::string_view name, std::string_view bytes, PlyHeader& header) {
  // Checked first so a header cut mid-line is reported as such, not as a bad keyword.
  if (bytes.find("end_header") == std::string_view::npos) {
    return lineError(name, 1 + std::count(bytes.begin(), bytes.end(), '\n'), "PLY header has no end_header");
  }
  TextCursor cursor(bytes, /*hash_comments=*/false);
  std::string_view tok;
  cursor.lineToken(tok);  // "ply", checked by the caller
  cursor.skipLine();
  for (;;) {
    if (cursor.remaining() == 0) return lineError(name, cursor.line(), "PLY header has no end_header line");
    const uint64_t line = cursor.line();
    if (!cursor.lineToken(tok)) {
      cursor.skipLine();
      continue;
    }
    if (tok == "end_header") {
      cursor.skipLine();
      header.body_offset = cursor.offset();
      header.body_line = cursor.line();
      break;
    }
    if (tok == "comment" || tok == "obj_info") {
      cursor.skipLine();
      continue;
    }
    if (tok == "format") MI_RETURN_IF_ERROR(parseFormatLine(name, line, cursor, header));
    else if (tok == "element") MI_RETURN_IF_ERROR(parseElementLine(name, line, cursor, header));
    else if (tok == "property") MI_RETURN_IF_ERROR(parsePropertyLine(name, line, cursor, header));
    else return lineError(name, line, "unknown PLY header keyword " + quoted(tok));
    cursor.skipLine();
  }
  if (header.format.empty()) return lineError(name, 2, "PLY header has no format line");
  return Status::ok();
}

Status assignRoles(std::string_view name, PlyHeader& header, uint64_t& vertex_count, AttributeLayout& attributes) {
  bool have_vertex = false;
  for (PlyElement& element : header.elements) {
    if (element.name == "vertex" && !have_vertex) {
      have_vertex = true;
      Role want[3] = {Role::kX, Role::kY, Role::kZ};
      const char* axis_names[3] = {"x", "y", "z"};
      for (int axis = 0; axis < 3; ++axis) {
        bool found = false;
        for (PlyProperty& prop : element.props) {
          if (!prop.is_list && prop.role == Role::kSkip && prop.name == axis_names[axis]) {
            prop.role = want[axis];
            found = true;
            break;
          }
        }
        if (!found) {
          return lineError(name, element.line,
                           std::string("vertex element has no '") + axis_names[axis] + "' property");
        }
      }
      for (PlyProperty& prop : element.props) {
        if (prop.is_list || prop.role != Role::kSkip) continue;
        prop.role = Role::kAttribute;
        attributes.add(prop.name, attributeType(prop.type));
      }
      if (element.count > kMaxVertices) {
        return lineError(name, element.line,
                         std::to_string(element.count) + " vertices exceed the limit of 2^32-1 (uint32 indices)");
      }
      vertex_count = element.count;
    } else if (element.name == "face") {
      bool found = false;
      for (PlyProperty& prop : element.props) {
        if (prop.is_list && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
          if (isFloatType(prop.type)) {
            return lineError(name, element.line, "face vertex indices have a floating-point type");
          }
          prop.role = Role::kIndices;
          found = true;
          break;
        }
      }
      if (!found) return lineError(name, element.line, "face element has no vertex_indices list");
    }
  }
  if (!have_vertex) return lineError(name, 2, "PLY header declares no vertex element");
  return Status::ok();
}

}  // namespace mi::ooc::detail
