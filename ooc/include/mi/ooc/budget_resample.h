// The resampling run of a mesh file under a RAM budget: the one pipeline behind `mimesh
// resample`. Binary PLY and STL are mapped (MappedMesh; an indexed PLY whose vertex array takes
// more than a quarter of the budget is served through vertex windows, the faces outside them
// dereferenced first, see windowed_mesh.h), other inputs are read into RAM; the
// slabs are planned from the budget; intercepts wait in a SpillSlabStore, which keeps them in
// RAM when the budget allows (the in-memory run) and spills them otherwise. The output bytes
// depend only on the input and the grid, never on the budget, the slab count or the threads.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/lod.h"
#include "mi/mesh_sink.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/slab_ranks.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/pipeline.h"
#include "mi/progress.h"
#include "mi/status.h"
#include "mi/vertex_attributes.h"

namespace mi::ooc {

struct BudgetOptions {
  uint64_t max_ram_bytes = 0;                ///< 0: defaultRamBudgetBytes()
  std::string tmp_dir;                       ///< empty: $TMPDIR, else /tmp
  int slabs = 0;                             ///< 0: planned from the budget; else this many slabs
  uint64_t spill_disk_cap_bytes = 0;         ///< 0: no cap (the disk's own size)
  double safety = 1.5;                       ///< factor on the sampled intercept estimate of each slab
  RunProgress* progress = nullptr;           ///< the run's stages are planned and published here
  InsideRule inside = InsideRule::kNonZero;  ///< how lines are sealed (line_rule.h)
  /// >= 0: the run is on coarsenGrid(grid, lod_level) (lod.h), the reference of a pyramid level.
  int lod_level = -1;
  /// The sink keeps the output in RAM for a simplifier that runs after (--target-faces): the
  /// output and the simplifier's working set are charged up front (run_planner.h).
  bool output_kept_for_simplify = false;
  AttributeSelection attributes;        ///< vertex attributes carried to the output (vertex_attributes.h)
  const CancelToken* cancel = nullptr;  ///< every stage stops with kCancelled once requested
  /// Null: this process runs alone. Else one rank of a run split over processes
  /// (slab_ranks.h): it discretizes its range of the faces, and only rank 0's sink receives the
  /// output. Must outlive the call.
  SlabRanks* ranks = nullptr;
};

struct BudgetStats {
  ResampleStats resample;
  bool mapped = false;      ///< the input was mapped, not read into RAM
  double read_seconds = 0;  ///< reading into RAM (0 when mapped)
  uint64_t budget_bytes = 0;
  uint64_t reserved_peak_bytes = 0;
  uint64_t spill_buffer_bytes = 0;
  double estimated_records = 0;
  DereferenceStats dereference;            ///< outlier_faces == 0 when nothing was dereferenced
  uint64_t dereferenced_vertex_bytes = 0;  ///< the vertex array that did not stay resident
  SpillStoreStats spill;
  uint64_t spill_files = 0;
  uint64_t spill_peak_disk_bytes = 0;
  /// The attributes the output vertices carry (MeshSink::setAttributeLayout); empty when the
  /// input has none or none were selected.
  AttributeLayout attributes;
  /// Non-fatal findings of the reader (ReadReport::warnings) for the caller to show; a mapped
  /// input has none (the mapped reader only accepts files whose size matches the header) but
  /// the note that its attributes were dropped when it had to be dereferenced.
  std::vector<std::string> reader_warnings;
};

/// Resamples the mesh file `input` on the grid chosen by `grid_options` into `sink`.
///
/// Failures: those of the readers (kIoError, kParseError naming the file); kBudgetExceeded
/// before any output is made when the budget cannot hold the smallest working set, with the
/// smallest --max-ram that would work in the message; kIoError when the spill directory
/// cannot be created under the temporary directory; kNoSpace or kIoError when a spill write
/// fails; kCorruption when a spill file does not read back; kCancelled once options.cancel is
/// requested. Spill files are gone when this returns.
Status resampleFileWithinBudget(const std::string& input, const GridOptions& grid_options, const BudgetOptions& options,
                                MeshSink& sink, BudgetStats& stats);

/// The LOD pyramid of `input` (lod.h) under the same budget: level L of the pyramid over the
/// grid of `grid_options` goes to *sinks[L], from one discretization, slab by slab, with the
/// intercepts in a SpillSlabStore. The slab plan is charged for the fine slab, its remapped
/// copy and the coarse slabs pending at once. `stats.resample` describes level 0, `pyramid`
/// every level. Fails as resampleFileWithinBudget and resamplePyramid do (options.inside must
/// be kNonZero and options.lod_level < 0, else kInvalidArgument).
Status resamplePyramidFileWithinBudget(const std::string& input, const GridOptions& grid_options,
                                       const BudgetOptions& options, std::span<MeshSink* const> sinks,
                                       BudgetStats& stats, PyramidStats& pyramid);

}  // namespace mi::ooc
