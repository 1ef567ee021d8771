// Reconstruction throughput (cells/s of the grid): SlabReconstructor::addSlab on the sealed
// tables of one slab, output counted and dropped, so only the virtual-cell walk is measured.
#include <benchmark/benchmark.h>

#include "bench_meshes.h"
#include "mi/mesh_slab_source.h"
#include "mi/mesh_view.h"
#include "mi/reconstruct.h"
#include "mi/slab_store.h"

namespace mi::bench {
namespace {

class CountingSink final : public MeshSink {
 public:
  Status addVertex(const Vec3d&) override {
    ++vertices;
    return Status::ok();
  }
  Status addTriangle(uint32_t, uint32_t, uint32_t) override {
    ++triangles;
    return Status::ok();
  }
  uint64_t vertices = 0, triangles = 0;
};

// Args: subdivisions of the sphere, cells of the grid.
void BM_ReconstructSlab(benchmark::State& state) {
  const IndexedMesh& mesh = sphere(int(state.range(0)));
  const GridSpec grid = gridAround(mesh, double(state.range(1)));
  const IndexedMeshView view(mesh);
  const SlabPlan plan(grid, 1);
  MemorySlabStore store(1);
  MeshSlabSource source(view, grid, plan, store);
  SlabTables tables;
  if (!source.discretize().isOk() || !source.slab(0, tables).isOk()) {
    state.SkipWithError("discretize failed");
    return;
  }
  uint64_t triangles = 0;
  for (auto _ : state) {
    CountingSink sink;
    SlabReconstructor reconstructor(grid, sink, ReconstructOptions{.close_holes = false});
    if (!reconstructor.addSlab(tables).isOk()) state.SkipWithError("reconstruct failed");
    triangles = sink.triangles;
  }
  state.counters["cells/s"] =
      benchmark::Counter(double(grid.cellCount()) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles/s"] =
      benchmark::Counter(double(triangles) * double(state.iterations()), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_ReconstructSlab)
    ->Args({8, 100000})
    ->Args({8, 1000000})
    ->Args({8, 10000000})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mi::bench

BENCHMARK_MAIN();
