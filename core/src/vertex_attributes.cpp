#include "mi/vertex_attributes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace mi {

namespace {

template <class T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <class T>
void storeRounded(double value, uint8_t* p) {
  // Rounded half away from zero, then clamped: interpolated values stay within the corners'
  // range, so clamping only guards against the sum's last-bit excursions.
  const double r =
      std::clamp(std::round(value), double(std::numeric_limits<T>::lowest()), double(std::numeric_limits<T>::max()));
  const T v = T(r);
  std::memcpy(p, &v, sizeof v);
}

}  // namespace

uint32_t attributeTypeSize(AttributeType type) {
  switch (type) {
    case AttributeType::kInt8:
    case AttributeType::kUint8:
      return 1;
    case AttributeType::kInt16:
    case AttributeType::kUint16:
      return 2;
    case AttributeType::kInt32:
    case AttributeType::kUint32:
    case AttributeType::kFloat32:
      return 4;
    case AttributeType::kFloat64:
      return 8;
  }
  return 1;
}

const char* attributeTypeName(AttributeType type) {
  switch (type) {
    case AttributeType::kInt8:
      return "char";
    case AttributeType::kUint8:
      return "uchar";
    case AttributeType::kInt16:
      return "short";
    case AttributeType::kUint16:
      return "ushort";
    case AttributeType::kInt32:
      return "int";
    case AttributeType::kUint32:
      return "uint";
    case AttributeType::kFloat32:
      return "float";
    case AttributeType::kFloat64:
      return "double";
  }
  return "?";
}

bool isFloatAttribute(AttributeType type) { return type == AttributeType::kFloat32 || type == AttributeType::kFloat64; }

void AttributeLayout::add(std::string name, AttributeType type) {
  properties_.push_back({std::move(name), type, stride_});
  stride_ += attributeTypeSize(type);
  // Renormalized only when all three are floats; else they are plain scalars.
  static constexpr const char* kNormalNames[3] = {"nx", "ny", "nz"};
  bool complete = true;
  for (int axis = 0; axis < 3; ++axis) {
    normal_[axis] = find(kNormalNames[axis]);
    complete = complete && normal_[axis] >= 0 && isFloatAttribute(properties_[size_t(normal_[axis])].type);
  }
  if (!complete) std::fill(std::begin(normal_), std::end(normal_), -1);
}

int AttributeLayout::find(std::string_view name) const {
  for (size_t i = 0; i < properties_.size(); ++i)
    if (properties_[i].name == name) return int(i);
  return -1;
}

bool operator==(const AttributeLayout& a, const AttributeLayout& b) {
  if (a.properties_.size() != b.properties_.size()) return false;
  for (size_t i = 0; i < a.properties_.size(); ++i)
    if (a.properties_[i].name != b.properties_[i].name || a.properties_[i].type != b.properties_[i].type) return false;
  return true;
}

double attributeValue(const AttributeProperty& property, const uint8_t* vertex) {
  const uint8_t* p = vertex + property.offset;
  switch (property.type) {
    case AttributeType::kInt8:
      return load<int8_t>(p);
    case AttributeType::kUint8:
      return load<uint8_t>(p);
    case AttributeType::kInt16:
      return load<int16_t>(p);
    case AttributeType::kUint16:
      return load<uint16_t>(p);
    case AttributeType::kInt32:
      return load<int32_t>(p);
    case AttributeType::kUint32:
      return load<uint32_t>(p);
    case AttributeType::kFloat32:
      return load<float>(p);
    case AttributeType::kFloat64:
      return load<double>(p);
  }
  return 0;
}

void storeAttributeValue(const AttributeProperty& property, double value, uint8_t* vertex) {
  uint8_t* p = vertex + property.offset;
  switch (property.type) {
    case AttributeType::kInt8:
      return storeRounded<int8_t>(value, p);
    case AttributeType::kUint8:
      return storeRounded<uint8_t>(value, p);
    case AttributeType::kInt16:
      return storeRounded<int16_t>(value, p);
    case AttributeType::kUint16:
      return storeRounded<uint16_t>(value, p);
    case AttributeType::kInt32:
      return storeRounded<int32_t>(value, p);
    case AttributeType::kUint32:
      return storeRounded<uint32_t>(value, p);
    case AttributeType::kFloat32: {
      const float v = float(value);
      std::memcpy(p, &v, sizeof v);
      return;
    }
    case AttributeType::kFloat64:
      std::memcpy(p, &value, sizeof value);
      return;
  }
}

