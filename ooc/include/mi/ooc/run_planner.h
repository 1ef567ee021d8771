// RAM planning of every mode (resample, --lods, --target-faces, boolean, csg): what a run
// holds besides its slabs, checked against the budget before anything grid-sized is
// allocated, then the slab plan and spill buffers that share the rest. The CLI calls this
// planner and reports; it never plans by hand. See docs/memory_model.md.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mi/cancel.h"
#include "mi/grid.h"
#include "mi/mesh_view.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/slab_planner.h"
#include "mi/slab.h"
#include "mi/status.h"
#include "mi/types.h"
#include "mi/vertex_attributes.h"

namespace mi::ooc {

/// Below this a spill store would write frames too small to compress well.
inline constexpr uint64_t kMinSpillBufferBytes = uint64_t(4) << 20;

/// What a run holds in RAM besides its slab tables and spill buffers.
struct RunFootprint {
  uint64_t process_bytes = 0;     ///< estimateProcessBytes
  uint64_t input_bytes = 0;       ///< the inputs as held (mapped window, vertex array, or read into RAM)
  std::string input_what;         ///< how the input is held, for the message naming the budget
  uint64_t discretize_bytes = 0;  ///< estimateDiscretizeBytes, summed over the sources discretized
  uint64_t output_bytes = 0;      ///< estimateOutputBytes, summed over the outputs written
  uint64_t message_bytes = 0;     ///< message buffers of a run split over ranks (slab_ranks.h)
  /// Slab working sets alive at once, in units of estimateSlabBytes of the largest slab: 1 for
  /// a resample; a pyramid's fine slab, its remapped copy and the pending coarse slabs; a
  /// boolean's children and their result.
  double slab_factor = 1;
  /// RAM per estimated intercept record for an output kept in RAM after the run (the mesh
  /// the simplifier reads, estimateHeldOutputBytes), 0 when the output streams to a file.
  double held_bytes_per_record = 0;
  /// RAM per estimated record of the stage that runs after the slabs are gone and reads the
  /// held output (the simplifier's working set, estimateSimplifyBytes).
  double after_bytes_per_record = 0;
  /// Shared planes whose triangles are kept for the hole closer at once, in units of the
  /// plane with the most intercepts (estimateKeptSurfaceBytes): 1 per reconstructor, a coarse
  /// level's plane crossing about half the lines of the level below.
  double kept_surface_factor = 1;
  int spill_stores = 1;  ///< stores sharing the spill buffers (one per discretized input; 0: none)
  /// Attribute payload of every record in the slabs and spill buffers (vertex_attributes.h): the
  /// input's stride, or for a combination the sum of its inputs' (the result's records).
  uint32_t attribute_bytes = 0;
  /// Per line of a slab (estimateSlabBytes): kSealedSlabBytesPerLine for a resample.
  uint32_t bytes_per_line = kSlabBytesPerLine;
};

/// The limit of a run: `max_ram` parsed by parseByteSize, or defaultRamBudgetBytes() when empty.
Status ramLimitFromFlag(const std::string& max_ram, uint64_t& limit);

/// A footprint whose process part is measured now, for a run that reads its inputs into RAM
/// next (they are then charged at the size they hold, in input_bytes); `input_what` names them.
RunFootprint footprintBeforeInputs(std::string input_what);

/// Reads each of `paths` into `meshes` (as many) for a run that holds its inputs whole in RAM (a
/// boolean's operands), each within what `limit` leaves beside footprint.process_bytes and the
/// meshes read before it, with the vertex attributes `attributes` selects, and charges each in
/// footprint.input_bytes at the size it holds (heldMeshBytes). Fails as readMesh does
/// (kBudgetExceeded once a mesh passes its share), as selectAttributes does, or with
/// kInvalidArgument naming the file of a mesh without triangles.
Status readInputsWithinBudget(std::span<const std::string> paths, const AttributeSelection& attributes, uint64_t limit,
                              RunFootprint& footprint, std::span<IndexedMesh> meshes);

/// The plan: slabs, what each spill store may buffer, and the reservations that hold it all.
struct RunPlan {
  SlabPlan slabs;
  uint64_t slab_bytes = 0;          ///< estimateSlabBytes of the largest slab, times slab_factor
  uint64_t spill_buffer_bytes = 0;  ///< per spill store
  uint64_t held_output_bytes = 0;
  uint64_t kept_surface_bytes = 0;  ///< triangles of a shared plane kept for the hole closer
  Reservation process, input, discretize, output, messages, held_output, kept_surface, slab, spill;
};

/// Whether the load can be sampled within `limit`: the per-layer counters of every thread
/// (estimateLayerLoad) take at most a sixteenth of it. The sample is taken whether or not the
/// grid fits the budget, so that a refusal and the run at the budget it names plan from the same
/// load (from the faces' areas at a refused budget, the named one planned from a larger sampled
/// load and named another). No allocation proportional to the grid.
bool samplingFits(const GridSpec& grid, uint64_t limit);

/// The load of `mesh` on `grid`: sampled when `sample` (samplingFits) and the sample would
/// discretize at most about 2^25 hits (estimateSamplingHits), else from the faces' areas (a grid
/// so fine that sampling would take as long as the run). Fails with kCancelled as
/// estimateLayerLoad does.
Status estimateLoadFor(const MeshView& mesh, const GridSpec& grid, bool sample, LayerLoad& out,
                       const CancelToken* cancel = nullptr);

/// Plans the run in `budget`: `requested_slabs` slabs when > 0, else the fewest slabs whose
/// working set leaves the spill buffers room to hold every record (no disk), or else half of
/// what is left. Fails with kBudgetExceeded before anything is allocated when the smallest
/// working set does not fit; the message names the parts and the smallest --max-ram that
/// works for this request (that budget then passes this check).
Status planRun(const GridSpec& grid, const LayerLoad& load, const RunFootprint& footprint, RamBudget& budget,
               int requested_slabs, double safety, RunPlan& out);

/// Plans a run that discretizes each of `inputs` (meshes already held in RAM and charged in
/// `base`: process_bytes measured before they were read, input_bytes, input_what) into its
/// own spill store on `grid`, and holds one slab of every input plus their combination at once
/// (a boolean, section 3.2): samplingFits, the summed loads, then planRun. Fails as planRun does,
/// and with kBudgetExceeded when the grid's own working set (below) passes the budget.
Status planMeshesRun(const GridSpec& grid, std::span<const MeshView* const> inputs, const RunFootprint& base,
                     RamBudget& budget, int requested_slabs, RunPlan& out);

/// A CSG scene's leaves as the planner sees them.
struct SceneLeaves {
  std::vector<const MeshView*> meshes;  ///< held in RAM, their intercepts in memory stores
  std::vector<Aabb> analytic;           ///< world bounds of the primitives and implicit surfaces
  int sources = 1;                      ///< nodes of the tree; each holds one slab's tables at a time
};

/// Plans a CSG scene on `grid` (`base` as for planMeshesRun, the meshes charged in it): the
/// mesh leaves' intercepts are estimated by sampling and kept in RAM; an analytic leaf is
/// charged 4 intercepts per grid line through its bounds (a convex primitive crosses a line at
/// most twice, a torus four times; an implicit surface with more crossings per line than that
/// is under-charged). Fails as planMeshesRun does.
Status planSceneRun(const GridSpec& grid, const SceneLeaves& leaves, const RunFootprint& base, RamBudget& budget,
                    int requested_slabs, RunPlan& out);

/// estimateSlabBytes of the largest slab of `plan` under `load` (times `safety`).
uint64_t largestSlabBytes(const GridSpec& grid, const LayerLoad& load, const SlabPlan& plan, double safety,
                          uint32_t attribute_bytes, uint32_t bytes_per_line = kSlabBytesPerLine);

/// The fixed parts of a footprint, in the order of a budget message.
std::string describeFootprint(const RunFootprint& footprint);

/// Bytes of an output kept in RAM (MemoryMeshSink), per intercept record: a vertex (24 B) and
/// about two triangles (24 B) per kept intercept, with the vectors' growth slack.
double estimateHeldOutputBytes();

/// The simplifier's working set per intercept record of its input (simplify.h: meshoptimizer's
/// arrays, the float copy, the candidate and its topology check).
double estimateSimplifyBytes();

/// kBudgetExceeded naming `limit`, what a run of `needed` bytes holds (`what`) and the smallest
/// budget that works: `needed` with a tenth of margin (the process grows a little between
/// runs), rounded up to MiB.
Status budgetTooSmall(uint64_t limit, uint64_t needed, const std::string& what);

}  // namespace mi::ooc
