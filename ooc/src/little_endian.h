// Little-endian loads and stores: the byte order of every binary format mimesh reads or writes
// (binary PLY and STL, spill frames: docs/spill_format.md) whatever the host's. Internal to
// mi_ooc (not installed).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace mi::ooc::detail {

template <size_t Bytes>
struct UnsignedOfSize;
template <>
struct UnsignedOfSize<1> {
  using type = uint8_t;
};
template <>
struct UnsignedOfSize<2> {
  using type = uint16_t;
};
template <>
struct UnsignedOfSize<4> {
  using type = uint32_t;
};
template <>
struct UnsignedOfSize<8> {
  using type = uint64_t;
};

/// `v`'s bytes in the other order.
template <class U>
U byteSwapped(U v) {
  if constexpr (sizeof(U) == 2) return __builtin_bswap16(v);
  else if constexpr (sizeof(U) == 4) return __builtin_bswap32(v);
  else if constexpr (sizeof(U) == 8) return __builtin_bswap64(v);
  else return v;
}

/// Writes the arithmetic value `v` (an integer, float or double) at `p` in little-endian order.
template <class T>
void storeLittleEndian(char* p, T v) {
  static_assert(std::is_arithmetic_v<T>);
  using U = typename UnsignedOfSize<sizeof(T)>::type;
  U u = std::bit_cast<U>(v);
  if constexpr (std::endian::native == std::endian::big) u = byteSwapped(u);
  std::memcpy(p, &u, sizeof u);
}

/// Reads a T stored at `p` in little-endian order.
template <class T>
T loadLittleEndian(const char* p) {
  static_assert(std::is_arithmetic_v<T>);
  using U = typename UnsignedOfSize<sizeof(T)>::type;
  U u;
  std::memcpy(&u, p, sizeof u);
  if constexpr (std::endian::native == std::endian::big) u = byteSwapped(u);
  return std::bit_cast<T>(u);
}

}  // namespace mi::ooc::detail
