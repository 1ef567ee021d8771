#include "mi/line_rule.h"

#include <algorithm>
#include <cstring>
#include <optional>

namespace mi {

namespace {

bool isInside(InsideRule rule, int64_t w) { return rule == InsideRule::kNonZero ? w != 0 : (w & 1) != 0; }

// The rule a line whose intercepts' signs sum to `total_winding` is sealed with, or nullopt
// when it is left as the removal left it. Under nonzero, a line that crossed the surface an
// even number of times but does not return to zero went through a flipped patch (a leave
// recorded as an enter, or the reverse): parity still tells inside from outside there, and
// the line is sealed by even-odd instead of being left to the hole closer.
std::optional<InsideRule> lineRule(InsideRule rule, int64_t total_winding) {
  if ((total_winding & 1) != 0) return std::nullopt;
  return rule == InsideRule::kNonZero && total_winding != 0 ? InsideRule::kEvenOdd : rule;
}

// Keeps the intercepts where the inside state changes, signed by the state they lead into;
// `payload` (null without attributes) follows its intercepts.
Intercept* rewriteLine(InsideRule rule, int64_t w, Intercept* begin, Intercept* end, uint8_t* payload,
                       uint32_t stride) {
  Intercept* out = begin;
  for (Intercept* it = begin; it != end; ++it) {
    const bool was_inside = isInside(rule, w);
    w += isEntering(*it) ? 1 : -1;
    const bool inside = isInside(rule, w);
    if (inside == was_inside) continue;
    if (payload && out != it)
      std::memcpy(payload + size_t(out - begin) * stride, payload + size_t(it - begin) * stride, stride);
    *out++ = (*it & ~Intercept(1)) | Intercept(inside);
  }
  // Dropping intercepts can make a discordant pair on one edge adjacent: remove it as well.
  return removeDiscordantPairs(begin, out, payload, stride);
}

}  // namespace

bool parseInsideRule(std::string_view name, InsideRule& rule) {
  if (name == "nonzero") rule = InsideRule::kNonZero;
  else if (name == "evenodd") rule = InsideRule::kEvenOdd;
  else return false;
  return true;
}

const char* insideRuleName(InsideRule rule) { return rule == InsideRule::kNonZero ? "nonzero" : "evenodd"; }

int32_t windingChange(std::span<const Intercept> line) {
  int32_t w = 0;
  for (Intercept i : line) w += isEntering(i) ? 1 : -1;
  return w;
}

void applyInsideRule(InsideRule rule, std::span<int32_t> winding, std::span<const int32_t> total, FamilyTable& table) {
  rewriteLines(table, [&](uint32_t l, Intercept* b, Intercept* e, uint8_t* payload) {
    const int32_t start = winding.empty() ? 0 : winding[l];
    const int32_t change = windingChange({b, e});
    if (!winding.empty()) winding[l] = start + change;
    const std::optional<InsideRule> sealed_by = lineRule(rule, total.empty() ? change : total[l]);
    return sealed_by ? rewriteLine(*sealed_by, start, b, e, payload, table.stride) : e;
  });
}

}  // namespace mi
