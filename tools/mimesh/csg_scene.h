// CSG scenes for `mimesh csg`: a JSON tree of primitives, implicit expressions and mesh files,
// each with its own transform, combined by boolean operator nodes. The format is documented
// in docs/csg.md; the example docs/examples/csg_bracket.json uses every node kind.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mi/grid.h"
#include "mi/mesh_view.h"
#include "mi/ooc/run_planner.h"
#include "mi/slab.h"
#include "mi/slab_source.h"
#include "mi/sources/csg_tree.h"

namespace mi::cli {

class CsgScene {
 public:
  /// Parses the scene file and reads every mesh it names (paths relative to the scene's
  /// folder). Fails with kParseError naming the file and the JSON pointer of the bad node
  /// (or the byte offset of a JSON syntax error), kIoError/kParseError from the mesh readers.
  /// The meshes keep the vertex attributes `attributes` selects, their normals transformed
  /// with them. The meshes may take `max_mesh_bytes` in all (kBudgetExceeded beyond, as soon
  /// as a read passes it: ooc::readMesh).
  static Status load(const std::string& path, const AttributeSelection& attributes, uint64_t max_mesh_bytes,
                     CsgScene& out);

  /// World bounds of the root. kInvalidArgument when the root is unbounded (an implicit
  /// surface that no intersection or difference bounds).
  Status bounds(Aabb& out) const;
  /// Grid sizing given in the file ("grid" object), if any.
  const std::optional<GridOptions>& gridOptions() const { return grid_options_; }
  size_t meshTriangles() const;
  /// What the RAM planner charges (ooc/run_planner.h): a view of every mesh leaf (owned by
  /// `views`), the world bounds of the other leaves, and the node count.
  void planningLeaves(std::vector<std::unique_ptr<IndexedMeshView>>& views, ooc::SceneLeaves& out) const;
  /// Bytes the meshes of the scene hold.
  uint64_t meshBytes() const;
  /// The mesh files the scene reads, as opened (an output must not replace one).
  const std::vector<std::string>& meshFiles() const { return mesh_files_; }

  /// Builds the source tree on `grid` and `plan` (which must outlive the scene) and
  /// discretizes the mesh nodes. The scene owns every source; `root` points into it. Every
  /// source stops with kCancelled once `cancel` (may be null; must outlive the scene) is requested.
  Status build(const GridSpec& grid, const SlabPlan& plan, const CancelToken* cancel, SlabSource*& root);

 private:
  std::string path_;
  CsgNode root_;
  std::optional<GridOptions> grid_options_;
  std::vector<std::string> mesh_files_;
  std::unique_ptr<CsgSources> sources_;
};

}  // namespace mi::cli
