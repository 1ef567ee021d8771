#include "csg_scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bool_op_names.h"
#include "mi/ooc/mesh_reader.h"
#include "solid_run.h"

namespace mi::cli {

namespace {

using nlohmann::json;

// Operator nodes nest at most this deep: every pass over the tree (parsing, bounds, building
// the sources, the sources' slabs) recurses once per level, and a hostile scene of thousands
// of levels would overflow the stack; real scenes stay within a few dozen.
constexpr int kMaxSceneDepth = 256;

// Parsing context: the scene file for messages and its folder for mesh paths.
// Normals transform by the inverse transpose of the linear part: component i of the new normal
// is the dot product of column i of the inverse with the old one.
void transformNormals(const Affine& to_world, VertexAttributes& attributes) {
  const AttributeLayout& layout = attributes.layout;
  if (layout.normal(0) < 0 || attributes.values.empty()) return;
  const Affine inverse = to_world.inverse();
  Vec3d columns[3];
  for (int i = 0; i < 3; ++i) columns[i] = inverse.applyVector(Vec3d{double(i == 0), double(i == 1), double(i == 2)});
  const size_t stride = layout.stride();
  for (size_t v = 0; v < attributes.values.size() / stride; ++v) {
    uint8_t* values = attributes.values.data() + v * stride;
    Vec3d n;
    for (int a = 0; a < 3; ++a) n[a] = attributeValue(layout.properties()[size_t(layout.normal(a))], values);
    Vec3d m{dot(columns[0], n), dot(columns[1], n), dot(columns[2], n)};
    const double len = length(m);
    if (len > 0) m = m * (1.0 / len);
    for (int a = 0; a < 3; ++a) storeAttributeValue(layout.properties()[size_t(layout.normal(a))], m[a], values);
  }
}

struct Reader {
  std::string file;
  std::filesystem::path folder;
  AttributeSelection attributes;
  uint64_t max_mesh_bytes;               ///< what the scene's meshes may take in all
  std::vector<std::string>* mesh_files;  ///< every mesh file read, in order
  mutable uint64_t mesh_bytes = 0;       ///< what the meshes read so far take (a tally of the const walk)

  Status fail(const std::string& where, const std::string& what) const {
    return parseError(file + ": " + (where.empty() ? "/" : where) + ": " + what);
  }

  Status number(const json& j, const std::string& where, double& out) const {
    if (!j.is_number()) return fail(where, "expected a number");
    out = j.get<double>();
    if (!std::isfinite(out)) return fail(where, "expected a finite number");
    return Status::ok();
  }
  Status vec3(const json& j, const std::string& where, Vec3d& out) const {
    if (!j.is_array() || j.size() != 3) return fail(where, "expected an array of 3 numbers");
    for (int a = 0; a < 3; ++a) MI_RETURN_IF_ERROR(number(j[size_t(a)], where + "/" + std::to_string(a), out[a]));
    return Status::ok();
  }
  // A number s means (s, s, s).
  Status vec3OrScalar(const json& j, const std::string& where, Vec3d& out) const {
    if (j.is_number()) {
      double s = 0;
      MI_RETURN_IF_ERROR(number(j, where, s));
      out = {s, s, s};
      return Status::ok();
    }
    return vec3(j, where, out);
  }
  Status field(const json& node, const char* key, const std::string& where, double& out) const {
    if (!node.contains(key)) return fail(where, std::string("missing \"") + key + "\"");
    return number(node[key], where + "/" + key, out);
  }

