#include "mi/sources/boolean_source.h"

#include "family_table_fill.h"

namespace mi {

namespace {

bool combined(BoolOp op, std::span<const int> winding) {
  size_t inside = 0;
  for (int w : winding) inside += w > 0;
  switch (op) {
    case BoolOp::kUnion:
      return inside > 0;
    case BoolOp::kIntersection:
      return inside == winding.size();
    case BoolOp::kDifference:
      return winding[0] > 0 && inside == 1;
    case BoolOp::kSymmetricDifference:
      return inside % 2 == 1;
  }
  return false;
}

struct MergeScratch {
  std::vector<std::span<const Intercept>> lines;
  std::vector<const uint8_t*> payloads;
  std::vector<int> winding;
  std::vector<size_t> cursor;
};

}  // namespace

size_t combineLineBound(std::span<const std::span<const Intercept>> lines) {
  size_t n = 0;
  for (const auto& l : lines) n += l.size();
  return n;
}

size_t combineLine(BoolOp op, std::span<const std::span<const Intercept>> lines, std::span<int> winding,
                   std::vector<size_t>& cursor, std::vector<Intercept>& out, const LinePayloads& payloads) {
  const uint32_t stride = payloads.stride;
  const size_t payload_start = stride ? payloads.out->size() : 0;
  const size_t children = lines.size();
  const size_t start = out.size();
  cursor.assign(children, 0);
  bool state = combined(op, winding);
  for (;;) {
    // The next intercept over all children: smallest value (leaving before entering at one
    // position, from the packed order), then lowest child.
    size_t next = children;
    for (size_t c = 0; c < children; ++c)
      if (cursor[c] < lines[c].size() && (next == children || lines[c][cursor[c]] < lines[next][cursor[next]]))
        next = c;
    if (next == children) break;
    const size_t at = cursor[next]++;
    const Intercept value = lines[next][at];
    winding[next] += isEntering(value) ? 1 : -1;
    const bool now = combined(op, winding);
    if (now == state) continue;
    state = now;
    // The child's position and attributes, with the sign of the combined solid.
    out.push_back((value & ~Intercept(1)) | Intercept(now));
    if (stride) {
      const uint8_t* p = payloads.in[next] + at * stride;
      payloads.out->insert(payloads.out->end(), p, p + stride);
    }
  }
  Intercept* b = out.data() + start;
  uint8_t* p = stride ? payloads.out->data() + payload_start : nullptr;
  out.resize(size_t(removeDiscordantPairs(b, out.data() + out.size(), p, stride) - out.data()));
  if (stride) payloads.out->resize(payload_start + (out.size() - start) * stride);
  return out.size() - start;
}

BooleanSource::BooleanSource(BoolOp op, std::vector<SlabSource*> children) : op_(op), children_(std::move(children)) {
  for (const SlabSource* child : children_) layout_ = mergeLayouts(layout_, child->attributeLayout());
}

Status BooleanSource::slab(int slab, SlabTables& out) {
  const size_t children = children_.size();
  const uint32_t stride = layout_.stride();
  std::vector<SlabTables> inputs(children);
  for (size_t c = 0; c < children; ++c) {
    MI_RETURN_IF_ERROR(children_[c]->slab(slab, inputs[c]));
    const AttributeLayout& own = children_[c]->attributeLayout();
    if (own == layout_) continue;
    for (FamilyTable& t : inputs[c].family) {
      std::vector<uint8_t> converted(t.values.size() * stride);
      convertAttributes(own, layout_, t.payload.data(), t.values.size(), converted.data());
      t.payload = std::move(converted);
      t.stride = stride;
    }
  }
  out.begin = inputs[0].begin;
  out.end = inputs[0].end;
  const uint32_t z_lines = inputs[0].z().lineCount();
  if (slab == 0) z_winding_.assign(size_t(z_lines) * children, 0);
  for (int f = 0; f < kAxisCount; ++f) {
    const bool carried = f == int(Axis::kZ);
    auto fill = [&](uint32_t line, std::vector<Intercept>& values, std::vector<uint8_t>& payload, MergeScratch& s) {
      s.lines.clear();
      s.payloads.clear();
      for (const SlabTables& t : inputs) {
        s.lines.push_back(t.family[f].line(line));
        s.payloads.push_back(t.family[f].attributes(t.family[f].offsets[line]));
      }
      // X- and Y-lines lie in one slab and start at the grid border; Z-lines continue.
      std::span<int> winding;
      if (carried) {
        winding = {z_winding_.data() + size_t(line) * children, children};
      } else {
        s.winding.assign(children, 0);
        winding = s.winding;
      }
      combineLine(op_, s.lines, winding, s.cursor, values, {stride, s.payloads, &payload});
    };
    detail::fillFamilyTable<MergeScratch>(inputs[0].family[f].lineCount(), stride, fill, out.family[f]);
    // The children's lists are no longer needed: free them family by family.
    for (SlabTables& t : inputs) t.family[f] = FamilyTable();
  }
  return Status::ok();
}

}  // namespace mi
