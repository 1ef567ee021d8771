// The inside rule along grid lines, as a public option (the rules are explained in line_rule.h).
#pragma once

#include <cstdint>

namespace mi {

/// kNonZero: inside where the winding number is not zero (overlapping sheets merge);
/// kEvenOdd: inside after an odd number of crossings (ignores face orientation).
enum class InsideRule : uint8_t { kNonZero, kEvenOdd };

}  // namespace mi