  // "transform": [step, ...], each step one of {"translate": v}, {"scale": s | v},
  // {"rotate": {"axis": v, "degrees": d}}; steps apply in list order.
  Status transform(const json& node, const std::string& where, Affine& out) const {
    out = Affine();
    if (!node.contains("transform")) return Status::ok();
    const json& steps = node["transform"];
    const std::string at = where + "/transform";
    if (!steps.is_array()) return fail(at, "expected an array of steps");
    for (size_t i = 0; i < steps.size(); ++i) {
      const json& step = steps[i];
      const std::string w = at + "/" + std::to_string(i);
      if (!step.is_object() || step.size() != 1)
        return fail(w, "expected one of {\"translate\"}, {\"rotate\"}, {\"scale\"}");
      Affine m;
      if (step.contains("translate")) {
        Vec3d t;
        MI_RETURN_IF_ERROR(vec3(step["translate"], w + "/translate", t));
        m = Affine::translation(t);
      } else if (step.contains("scale")) {
        Vec3d s;
        MI_RETURN_IF_ERROR(vec3OrScalar(step["scale"], w + "/scale", s));
        if (s.x == 0 || s.y == 0 || s.z == 0) return fail(w + "/scale", "scale factors must be non-zero");
        m = Affine::scaling(s);
      } else if (step.contains("rotate")) {
        const json& r = step["rotate"];
        if (!r.is_object()) return fail(w + "/rotate", "expected {\"axis\": [x, y, z], \"degrees\": d}");
        Vec3d axis;
        double degrees = 0;
        if (!r.contains("axis")) return fail(w + "/rotate", "missing \"axis\"");
        MI_RETURN_IF_ERROR(vec3(r["axis"], w + "/rotate/axis", axis));
        if (length(axis) == 0) return fail(w + "/rotate/axis", "the axis must be non-zero");
        MI_RETURN_IF_ERROR(field(r, "degrees", w + "/rotate", degrees));
        m = Affine::rotation(axis, degrees);
      } else {
        return fail(w, "unknown step \"" + step.begin().key() + "\" (translate, rotate, scale)");
      }
      out = compose(m, out);
    }
    return Status::ok();
  }

  Status primitive(const json& node, const std::string& where, const Affine& to_world, Primitive& out) const {
    if (!node["primitive"].is_string()) return fail(where + "/primitive", "expected a primitive name");
    const std::string kind = node["primitive"].get<std::string>();
    double a = 0, b = 0;
    if (kind == "sphere") {
      MI_RETURN_IF_ERROR(field(node, "radius", where, a));
      out = Primitive::sphere({0, 0, 0}, a);
    } else if (kind == "box") {
      Vec3d size;
      if (!node.contains("size")) return fail(where, "missing \"size\"");
      MI_RETURN_IF_ERROR(vec3OrScalar(node["size"], where + "/size", size));
      out = Primitive::box(size * -0.5, size * 0.5);
    } else if (kind == "cylinder" || kind == "cone") {
      MI_RETURN_IF_ERROR(field(node, "radius", where, a));
      MI_RETURN_IF_ERROR(field(node, "height", where, b));
      out = kind == "cylinder" ? Primitive::cylinder(a, b) : Primitive::cone(a, b);
    } else if (kind == "torus") {
      MI_RETURN_IF_ERROR(field(node, "major", where, a));
      MI_RETURN_IF_ERROR(field(node, "minor", where, b));
      out = Primitive::torus(a, b);
    } else if (kind == "ellipsoid") {
      Vec3d radii;
      if (!node.contains("radii")) return fail(where, "missing \"radii\"");
      MI_RETURN_IF_ERROR(vec3(node["radii"], where + "/radii", radii));
      out = Primitive::ellipsoid(radii);
    } else {
      return fail(where + "/primitive",
                  "unknown primitive \"" + kind + "\" (sphere, box, cylinder, cone, torus, ellipsoid)");
    }
    out.to_world = compose(to_world, out.to_world);
    const Status valid = out.validate();
    if (!valid.isOk()) return fail(where, valid.message());
    return Status::ok();
  }

