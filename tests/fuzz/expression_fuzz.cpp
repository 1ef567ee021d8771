// libFuzzer target: the expression parser of implicit CSG nodes (mi/sources/expression.h) on
// arbitrary text. Contract (docs/fuzzing.md): parse fails only with kParseError naming a
// column inside the text (or just past its end); an expression that parses evaluates at any
// point without a crash, an out-of-bounds stack access or undefined behaviour.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mi/sources/expression.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mi::Expression e;
  const mi::Status status = mi::Expression::parse(text, e);
  if (!status.isOk()) {
    const std::string& m = status.message();
    size_t column = 0;
    const bool located = status.code() == mi::StatusCode::kParseError &&
                         std::sscanf(m.c_str(), "expression, column %zu:", &column) == 1 && column >= 1 &&
                         column <= size + 1;
    if (!located) {
      std::fprintf(stderr, "contract broken: %s\n", status.toString().c_str());
      std::abort();
    }
    return 0;
  }
  for (const mi::Vec3d& p : {mi::Vec3d{0, 0, 0}, mi::Vec3d{1.5, -2, 0.25}, mi::Vec3d{-1e300, 1e-300, 7}})
    (void)e.value(p);
  return 0;
}
