// Per-vertex attributes carried from the input surface to the output vertices: colours,
// normals and any scalar property (quality, intensity, confidence, ...). Texture coordinates
// are out of scope: they are not a function of the surface point (seams), so interpolating
// them across a resampled triangle would be wrong.
//
// A run has one AttributeLayout: the kept properties in input order, each with its type, packed
// without padding in native byte order. Every corner of the input, every intercept record and
// every output vertex carries layout.stride() bytes in that layout; a run without attributes
// has stride 0 and carries nothing (docs/attributes.md).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mi/status.h"

namespace mi {

/// The scalar types of PLY properties.
enum class AttributeType : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

uint32_t attributeTypeSize(AttributeType type);
/// The PLY type name: char, uchar, short, ushort, int, uint, float, double.
const char* attributeTypeName(AttributeType type);
bool isFloatAttribute(AttributeType type);

struct AttributeProperty {
  std::string name;
  AttributeType type = AttributeType::kFloat32;
  uint32_t offset = 0;  ///< byte offset in a packed vertex
};

class AttributeLayout {
 public:
  void add(std::string name, AttributeType type);

  bool empty() const { return properties_.empty(); }
  /// Packed bytes per vertex (0 without attributes).
  uint32_t stride() const { return stride_; }
  const std::vector<AttributeProperty>& properties() const { return properties_; }
  /// Index of the property named `name`, or -1.
  int find(std::string_view name) const;
  /// Index of the properties nx, ny, nz when all three are present with float types (they are
  /// renormalized after interpolation), else -1.
  int normal(int axis) const { return normal_[axis]; }

  friend bool operator==(const AttributeLayout& a, const AttributeLayout& b);

 private:
  std::vector<AttributeProperty> properties_;
  uint32_t stride_ = 0;
  int normal_[3] = {-1, -1, -1};
};

/// The attributes of an in-RAM mesh: layout.stride() bytes per vertex, in vertex order.
struct VertexAttributes {
  AttributeLayout layout;
  std::vector<uint8_t> values;

  bool empty() const { return layout.empty(); }
  const uint8_t* vertex(size_t v) const { return values.data() + v * layout.stride(); }
};

/// The value of each property at a point of a triangle with barycentric weights `weights`
/// (non-negative, summing to 1) over the corner values `corners`, written packed to `out`:
/// integer properties rounded to the nearest value and clamped to their type, float ones
/// interpolated in double and stored in their type, the normal (nx, ny, nz) renormalized.
/// A pure function of its inputs, so the same intercept gets the same bytes on every run.
void interpolateAttributes(const AttributeLayout& layout, const std::array<const uint8_t*, 3>& corners,
                           const std::array<double, 3>& weights, uint8_t* out);

/// A property's value converted to double (for writers and tests).
double attributeValue(const AttributeProperty& property, const uint8_t* vertex);
/// Stores `value` into the property, rounded and clamped as interpolateAttributes does.
void storeAttributeValue(const AttributeProperty& property, double value, uint8_t* vertex);

/// The properties of `from` and `to` merged by name, in order of first appearance (a name in
/// both keeps `from`'s type): the layout of a boolean of operands with different attributes.
AttributeLayout mergeLayouts(const AttributeLayout& from, const AttributeLayout& to);

/// Rewrites `count` packed values from layout `from` into layout `to`: properties matched by
/// name (converted when the types differ), those missing from `from` set to zero.
void convertAttributes(const AttributeLayout& from, const AttributeLayout& to, const uint8_t* in, size_t count,
                       uint8_t* out);

/// Which attributes a run keeps: every one (the default), none, or the properties named.
struct AttributeSelection {
  enum class Mode : uint8_t { kAll, kNone, kNamed };
  Mode mode = Mode::kAll;
  std::vector<std::string> names;

  /// "all", "none" or a comma-separated list of property names; kInvalidArgument otherwise.
  static Status parse(std::string_view spec, AttributeSelection& out);
};

/// Most packed bytes per vertex a run carries (every record of the run carries them).
inline constexpr uint32_t kMaxAttributeBytes = 256;

/// Keeps the selected properties of `attributes` (in their input order), dropping the others.
/// kInvalidArgument naming `source` and the property when a named one is not in the input, or
/// when the kept properties take more than kMaxAttributeBytes.
Status selectAttributes(const AttributeSelection& selection, std::string_view source, VertexAttributes& attributes);

}  // namespace mi