  Status node(const json& j, const std::string& where, const Affine& parent, int depth, CsgNode& out) const {
    if (depth > kMaxSceneDepth)
      return fail(where, "the scene nests deeper than " + std::to_string(kMaxSceneDepth) + " levels");
    if (!j.is_object()) return fail(where, "expected an object");
    out.where = where;
    Affine local;
    MI_RETURN_IF_ERROR(transform(j, where, local));
    out.to_world = compose(parent, local);
    if (std::abs(out.to_world.determinant()) == 0) return fail(where, "the transform is singular");
    const int kinds =
        int(j.contains("primitive")) + int(j.contains("implicit")) + int(j.contains("mesh")) + int(j.contains("op"));
    if (kinds != 1) return fail(where, "a node has exactly one of \"primitive\", \"implicit\", \"mesh\", \"op\"");

    if (j.contains("primitive")) {
      out.kind = CsgNode::Kind::kPrimitive;
      return primitive(j, where, out.to_world, out.primitive);
    }
    if (j.contains("implicit")) {
      if (!j["implicit"].is_string()) return fail(where + "/implicit", "expected an expression string");
      const Status parsed = Expression::parse(j["implicit"].get<std::string>(), out.expression);
      if (!parsed.isOk()) return fail(where + "/implicit", parsed.message());
      out.kind = CsgNode::Kind::kImplicit;
      if (!j.contains("bounds")) return Status::ok();
      // "bounds": [[min], [max]] in the node's frame clips the surface by that box, exactly.
      const json& b = j["bounds"];
      Vec3d lo, hi;
      if (!b.is_array() || b.size() != 2) return fail(where + "/bounds", "expected [[x, y, z], [x, y, z]]");
      MI_RETURN_IF_ERROR(vec3(b[0], where + "/bounds/0", lo));
      MI_RETURN_IF_ERROR(vec3(b[1], where + "/bounds/1", hi));
      if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z)) return fail(where + "/bounds", "min must be below max");
      CsgNode surface = std::move(out);
      CsgNode clip;
      clip.where = where + "/bounds";
      clip.primitive = Primitive::box(lo, hi);
      clip.primitive.to_world = compose(surface.to_world, clip.primitive.to_world);
      out = CsgNode();
      out.where = where;
      out.kind = CsgNode::Kind::kOperator;
      out.op = BoolOp::kIntersection;
      out.children.push_back(std::move(surface));
      out.children.push_back(std::move(clip));
      return Status::ok();
    }
    if (j.contains("mesh")) {
      if (!j["mesh"].is_string()) return fail(where + "/mesh", "expected a file name");
      const std::filesystem::path p = folder / j["mesh"].get<std::string>();
      mesh_files->push_back(p.string());
      const Status read =
          ooc::readMesh(p.string(), out.mesh, nullptr, max_mesh_bytes - std::min(max_mesh_bytes, mesh_bytes));
      mesh_bytes += ooc::heldMeshBytes(out.mesh);
      if (!read.isOk()) return Status(read.code(), file + ": " + where + "/mesh: " + read.message());
      if (out.mesh.triangles.empty()) return fail(where + "/mesh", p.string() + " has no triangles");
      MI_RETURN_IF_ERROR(selectAttributes(attributes, p.string(), out.mesh.attributes));
      for (Vec3d& v : out.mesh.positions) v = out.to_world.applyPoint(v);
      transformNormals(out.to_world, out.mesh.attributes);
      // A mirroring transform turns the surface inside out: restore outward orientation.
      if (out.to_world.determinant() < 0)
        for (TriangleIndices& t : out.mesh.triangles) std::swap(t[1], t[2]);
      out.kind = CsgNode::Kind::kMesh;
      return Status::ok();
    }
    const std::string op = j["op"].is_string() ? j["op"].get<std::string>() : "";
    const auto named = boolOpNames().find(op);
    if (named == boolOpNames().end())
      return fail(where + "/op", "expected \"union\", \"intersection\", \"difference\" or \"xor\"");
    out.op = named->second;
    out.kind = CsgNode::Kind::kOperator;
    if (!j.contains("children") || !j["children"].is_array() || j["children"].empty())
      return fail(where, "an operator needs a non-empty \"children\" array");
    const json& children = j["children"];
    out.children.resize(children.size());
    for (size_t i = 0; i < children.size(); ++i)
      MI_RETURN_IF_ERROR(
          node(children[i], where + "/children/" + std::to_string(i), out.to_world, depth + 1, out.children[i]));
    return Status::ok();
  }

