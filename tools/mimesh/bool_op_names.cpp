#include "bool_op_names.h"

namespace mi::cli {

const std::map<std::string, BoolOp>& boolOpNames() {
  static const std::map<std::string, BoolOp> names{{"union", BoolOp::kUnion},
                                                   {"intersection", BoolOp::kIntersection},
                                                   {"difference", BoolOp::kDifference},
                                                   {"xor", BoolOp::kSymmetricDifference}};
  return names;
}

}  // namespace mi::cli
