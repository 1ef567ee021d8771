// Signed intercepts between the input surface and grid lines, and how lines are numbered.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace mi {

/// A grid line runs along axis w; its position is given by the other two axes.
enum class Axis : uint8_t { kX = 0, kY = 1, kZ = 2 };
inline constexpr int kAxisCount = 3;

/// An intercept packed in 64 bits so that ordering the integers orders intercepts along their
/// line: bits 63..33 the cell edge (the intercept lies between nodes edge and edge + 1), bits
/// 32..1 the position within the edge in units of 2^-31 cells, from 0 (on node edge) to 2^31
/// (on node edge + 1, reached from below), bit 0 set when entering the object (walking towards
/// +w). Positions are exact floors of the exact rational position, so the same surface point
/// gives the same bits on every grid that shares the line. Two intercepts with equal values
/// are interchangeable, which makes sorting deterministic without a tie-break on triangles.
using Intercept = uint64_t;

inline constexpr int kInterceptFracBits = 31;
inline constexpr uint32_t kInterceptFracOne = 1u << kInterceptFracBits;

constexpr Intercept makeIntercept(uint32_t edge, uint32_t frac, bool entering) {
  return (uint64_t(edge) << 33) | (uint64_t(frac) << 1) | uint64_t(entering);
}
constexpr uint32_t interceptEdge(Intercept i) { return uint32_t(i >> 33); }
constexpr uint32_t interceptFrac(Intercept i) { return uint32_t(i >> 1); }
constexpr bool isEntering(Intercept i) { return (i & 1) != 0; }
/// First value of edge `edge` in the packed order (for searches along a line).
constexpr Intercept edgeBegin(uint32_t edge) { return uint64_t(edge) << 33; }
/// How far an output vertex stays from the nodes at the ends of its edge, in 2^-31 cells
/// (2^-24 cells). An intercept on a node, or floored onto it, would otherwise share its position
/// with the intercepts of the other lines through that node: distinct vertices at one point, whose
/// triangles touch there without sharing an index. Moved into its own edge, the vertex stays on
/// the edge that classified it, within 2^-24 cells of the surface (far below the 1e-6 of the
/// bounding-box diagonal promised, for any grid of at least 0.06 cells over the diagonal), and far
/// enough from the node to be a different double wherever world coordinates stay below 2^26 cells.
inline constexpr uint32_t kNodeClearance = 1u << 7;

/// Position of the output vertex along the line in grid units: the intercept, kept
/// kNodeClearance off the nodes.
constexpr double interceptPosition(Intercept i) {
  const uint32_t frac = std::clamp(interceptFrac(i), kNodeClearance, kInterceptFracOne - kNodeClearance);
  return double(interceptEdge(i)) + double(frac) * (1.0 / double(kInterceptFracOne));
}

/// An intercept tagged with the line it belongs to; lines are numbered per slab (LineLayout).
struct LineRecord {
  uint32_t line;
  Intercept intercept;
};

/// Records with the vertex attributes of their intercepts (vertex_attributes.h): `payload`
/// holds the run's attribute stride bytes per record, in record order, and stays empty when
/// the run carries no attributes.
struct RecordBatch {
  std::vector<LineRecord> records;
  std::vector<uint8_t> payload;

  size_t size() const { return records.size(); }
  bool empty() const { return records.empty(); }
  void clear() {
    records.clear();
    payload.clear();
  }
  /// Moves `other`'s records (and payloads) to the end of this batch; `other` ends empty.
  void append(RecordBatch& other) {
    if (records.empty()) {
      records.swap(other.records);
      payload.swap(other.payload);
    } else {
      records.insert(records.end(), other.records.begin(), other.records.end());
      payload.insert(payload.end(), other.payload.begin(), other.payload.end());
    }
    other.clear();
  }
};

}  // namespace mi
