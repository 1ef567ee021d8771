// Slab planning from the RAM budget: how many intercepts each cell layer will hold (estimated
// by discretizing a sample of the faces), and the fewest slabs whose largest working set fits.
#pragma once

#include <cstdint>
#include <vector>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/mesh_view.h"
#include "mi/ooc/ram_budget.h"
#include "mi/slab.h"
#include "mi/status.h"

namespace mi::ooc {

/// Expected intercept records per cell layer, as the discretizer routes them.
struct LayerLoad {
  std::vector<double> z_edges;   ///< [nz] Z-line intercepts on edges of layer L
  std::vector<double> xy_plane;  ///< [nz + 1] X- and Y-line intercepts on node plane z
  double total = 0;              ///< all records of a one-slab run
  uint64_t sampled_faces = 0;
};

/// Discretizes every face when the mesh has at most 2^18 of them, else runs of 4096 faces
/// spread evenly over about 1/32 of the mesh, and scales the counts up. Parallel. Fails only
/// with kCancelled once `cancel` (may be null) is requested, checked per run of faces.
Status estimateLayerLoad(const MeshView& mesh, const GridSpec& grid, LayerLoad& out,
                         const CancelToken* cancel = nullptr);

/// About how many line hits estimateLayerLoad discretizes for `mesh` on `grid`, known before
/// it is paid: the sampled share of the surface area (estimateSurfaceArea, a fixed sample of
/// faces) at the most hits a unit of area gives (sqrt(3) per squared cell size).
double estimateSamplingHits(const MeshView& mesh, const GridSpec& grid);

/// The expected records per layer from each face's projected areas (a face of projected area A
/// on the plane normal to an axis, in cells, crosses A lines of that axis on average), spread
/// over the layers its z range spans. One pass over the faces and O(nz) memory whatever the
/// grid's resolution: the estimate a refusal names a budget from when the grid is far too
/// large for sampling to be worth its time. Not parallel.
void estimateLayerLoadFromAreas(const MeshView& mesh, const GridSpec& grid, LayerLoad& out);

/// Records a slab [begin, end) of `plan` holds according to `load`, times `safety`.
double slabRecords(const LayerLoad& load, int32_t begin, int32_t end, double safety);

/// The fewest near-equal slabs whose largest estimated working set (estimateSlabBytes with
/// the loads times `safety`) is at most `slab_budget_bytes`. Fails with kBudgetExceeded when
/// even one layer per slab does not fit; `needed_bytes` then holds what one-layer slabs need.
/// `attribute_bytes`: the attribute payload of every record, `bytes_per_line` the charge per
/// line (estimateSlabBytes).
Status planSlabs(const GridSpec& grid, const LayerLoad& load, uint64_t slab_budget_bytes, double safety, SlabPlan& out,
                 uint64_t& needed_bytes, uint32_t attribute_bytes = 0, uint32_t bytes_per_line = kSlabBytesPerLine);

}  // namespace mi::ooc
