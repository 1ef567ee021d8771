#include "mi/sources/expression.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numbers>

namespace mi {

enum class Expression::Op : uint8_t {
  kConst,
  kX,
  kY,
  kZ,
  kAdd,
  kSub,
  kMul,
  kDiv,
  kPow,
  kNeg,
  kSqrt,
  kAbs,
  kSin,
  kCos,
  kTan,
  kExp,
  kLog,
  kMin,
  kMax,
  kAtan2,
};

namespace {

using Op = Expression::Op;
using Instruction = Expression::Instruction;

struct Function {
  const char* name;
  Op op;
  int arity;
};

constexpr Function kFunctions[] = {
    {"sqrt", Op::kSqrt, 1}, {"abs", Op::kAbs, 1}, {"sin", Op::kSin, 1},     {"cos", Op::kCos, 1},
    {"tan", Op::kTan, 1},   {"exp", Op::kExp, 1}, {"log", Op::kLog, 1},     {"min", Op::kMin, 2},
    {"max", Op::kMax, 2},   {"pow", Op::kPow, 2}, {"atan2", Op::kAtan2, 2},
};

// Parentheses, function calls and unary signs nest at most this deep: the recursive descent
// would otherwise overflow the stack on hostile text (30,000 parentheses), long before any
// sensible expression gets there.
constexpr int kMaxNesting = 256;

// Evaluation stacks are this deep at most; deeper expressions are refused at parse time.
constexpr int kMaxStack = 64;

// Recursive descent over the grammar of expression.h, emitting postfix code.
class Parser {
 public:
  explicit Parser(const std::string& text) : text_(text) {}

  Status run(std::vector<Instruction>& code, int& max_depth) {
    MI_RETURN_IF_ERROR(expr());
    skipSpace();
    if (pos_ != text_.size()) return error("unexpected '" + std::string(1, text_[pos_]) + "'");
    if (too_deep_at_ > 0) {
      pos_ = too_deep_at_ - 1;
      return error("nests deeper than " + std::to_string(kMaxStack) + " values on the evaluation stack");
    }
    code = std::move(code_);
    max_depth = max_depth_;
    return Status::ok();
  }

