// libFuzzer target: both STL parsers (ASCII, and binary when the size fits a binary STL).
#include "reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mi::fuzz::checkReader(data, size, mi::ooc::detail::parseStlAscii);
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  if (mi::ooc::detail::hasBinaryStlSize(bytes)) mi::fuzz::checkReader(data, size, mi::ooc::detail::parseStlBinary);
  return 0;
}