  Status grid(const json& j, std::optional<GridOptions>& out) const {
    if (!j.contains("grid")) return Status::ok();
    const json& g = j["grid"];
    if (!g.is_object() || g.size() != 1)
      return fail("/grid", "expected one of {\"cells\"}, {\"cell_size\"}, {\"resolution\"}");
    GridOptions o;
    const std::string key = g.begin().key();
    if (key == "cells") o.sizing = GridOptions::Sizing::kCells;
    else if (key == "cell_size") o.sizing = GridOptions::Sizing::kCellSize;
    else if (key == "resolution") o.sizing = GridOptions::Sizing::kResolution;
    else return fail("/grid", "unknown key \"" + key + "\" (cells, cell_size, resolution)");
    MI_RETURN_IF_ERROR(number(g[key], "/grid/" + key, o.value));
    if (!(o.value > 0)) return fail("/grid/" + key, "must be positive");
    out = o;
    return Status::ok();
  }
};

// nlohmann's message without its "[json.exception.<kind>.<id>] " prefix.
std::string jsonReason(const nlohmann::json::exception& e) {
  const std::string what = e.what();
  const size_t close = what.find("] ");
  return close == std::string::npos ? what : what.substr(close + 2);
}

void collectLeaves(const CsgNode& n, std::vector<std::unique_ptr<IndexedMeshView>>& views, ooc::SceneLeaves& out) {
  ++out.sources;
  if (n.kind == CsgNode::Kind::kMesh) {
    views.push_back(std::make_unique<IndexedMeshView>(n.mesh));
    out.meshes.push_back(views.back().get());
  } else if (n.kind != CsgNode::Kind::kOperator) {
    out.analytic.push_back(csgBounds(n));
  }
  for (const CsgNode& c : n.children) collectLeaves(c, views, out);
}

void countMeshBytes(const CsgNode& n, uint64_t& total) {
  if (n.kind == CsgNode::Kind::kMesh) total += ooc::heldMeshBytes(n.mesh);
  for (const CsgNode& c : n.children) countMeshBytes(c, total);
}

}  // namespace

Status CsgScene::load(const std::string& path, const AttributeSelection& attributes, uint64_t max_mesh_bytes,
                      CsgScene& out) {
  // Opened as every input is, so that a FIFO or a directory is refused instead of blocking.
  MI_RETURN_IF_ERROR(ooc::checkRegularInput(path));
  std::ifstream in(path, std::ios::binary);
  if (!in) return ioError(path + ": cannot open the scene file");
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::parse_error& e) {
    return parseError(path + ": byte " + std::to_string(e.byte) + ": malformed JSON");
  } catch (const json::exception& e) {
    // A number out of range ("radius": 1e999) throws out_of_range while parsing.
    return parseError(path + ": malformed JSON: " + jsonReason(e));
  }
  CsgScene scene;
  scene.path_ = path;
  Reader reader{path, std::filesystem::path(path).parent_path(), attributes, max_mesh_bytes, &scene.mesh_files_};
  if (!j.is_object() || !j.contains("root")) return reader.fail("", "expected an object with a \"root\" node");
  MI_RETURN_IF_ERROR(reader.grid(j, scene.grid_options_));
  MI_RETURN_IF_ERROR(reader.node(j["root"], "/root", Affine(), 1, scene.root_));
  out = std::move(scene);
  return Status::ok();
}

Status CsgScene::bounds(Aabb& out) const {
  out = csgBounds(root_);
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(out.min[a]) || !std::isfinite(out.max[a]))
      return invalidArgument(path_ +
                             ": the scene is unbounded: intersect implicit surfaces with a bounded node or give "
                             "them \"bounds\"");
  if (out.empty()) return invalidArgument(path_ + ": the scene is empty (an intersection of disjoint boxes)");
  return Status::ok();
}

size_t CsgScene::meshTriangles() const { return csgMeshTriangles(root_); }

void CsgScene::planningLeaves(std::vector<std::unique_ptr<IndexedMeshView>>& views, ooc::SceneLeaves& out) const {
  out = ooc::SceneLeaves();
  out.sources = 0;
  collectLeaves(root_, views, out);
}

uint64_t CsgScene::meshBytes() const {
  uint64_t total = 0;
  countMeshBytes(root_, total);
  return total;
}

Status CsgScene::build(const GridSpec& grid, const SlabPlan& plan, const CancelToken* cancel, SlabSource*& root) {
  sources_ = std::make_unique<CsgSources>();
  return sources_->build(root_, grid, plan, cancel, path_, root);
}

}  // namespace mi::cli
