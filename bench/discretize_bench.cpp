// Discretizer throughput (faces/s): the exact scan conversion of one triangle on one core, and
// the whole parallel pass (MeshSlabSource::discretize) routing records into a memory store.
#include <benchmark/benchmark.h>

#include <vector>

#include "bench_meshes.h"
#include "mi/discretize.h"
#include "mi/mesh_slab_source.h"
#include "mi/mesh_view.h"
#include "mi/slab_store.h"

namespace mi::bench {
namespace {

// Args: subdivisions of the sphere, cells of the grid.
void BM_DiscretizeTriangle(benchmark::State& state) {
  const IndexedMesh& mesh = sphere(int(state.range(0)));
  const GridSpec grid = gridAround(mesh, double(state.range(1)));
  std::vector<LineHit> hits;
  uint64_t intercepts = 0;
  for (auto _ : state) {
    for (const TriangleIndices& t : mesh.triangles) {
      hits.clear();
      discretizeTriangle(grid, Triangle{mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]}, hits);
      intercepts += hits.size();
    }
    benchmark::DoNotOptimize(hits.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations() * mesh.triangles.size()));
  state.counters["faces/s"] =
      benchmark::Counter(double(state.iterations() * mesh.triangles.size()), benchmark::Counter::kIsRate);
  state.counters["intercepts/face"] = double(intercepts) / double(state.iterations() * mesh.triangles.size());
}

void BM_DiscretizePass(benchmark::State& state) {
  const IndexedMesh& mesh = sphere(int(state.range(0)));
  const GridSpec grid = gridAround(mesh, double(state.range(1)));
  const IndexedMeshView view(mesh);
  const SlabPlan plan(grid, 1);
  for (auto _ : state) {
    MemorySlabStore store(1);
    MeshSlabSource source(view, grid, plan, store);
    if (!source.discretize().isOk()) state.SkipWithError("discretize failed");
  }
  state.counters["faces/s"] =
      benchmark::Counter(double(state.iterations() * mesh.triangles.size()), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_DiscretizeTriangle)->Args({8, 100000})->Args({8, 10000000})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DiscretizePass)->Args({8, 100000})->Args({8, 10000000})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace mi::bench

BENCHMARK_MAIN();
