// libFuzzer target: the OFF parser on arbitrary bytes.
#include "reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return mi::fuzz::checkReader(data, size, mi::ooc::detail::parseOff);
}
