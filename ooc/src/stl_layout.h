// The binary STL layout, the one statement of it for the in-RAM reader (stl_reader.cpp) and the
// mapped reader (mapped_mesh.cpp): an 80-byte free-form header, the triangle count as a
// little-endian uint32, then one 50-byte record per triangle (float32 normal, three float32
// corners, uint16 attribute). Internal to mi_ooc (not installed).
#pragma once

#include <cstdint>

#include "little_endian.h"

namespace mi::ooc::detail::stl {

inline constexpr uint64_t kCountOffset = 80;
inline constexpr uint64_t kHeaderBytes = 84;
inline constexpr uint64_t kRecordBytes = 50;
/// Offset of the first corner inside a record (after the normal); corners are 12 bytes apart.
inline constexpr uint64_t kCornersOffset = 12;

/// The count stored at byte 80 of a file of at least kHeaderBytes bytes.
inline uint32_t storedCount(const char* file) { return loadLittleEndian<uint32_t>(file + kCountOffset); }

/// True when a file of `size` bytes is exactly as long as a binary STL of `count` triangles.
inline bool hasSize(uint64_t size, uint32_t count) {
  return size >= kHeaderBytes && kHeaderBytes + kRecordBytes * count == size;
}

/// Offset of corner `corner` (0..2) of triangle `t` in the file.
inline uint64_t cornerOffset(uint64_t t, int corner) {
  return kHeaderBytes + kRecordBytes * t + kCornersOffset + 12 * uint64_t(corner);
}

}  // namespace mi::ooc::detail::stl