void interpolateAttributes(const AttributeLayout& layout, const std::array<const uint8_t*, 3>& corners,
                           const std::array<double, 3>& weights, uint8_t* out) {
  const auto& props = layout.properties();
  double normal[3] = {0, 0, 0};
  for (size_t i = 0; i < props.size(); ++i) {
    const AttributeProperty& prop = props[i];
    double value = 0;
    for (int c = 0; c < 3; ++c) value += weights[c] * attributeValue(prop, corners[c]);
    bool is_normal = false;
    for (int axis = 0; axis < 3; ++axis)
      if (layout.normal(axis) == int(i)) {
        normal[axis] = value;
        is_normal = true;
      }
    if (!is_normal) storeAttributeValue(prop, value, out);
  }
  if (layout.normal(0) < 0) return;
  const double len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  // Opposite corner normals can cancel; the zero vector is then the honest answer.
  const double scale = len > 0 ? 1.0 / len : 0.0;
  for (int axis = 0; axis < 3; ++axis)
    storeAttributeValue(props[size_t(layout.normal(axis))], normal[axis] * scale, out);
}

AttributeLayout mergeLayouts(const AttributeLayout& from, const AttributeLayout& to) {
  AttributeLayout merged = from;
  for (const AttributeProperty& p : to.properties())
    if (merged.find(p.name) < 0) merged.add(p.name, p.type);
  return merged;
}

void convertAttributes(const AttributeLayout& from, const AttributeLayout& to, const uint8_t* in, size_t count,
                       uint8_t* out) {
  std::memset(out, 0, count * to.stride());
  for (const AttributeProperty& dst : to.properties()) {
    const int src_index = from.find(dst.name);
    if (src_index < 0) continue;
    const AttributeProperty& src = from.properties()[size_t(src_index)];
    for (size_t i = 0; i < count; ++i) {
      const uint8_t* v = in + i * from.stride();
      uint8_t* w = out + i * to.stride();
      if (src.type == dst.type) std::memcpy(w + dst.offset, v + src.offset, attributeTypeSize(src.type));
      else storeAttributeValue(dst, attributeValue(src, v), w);
    }
  }
}

Status AttributeSelection::parse(std::string_view spec, AttributeSelection& out) {
  out = AttributeSelection();
  if (spec == "all") return Status::ok();
  if (spec == "none") {
    out.mode = Mode::kNone;
    return Status::ok();
  }
  out.mode = Mode::kNamed;
  size_t start = 0;
  for (;;) {
    const size_t comma = spec.find(',', start);
    const std::string_view name = spec.substr(start, comma == std::string_view::npos ? spec.npos : comma - start);
    if (name.empty())
      return invalidArgument("--attributes '" + std::string(spec) + "': expected all, none or NAME[,NAME...]");
    out.names.emplace_back(name);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return Status::ok();
}

Status selectAttributes(const AttributeSelection& selection, std::string_view source, VertexAttributes& attributes) {
  using Mode = AttributeSelection::Mode;
  const AttributeLayout& in = attributes.layout;
  for (const std::string& name : selection.names)
    if (in.find(name) < 0)
      return invalidArgument(std::string(source) + ": --attributes names '" + name +
                             "', which is not a vertex property of this input");
  std::vector<int> kept;
  for (size_t i = 0; i < in.properties().size(); ++i) {
    const std::string& name = in.properties()[i].name;
    if (selection.mode == Mode::kAll ||
        (selection.mode == Mode::kNamed &&
         std::find(selection.names.begin(), selection.names.end(), name) != selection.names.end()))
      kept.push_back(int(i));
  }
  if (kept.size() == in.properties().size()) {
    if (in.stride() <= kMaxAttributeBytes) return Status::ok();
    return invalidArgument(std::string(source) + ": the vertex properties take " + std::to_string(in.stride()) +
                           " bytes per vertex, more than the " + std::to_string(kMaxAttributeBytes) +
                           " a run carries; keep fewer with --attributes NAME,...");
  }
  VertexAttributes out;
  for (int i : kept) out.layout.add(in.properties()[size_t(i)].name, in.properties()[size_t(i)].type);
  if (out.layout.stride() > kMaxAttributeBytes)
    return invalidArgument(std::string(source) + ": the kept vertex properties take " +
                           std::to_string(out.layout.stride()) + " bytes per vertex, more than the " +
                           std::to_string(kMaxAttributeBytes) + " a run carries");
  const size_t vertices = in.stride() ? attributes.values.size() / in.stride() : 0;
  if (!out.layout.empty()) {
    out.values.resize(vertices * out.layout.stride());
    for (size_t v = 0; v < vertices; ++v)
      for (size_t k = 0; k < kept.size(); ++k) {
        const AttributeProperty& from = in.properties()[size_t(kept[k])];
        std::memcpy(out.values.data() + v * out.layout.stride() + out.layout.properties()[k].offset,
                    attributes.vertex(v) + from.offset, attributeTypeSize(from.type));
      }
  }
  attributes = std::move(out);
  return Status::ok();
}

}  // namespace mi
