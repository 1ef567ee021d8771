// The slab source of a triangle mesh: one pass of the discretizer over every triangle routes
// the intercepts to their slabs in a SlabStore; each slab is then sealed on request (sorted
// along each line, discordant pairs removed).
#pragma once

#include <cstdint>

#include "mi/grid.h"
#include "mi/mesh_view.h"
#include "mi/slab.h"
#include "mi/slab_source.h"
#include "mi/slab_store.h"

namespace mi {

class MeshSlabSource final : public SlabSource {
 public:
  /// All references must outlive the source.
  MeshSlabSource(const MeshView& mesh, const GridSpec& grid, const SlabPlan& plan, SlabStore& store)
      : mesh_(mesh), grid_(grid), plan_(plan), store_(store) {}

  /// The discretization pass (parallel over triangles). Call once, before slab().
  Status discretize();
  Status slab(int slab, SlabTables& out) override;

  uint64_t interceptsFound() const { return found_; }
  /// Intercepts left after removal in the slabs sealed so far (shared planes counted once).
  uint64_t interceptsKept() const { return kept_; }

 private:
  const MeshView& mesh_;
  const GridSpec& grid_;
  const SlabPlan& plan_;
  SlabStore& store_;
  uint64_t found_ = 0, kept_ = 0;
};

}  // namespace mi
