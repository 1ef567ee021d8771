// Cancellation (cancel.h): every stage of every mode returns kCancelled once its token is
// requested, and a run cancelled part-way stops promptly. The signal side is tested through
// the binary (tests/e2e/interrupt_cli_test.cpp).
#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "mi/hole_closer.h"
#include "mi/lod.h"
#include "mi/mesh_slab_source.h"
#include "mi/pipeline.h"
#include "mi/simplify.h"
#include "mi/sources/expression.h"
#include "mi/sources/implicit_source.h"
#include "mi/sources/primitive_source.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

// A token already requested: the stage must stop at its first check.
struct Requested : CancelToken {
  Requested() { request(); }
};

struct SphereRun {
  IndexedMesh mesh = test::icosphere({0, 0, 0}, 1, 4);
  IndexedMeshView view{mesh};
  GridSpec grid;
  SphereRun() {
    EXPECT_TRUE(scanGrid(view, GridOptions{.sizing = GridOptions::Sizing::kResolution, .value = 40}, grid).isOk());
  }
};

TEST(Cancel, NullAndUnrequestedTokensNeverCancel) {
  EXPECT_TRUE(checkCancel(nullptr).isOk());
  CancelToken t;
  EXPECT_TRUE(checkCancel(&t).isOk());
  t.request();
  EXPECT_EQ(checkCancel(&t).code(), StatusCode::kCancelled);
}

TEST(Cancel, ScanDiscretizeSealAndReconstructStop) {
  SphereRun s;
  const Requested cancel;
  Aabb bounds;
  EXPECT_EQ(scanBounds(s.view, bounds, &cancel).code(), StatusCode::kCancelled);

  const SlabPlan plan(s.grid, 3);
  MemorySlabStore store(plan.slabCount());
  MeshSlabSource discretizing(s.view, s.grid, plan, store, InsideRule::kNonZero, &cancel);
  EXPECT_EQ(discretizing.discretize().code(), StatusCode::kCancelled);

  // Seal and reconstruct, on a source discretized without the token.
  MemorySlabStore full(plan.slabCount());
  MeshSlabSource uncancelled(s.view, s.grid, plan, full);
  ASSERT_TRUE(uncancelled.discretize().isOk());
  MeshSlabSource sealing(s.view, s.grid, plan, full, InsideRule::kNonZero, &cancel);
  SlabTables tables;
  EXPECT_EQ(sealing.slab(0, tables).code(), StatusCode::kCancelled);
  ASSERT_TRUE(uncancelled.slab(0, tables).isOk());
  MemoryMeshSink sink;
  SlabReconstructor reconstructor(s.grid, sink, ReconstructOptions{.close_holes = true, .cancel = &cancel});
  EXPECT_EQ(reconstructor.addSlab(tables).code(), StatusCode::kCancelled);
  EXPECT_TRUE(sink.mesh.triangles.empty());

  MemorySlabStore again(plan.slabCount());
  ResampleStats stats;
  EXPECT_EQ(resample(s.view, s.grid, plan, again, sink, stats, InsideRule::kNonZero, &cancel).code(),
            StatusCode::kCancelled);
}

TEST(Cancel, HoleClosingStops) {
  // One open triangle: three pending boundary edges, one loop to close.
  HoleCloser closer;
  const Vec3d p[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (uint32_t k = 0; k < 3; ++k)
    closer.addFaceEdge(k, (k + 1) % 3, [&] { return std::pair(BoundaryEnd{p[k]}, BoundaryEnd{p[(k + 1) % 3]}); });
  MemoryMeshSink sink;
  for (const Vec3d& v : p) ASSERT_TRUE(sink.addVertex(v).isOk());
  HoleStats stats;
  const Requested cancel;
  EXPECT_EQ(closer.close(sink, stats, &cancel).code(), StatusCode::kCancelled);
  EXPECT_EQ(stats.loops, 0u);
}

TEST(Cancel, PyramidPrimitiveImplicitAndSimplifyStop) {
  SphereRun s;
  const Requested cancel;
  MemoryMeshSink level0, level1;
  MeshSink* sinks[] = {&level0, &level1};
  PyramidStats pyramid;
  EXPECT_EQ(resamplePyramidInMemory(s.view, GridOptions{.sizing = GridOptions::Sizing::kResolution, .value = 40}, 2,
                                    sinks, pyramid, &cancel)
                .code(),
            StatusCode::kCancelled);

  const SlabPlan plan(s.grid, 2);
  SlabTables tables;
  PrimitiveSource sphere(Primitive::sphere({0, 0, 0}, 0.8), s.grid, plan, &cancel);
  EXPECT_EQ(sphere.slab(0, tables).code(), StatusCode::kCancelled);
  Expression field;
  ASSERT_TRUE(Expression::parse("x*x + y*y + z*z - 0.5", field).isOk());
  ImplicitSource implicit(field, Affine(), s.grid, plan, ImplicitOptions{.cancel = &cancel});
  EXPECT_EQ(implicit.slab(0, tables).code(), StatusCode::kCancelled);

  IndexedMesh simplified;
  SimplifyReport report;
  EXPECT_EQ(simplifyMesh(s.mesh, 100, simplified, report, &cancel).code(), StatusCode::kCancelled);
}

// CPU seconds of the whole process (all threads): on a shared machine the wall time after a
// request mostly measures the load, the work done after it is what the stages control.
double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

TEST(Cancel, RequestDuringARunStopsItWithinABatch) {
  // A fine grid over a primitive takes seconds; cancelled after 50 ms it must stop with well
  // under a second of work (all threads) done after the request.
  GridSpec grid;
  Aabb box;
  box.add(Vec3d{-1, -1, -1});
  box.add(Vec3d{1, 1, 1});
  ASSERT_TRUE(makeGrid(box, GridOptions{.sizing = GridOptions::Sizing::kResolution, .value = 1500}, grid).isOk());
  const SlabPlan plan(grid, 64);
  CancelToken cancel;
  PrimitiveSource sphere(Primitive::sphere({0, 0, 0}, 0.9), grid, plan, &cancel);
  MemoryMeshSink sink;
  ReconstructStats stats;
  StageSeconds seconds;
  std::atomic<double> requested_at{0};
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    requested_at = processCpuSeconds();
    cancel.request();
  });
  const Status status = reconstructSlabs(sphere, grid, plan, sink, stats, seconds, &cancel);
  const double after = processCpuSeconds();
  canceller.join();
  EXPECT_EQ(status.code(), StatusCode::kCancelled);
  EXPECT_LT(after - requested_at, 1.0) << "CPU seconds spent after the request";
}

}  // namespace
}  // namespace mi
