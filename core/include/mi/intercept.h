// Signed intercepts between the input surface and grid lines, and how lines are numbered.
#pragma once

#include <cstdint>

namespace mi {

/// A grid line runs along axis w; its position is given by the other two axes.
enum class Axis : uint8_t { kX = 0, kY = 1, kZ = 2 };
inline constexpr int kAxisCount = 3;

/// An intercept packed in 64 bits so that ordering the integers orders intercepts along their
/// line: bits 63..32 the cell edge (the intercept lies between nodes edge and edge + 1), bits
/// 31..1 the position within the edge in units of 2^-31 cells, bit 0 set when entering the
/// object (walking towards +w). Two intercepts with equal values are interchangeable, which is
/// what makes sorting deterministic without a tie-break on triangle ids.
using Intercept = uint64_t;

inline constexpr int kInterceptFracBits = 31;
inline constexpr uint32_t kInterceptFracMax = (1u << kInterceptFracBits) - 1;

constexpr Intercept makeIntercept(uint32_t edge, uint32_t frac, bool entering) {
  return (uint64_t(edge) << 32) | (uint64_t(frac) << 1) | uint64_t(entering);
}
constexpr uint32_t interceptEdge(Intercept i) { return uint32_t(i >> 32); }
constexpr uint32_t interceptFrac(Intercept i) { return uint32_t(i >> 1) & kInterceptFracMax; }
constexpr bool isEntering(Intercept i) { return (i & 1) != 0; }
/// Position along the line in grid units.
constexpr double interceptPosition(Intercept i) {
  return double(interceptEdge(i)) + double(interceptFrac(i)) * (1.0 / double(1u << kInterceptFracBits));
}

/// An intercept tagged with the line it belongs to; lines are numbered per slab (LineLayout).
struct LineRecord {
  uint32_t line;
  Intercept intercept;
};

}  // namespace mi