 private:
  Status error(const std::string& what) const {
    return parseError("expression, column " + std::to_string(pos_ + 1) + ": " + what);
  }
  void skipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  bool accept(char c) {
    skipSpace();
    if (pos_ < text_.size() && text_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  // Tracks the evaluation stack depth: operands push, operators pop arity and push one.
  void emit(Op op, int pops, double constant = 0) {
    code_.push_back({op, constant});
    depth_ += 1 - pops;
    max_depth_ = std::max(max_depth_, depth_);
    if (depth_ > kMaxStack && too_deep_at_ == 0) too_deep_at_ = pos_ + 1;
  }

  Status expr() {
    MI_RETURN_IF_ERROR(term());
    for (;;) {
      if (accept('+')) {
        MI_RETURN_IF_ERROR(term());
        emit(Op::kAdd, 2);
      } else if (accept('-')) {
        MI_RETURN_IF_ERROR(term());
        emit(Op::kSub, 2);
      } else {
        return Status::ok();
      }
    }
  }
  Status term() {
    MI_RETURN_IF_ERROR(unary());
    for (;;) {
      if (accept('*')) {
        MI_RETURN_IF_ERROR(unary());
        emit(Op::kMul, 2);
      } else if (accept('/')) {
        MI_RETURN_IF_ERROR(unary());
        emit(Op::kDiv, 2);
      } else {
        return Status::ok();
      }
    }
  }
  // One level deeper for the lifetime of the object; fails beyond kMaxNesting.
  class Nested {
   public:
    explicit Nested(Parser& p) : p_(p) { ++p_.nesting_; }
    ~Nested() { --p_.nesting_; }
    Status check() const {
      return p_.nesting_ > kMaxNesting ? p_.error("nests deeper than " + std::to_string(kMaxNesting) + " levels")
                                       : Status::ok();
    }

   private:
    Parser& p_;
  };

  Status unary() {
    const Nested nested(*this);
    MI_RETURN_IF_ERROR(nested.check());
    if (accept('-')) {
      MI_RETURN_IF_ERROR(unary());
      emit(Op::kNeg, 1);
      return Status::ok();
    }
    if (accept('+')) return unary();
    MI_RETURN_IF_ERROR(primary());
    if (accept('^')) {
      MI_RETURN_IF_ERROR(unary());
      emit(Op::kPow, 2);
    }
    return Status::ok();
  }
  Status primary() {
    skipSpace();
    if (pos_ >= text_.size()) return error("expected a number, a variable or '(' at the end");
    const char c = text_[pos_];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const char* start = text_.c_str() + pos_;
      char* stop = nullptr;
      const double v = std::strtod(start, &stop);
      if (stop == start) return error("malformed number");
      pos_ += size_t(stop - start);
      emit(Op::kConst, 0, v);
      return Status::ok();
    }
    if (accept('(')) {
      MI_RETURN_IF_ERROR(expr());
      if (!accept(')')) return error("expected ')'");
      return Status::ok();
    }
    if (!std::isalpha(static_cast<unsigned char>(c))) return error("unexpected '" + std::string(1, c) + "'");
    const size_t name_start = pos_;
    while (pos_ < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_')) ++pos_;
    const std::string name = text_.substr(name_start, pos_ - name_start);
    if (name == "x") emit(Op::kX, 0);
    else if (name == "y") emit(Op::kY, 0);
    else if (name == "z") emit(Op::kZ, 0);
    else if (name == "pi") emit(Op::kConst, 0, std::numbers::pi);
    else if (name == "e") emit(Op::kConst, 0, std::numbers::e);
    else return call(name, name_start);
    return Status::ok();
  }
  Status call(const std::string& name, size_t name_start) {
    for (const Function& f : kFunctions) {
      if (name != f.name) continue;
      if (!accept('(')) return error("expected '(' after " + name);
      for (int arg = 0; arg < f.arity; ++arg) {
        if (arg > 0 && !accept(',')) return error(name + " takes " + std::to_string(f.arity) + " arguments");
        MI_RETURN_IF_ERROR(expr());
      }
      if (!accept(')')) return error("expected ')' closing " + name);
      emit(f.op, f.arity);
      return Status::ok();
    }
    pos_ = name_start;
    return error("unknown name '" + name + "' (variables x, y, z; constants pi, e)");
  }

  const std::string& text_;
  size_t pos_ = 0;
  std::vector<Instruction> code_;
  int depth_ = 0, max_depth_ = 0;
  int nesting_ = 0;
  size_t too_deep_at_ = 0;  // 1 + the position where the stack first passed kMaxStack; 0: never
};

}  // namespace

Status Expression::parse(const std::string& text, Expression& out) {
  Expression e;
  MI_RETURN_IF_ERROR(Parser(text).run(e.code_, e.max_depth_));
  out = std::move(e);
  return Status::ok();
}

// Longer than 60 lines on purpose: one switch of the stack machine with a short case per
// instruction, evaluated at every grid node the expression's leaf covers.
double Expression::value(const Vec3d& p) const {
  double stack[kMaxStack];
  int top = 0;
  for (const Instruction& in : code_) {
    switch (in.op) {
      case Op::kConst:
        stack[top++] = in.constant;
        break;
      case Op::kX:
        stack[top++] = p.x;
        break;
      case Op::kY:
        stack[top++] = p.y;
        break;
      case Op::kZ:
        stack[top++] = p.z;
        break;
      case Op::kNeg:
        stack[top - 1] = -stack[top - 1];
        break;
      case Op::kSqrt:
        stack[top - 1] = std::sqrt(stack[top - 1]);
        break;
      case Op::kAbs:
        stack[top - 1] = std::abs(stack[top - 1]);
        break;
      case Op::kSin:
        stack[top - 1] = std::sin(stack[top - 1]);
        break;
      case Op::kCos:
        stack[top - 1] = std::cos(stack[top - 1]);
        break;
      case Op::kTan:
        stack[top - 1] = std::tan(stack[top - 1]);
        break;
      case Op::kExp:
        stack[top - 1] = std::exp(stack[top - 1]);
        break;
      case Op::kLog:
        stack[top - 1] = std::log(stack[top - 1]);
        break;
      default: {
        const double b = stack[--top];
        double& a = stack[top - 1];
        switch (in.op) {
          case Op::kAdd:
            a += b;
            break;
          case Op::kSub:
            a -= b;
            break;
          case Op::kMul:
            a *= b;
            break;
          case Op::kDiv:
            a /= b;
            break;
          case Op::kPow:
            a = std::pow(a, b);
            break;
          case Op::kMin:
            a = std::fmin(a, b);
            break;
          case Op::kMax:
            a = std::fmax(a, b);
            break;
          default:
            a = std::atan2(a, b);
            break;
        }
      }
    }
  }
  return stack[0];
}

}  // namespace mi
