// Anything that can give, slab by slab, the sorted and cleaned intercept lists of the grid
// lines: a discretized triangle mesh, an analytic primitive, an implicit function, or a
// boolean combination of sources (Rocchini et al. 2001, section 3.2: MI needs only a line
// intersection function).
#pragma once

#include "mi/intercept_table.h"
#include "mi/status.h"
#include "mi/vertex_attributes.h"

namespace mi {

class SlabSource {
 public:
  virtual ~SlabSource() = default;
  /// Fills `out` with slab `slab` of the plan the source was made for: along every line the
  /// intercepts sorted, with no discordant pair left on one cell edge. Slabs are requested in
  /// order, each once.
  virtual Status slab(int slab, SlabTables& out) = 0;
  /// The vertex attributes its intercepts carry: the tables it fills have
  /// attributeLayout().stride() payload bytes per intercept. Empty for sources without any
  /// (analytic primitives, implicit functions).
  virtual const AttributeLayout& attributeLayout() const {
    static const AttributeLayout kNone;
    return kNone;
  }
};

}  // namespace mi
