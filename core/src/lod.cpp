#include "mi/lod.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

#include "mi/elapsed.h"
#include "mi/intercept_table.h"
#include "mi/line_rule.h"
#include "mi/mesh_slab_source.h"
#include "mi/pipeline.h"
#include "mi/progress_view.h"

namespace mi {

namespace {

// One level of a pyramid: remaps the records of each fine slab onto its own lines, routes them
// to its own slabs, and seals and reconstructs each coarse slab as soon as no later fine slab
// can add to it.
class LevelBuilder {
 public:
  // `fine_windings`: the winding change of each whole fine Z line (MeshSlabSource).
  // `stride`: attribute payload bytes per record.
  LevelBuilder(const GridSpec& fine, int level, int slab_count, InsideRule rule, std::span<const int32_t> fine_windings,
               uint32_t stride, MeshSink& sink, const CancelToken* cancel)
      : fine_(fine),
        level_(level),
        grid_(coarsenGrid(fine, level)),
        plan_(grid_, slab_count),
        rule_(rule),
        stride_(stride),
        reconstructor_(grid_, sink, ReconstructOptions{.close_holes = true, .cancel = cancel}),
        pending_(size_t(plan_.slabCount())) {
    stats_.grid = grid_;
    stats_.slabs = plan_.slabCount();
    // A coarse Z line is a fine Z line: it has the same intercepts, hence the same total.
    const size_t nx = size_t(grid_.nodes[0]), ny = size_t(grid_.nodes[1]);
    z_total_.assign(nx * ny, 0);
    z_winding_.assign(nx * ny, 0);
    for (size_t y = 0; y < ny; ++y)
      for (size_t x = 0; x < nx; ++x) {
        const size_t fx = x << level, fy = y << level;
        if (fx < size_t(fine.nodes[0]) && fy < size_t(fine.nodes[1]))
          z_total_[y * nx + x] = fine_windings[fy * size_t(fine.nodes[0]) + fx];
      }
  }

  // Adds the records of fine slab `slab` of `fine_plan`, family `family`. The bottom plane of a
  // slab after the first repeats the previous slab's top plane, so it is skipped.
  void add(const SlabPlan& fine_plan, int slab, Axis family, const RecordBatch& records) {
    const auto start = std::chrono::steady_clock::now();
    const int32_t begin = fine_plan.begin(slab);
    const int32_t nx = fine_.nodes[0], ny = fine_.nodes[1];
    const int32_t mask = (int32_t(1) << level_) - 1;
    const uint32_t stride = stride_;
    for (size_t i = 0; i < records.size(); ++i) {
      const LineRecord& r = records.records[i];
      const uint8_t* payload = records.payload.data() + i * stride;
      auto keep = [&](int s, Axis f, uint32_t line, Intercept value) {
        RecordBatch& batch = pending_[size_t(s)][size_t(f)];
        batch.records.push_back({line, value});
        if (stride) batch.payload.insert(batch.payload.end(), payload, payload + stride);
      };
      const Intercept coarse = coarsenIntercept(r.intercept, level_);
      if (family == Axis::kZ) {
        const int32_t x = int32_t(r.line % uint32_t(nx)), y = int32_t(r.line / uint32_t(nx));
        if ((x | y) & mask) continue;
        const int s = plan_.slabOfLayer(int32_t(interceptEdge(coarse)));
        keep(s, Axis::kZ, layout(s).zLine(x >> level_, y >> level_), coarse);
        continue;
      }
      const int32_t across = family == Axis::kX ? ny : nx;
      const int32_t a = int32_t(r.line % uint32_t(across));
      const int32_t z = begin + int32_t(r.line / uint32_t(across));
      if (slab > 0 && z == begin) continue;
      if ((a | z) & mask) continue;
      const int32_t cz = z >> level_;
      auto push = [&](int s) {
        const LineLayout l = layout(s);
        keep(s, family, family == Axis::kX ? l.xLine(a >> level_, cz) : l.yLine(a >> level_, cz), coarse);
      };
      const int s = plan_.slabOfLayer(std::min(cz, grid_.cells(2) - 1));
      push(s);
      if (s > 0 && cz == plan_.begin(s)) push(s - 1);
    }
    stats_.seconds += secondsSince(start);
  }

  // Seals and reconstructs every coarse slab complete once the fine planes up to
  // `fine_plane_done` (inclusive) have been added; `last` when no fine slab is left.
  Status emitComplete(int32_t fine_plane_done, bool last) {
    const auto start = std::chrono::steady_clock::now();
    for (; next_ < plan_.slabCount(); ++next_) {
      if (!last && (int64_t(plan_.end(next_)) << level_) > fine_plane_done) break;
      const LineLayout l = layout(next_);
      SlabTables tables;
      tables.begin = plan_.begin(next_);
      tables.end = plan_.end(next_);
      for (int f = 0; f < kAxisCount; ++f) {
        const uint32_t lines = l.lineCount(Axis(f));
        buildFamilyTable(lines, std::move(pending_[size_t(next_)][size_t(f)]), stride_, tables.family[f]);
        // The same sealing as MeshSlabSource::slab(), on this level's lines.
        if (f == int(Axis::kZ)) applyInsideRule(rule_, z_winding_, z_total_, tables.family[f]);
        else applyInsideRule(rule_, {}, {}, tables.family[f]);
        const FamilyTable& t = tables.family[f];
        const bool shares_top = f != int(Axis::kZ) && next_ + 1 < plan_.slabCount();
        const uint32_t plane_lines = uint32_t(f == 0 ? grid_.nodes[1] : grid_.nodes[0]);
        stats_.intercepts_kept += shares_top ? t.offsets[lines - plane_lines] : t.values.size();
      }
      MI_RETURN_IF_ERROR(reconstructor_.addSlab(tables));
    }
    stats_.reconstruct = reconstructor_.stats();
    stats_.seconds += secondsSince(start);
    return Status::ok();
  }

