// The slab source of a triangle mesh: one pass of the discretizer over every triangle routes
// the intercepts to their slabs in a SlabStore; each slab is then sealed on request (sorted
// along each line, discordant pairs removed, then the inside rule of line_rule.h).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/line_rule.h"
#include "mi/mesh_view.h"
#include "mi/slab.h"
#include "mi/slab_source.h"
#include "mi/slab_store.h"

namespace mi {

class MeshSlabSource final : public SlabSource {
 public:
  /// All references must outlive the source. discretize() and slab() fail with kCancelled once
  /// `cancel` (may be null) is requested, checked per batch of faces and per line family.
  MeshSlabSource(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store,
                 InsideRule rule = InsideRule::kNonZero, const CancelToken* cancel = nullptr)
      : mesh_(mesh), grid_(grid), plan_(plan), store_(store), rule_(rule), cancel_(cancel) {}

  /// The discretization pass (parallel over triangles). Call once, before slab(). Also sums
  /// the signs of each Z line, whose intercepts are spread over every slab, so that sealing
  /// knows whether the line is balanced (line_rule.h); that takes 4 bytes per Z line and thread.
  Status discretize();
  Status slab(int slab, SlabTables& out) override;
  /// The mesh's attributes: every intercept carries their value at its point (the weights of
  /// discretizeTriangle), with its record through the store.
  const AttributeLayout& attributeLayout() const override { return mesh_.attributeLayout(); }

  uint64_t interceptsFound() const { return found_; }
  /// Slabs must be requested in order (the Z lines' winding is carried from one to the next).
  /// Intercepts left after removal in the slabs sealed so far (shared planes counted once).
  uint64_t interceptsKept() const { return kept_; }
  /// Winding change of each whole Z line (line y * nodes[0] + x), known after discretize();
  /// for sources that seal the records themselves (lod.h).
  std::span<const int32_t> zLineWindings() const { return z_total_; }

 private:
  const MeshView& mesh_;
  const GridSpec& grid_;
  const SlabPlan& plan_;
  SlabStore& store_;
  const InsideRule rule_;
  const CancelToken* const cancel_;
  std::vector<int32_t> z_total_, z_winding_;  ///< per Z line: whole-line and carried winding
  uint64_t found_ = 0, kept_ = 0;
};

}  // namespace mi
