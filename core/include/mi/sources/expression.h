// Scalar expressions of x, y, z for implicit surfaces given as text (the `implicit` nodes of a
// CSG scene). Grammar, with the usual precedence (^ binds tightest and is right-associative;
// unary minus binds looser than ^, so -x^2 is -(x^2)):
//
//   expr    := term (('+' | '-') term)*
//   term    := unary (('*' | '/') unary)*
//   unary   := ('-' | '+') unary | power
//   power   := primary ('^' unary)?
//   primary := number | x | y | z | pi | e | name '(' expr (',' expr)* ')' | '(' expr ')'
//
// Functions: sqrt, abs, sin, cos, tan, exp, log (1 argument), min, max, pow, atan2 (2).
// Compiled once into postfix code; evaluation is allocation free and thread safe.
#pragma once

#include <string>
#include <vector>

#include "mi/sources/implicit_source.h"
#include "mi/status.h"

namespace mi {

class Expression final : public ScalarField {
 public:
  /// Compiles `text`. Fails with kParseError naming the 1-based column and what was expected.
  static Status parse(const std::string& text, Expression& out);

  double value(const Vec3d& p) const override;

  enum class Op : uint8_t;
  struct Instruction {
    Op op;
    double constant;
  };

 private:
  std::vector<Instruction> code_;
  int max_depth_ = 0;
};

}  // namespace mi