  const LodLevelStats& stats() const { return stats_; }

 private:
  LineLayout layout(int s) const { return LineLayout(grid_, plan_.begin(s), plan_.end(s)); }

  const GridSpec& fine_;
  const int level_;
  const GridSpec grid_;
  const SlabPlan plan_;
  const InsideRule rule_;
  const uint32_t stride_;
  std::vector<int32_t> z_total_, z_winding_;  // per coarse Z line: whole-line and carried winding
  SlabReconstructor reconstructor_;
  std::vector<std::array<RecordBatch, kAxisCount>> pending_;
  int next_ = 0;
  LodLevelStats stats_;
};

}  // namespace

GridSpec coarsenGrid(const GridSpec& fine, int level) {
  GridSpec g = fine;
  // Scaling by a power of two is exact, so snap() computes the same scale 2^frac_bits / h.
  g.cell_size = std::ldexp(fine.cell_size, level);
  for (int a = 0; a < 3; ++a) {
    const int32_t cells = fine.cells(a);
    g.nodes[a] = ((cells + (int32_t(1) << level) - 1) >> level) + 1;
  }
  g.frac_bits = fine.frac_bits + level;
  return g;
}

std::string lodOutputPath(const std::string& path, int level) {
  if (level == 0) return path;
  const std::string suffix = "_lod" + std::to_string(level);
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  const size_t name = slash == std::string::npos ? 0 : slash + 1;
  // A leading dot names a hidden file, not an extension.
  if (dot == std::string::npos || dot <= name) return path + suffix;
  return path.substr(0, dot) + suffix + path.substr(dot);
}

Status resamplePyramid(const MeshView& mesh, const GridSpec& fine, const SlabPlan& plan, SlabStore& store,
                       std::span<MeshSink* const> sinks, PyramidStats& stats, const CancelToken* cancel,
                       RunProgress* progress) {
  if (sinks.empty() || sinks.size() > size_t(kMaxLodLevels))
    return invalidArgument("a pyramid has 1 to " + std::to_string(kMaxLodLevels) + " levels, not " +
                           std::to_string(sinks.size()));
  stats.input_triangles = mesh.triangleCount();

  // The discretization pass of the fine grid; its records are then taken from the store
  // directly, before removal, instead of through MeshSlabSource::slab().
  const ProgressMeshView counted(mesh, progress);
  MeshSlabSource source(counted, fine, plan, store, InsideRule::kNonZero, cancel);
  auto start = std::chrono::steady_clock::now();
  beginStage(progress, RunStage::kDiscretize, mesh.triangleCount());
  MI_RETURN_IF_ERROR(source.discretize());
  stats.discretize_seconds = secondsSince(start);
  stats.intercepts_found = source.interceptsFound();

  const AttributeLayout& attributes = source.attributeLayout();
  if (!attributes.empty())
    for (MeshSink* sink : sinks) MI_RETURN_IF_ERROR(sink->setAttributeLayout(attributes));
  std::vector<std::unique_ptr<LevelBuilder>> levels;
  for (size_t l = 0; l < sinks.size(); ++l)
    levels.push_back(std::make_unique<LevelBuilder>(fine, int(l), plan.slabCount(), InsideRule::kNonZero,
                                                    source.zLineWindings(), attributes.stride(), *sinks[l], cancel));

  // Every level reconstructs as the slabs arrive: the stage's work is the slabs.
  beginStage(progress, RunStage::kReconstruct, uint64_t(plan.slabCount()));
  for (int s = 0; s < plan.slabCount(); ++s) {
    for (int f = 0; f < kAxisCount; ++f) {
      MI_RETURN_IF_ERROR(checkCancel(cancel));
      RecordBatch records;
      MI_RETURN_IF_ERROR(store.take(s, Axis(f), records));
      for (auto& level : levels) level->add(plan, s, Axis(f), records);
    }
    const bool last = s + 1 == plan.slabCount();
    for (auto& level : levels) MI_RETURN_IF_ERROR(level->emitComplete(plan.end(s), last));
    advanceStage(progress, 1);
  }
  stats.levels.clear();
  for (const auto& level : levels) stats.levels.push_back(level->stats());
  return Status::ok();
}

Status resamplePyramidInMemory(const MeshView& mesh, const GridOptions& options, int slab_count,
                               std::span<MeshSink* const> sinks, PyramidStats& stats, const CancelToken* cancel) {
  const auto start = std::chrono::steady_clock::now();
  GridSpec grid;
  MI_RETURN_IF_ERROR(scanGrid(mesh, options, grid, cancel));
  const double scan_seconds = secondsSince(start);
  const SlabPlan plan(grid, slab_count);
  MemorySlabStore store(plan.slabCount());
  MI_RETURN_IF_ERROR(resamplePyramid(mesh, grid, plan, store, sinks, stats, cancel));
  stats.scan_seconds = scan_seconds;
  return Status::ok();
}

}  // namespace mi
