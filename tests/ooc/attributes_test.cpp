// Vertex attributes through the pipeline: read, interpolated at every intercept, carried through
// sorting, removal, spill files, slabs and booleans, and written with their names and types.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "mi/intercept_table.h"
#include "mi/lod.h"
#include "mi/mesh_slab_source.h"
#include "mi/ooc/budget_resample.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/spill_file.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/parallel.h"
#include "mi/pipeline.h"
#include "mi/sources/boolean_source.h"
#include "support/mesh_checks.h"
#include "support/resample_run.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::ooc {
namespace {

GridOptions cells(double n) {
  GridOptions o;
  o.value = n;
  return o;
}

// A smooth colour field, inside [0, 255] per channel for |z| < 1.15.
std::array<double, 3> colourAt(const Vec3d& p) {
  return {127.5 + 120 * std::sin(1.5 * p.x), 127.5 + 120 * std::cos(1.3 * p.y), 127.5 + 110 * p.z};
}

// Adds uchar red, green, blue from colourAt (rounded) to every vertex.
IndexedMesh coloured(IndexedMesh mesh) {
  for (const char* c : {"red", "green", "blue"}) mesh.attributes.layout.add(c, AttributeType::kUint8);
  for (const Vec3d& p : mesh.positions)
    for (double c : colourAt(p)) mesh.attributes.values.push_back(uint8_t(std::lround(c)));
  return mesh;
}

// Largest difference, in colour units, between a vertex's colour and colourAt its position.
double worstColourError(const IndexedMesh& mesh) {
  double worst = 0;
  const auto& props = mesh.attributes.layout.properties();
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const auto expected = colourAt(mesh.positions[v]);
    for (int c = 0; c < 3; ++c)
      worst =
          std::max(worst, std::abs(attributeValue(props[size_t(c)], mesh.attributes.vertex(v)) - expected[size_t(c)]));
  }
  return worst;
}

IndexedMesh resampleInRam(const IndexedMesh& input, double n, int slabs) {
  return test::resampleCells(input, n, slabs).mesh;
}

TEST(Attributes, ColoursFollowTheSurfaceAndDoNotDependOnSlabsOrThreads) {
  const IndexedMesh input = coloured(test::shuffleFaces(test::icosphere({0.1, -0.05, 0.02}, 1.0, 4), 3));
  const IndexedMesh out = resampleInRam(input, 1e5, 1);
  test::expectWatertightManifoldOriented(out);
  ASSERT_TRUE(out.attributes.layout == input.attributes.layout);
  ASSERT_EQ(out.attributes.values.size(), out.positions.size() * 3);
  EXPECT_LE(worstColourError(out), 2.0);
  test::expectIdenticalMeshes(resampleInRam(input, 1e5, 7), out);
  const ThreadLimit one(1);
  test::expectIdenticalMeshes(resampleInRam(input, 1e5, 3), out);
}

TEST(Attributes, PyramidLevelsCarryTheSameAttributesAsSeparateRuns) {
  const IndexedMesh input = coloured(test::icosphere({0.02, 0.01, -0.03}, 1.0, 4));
  const IndexedMeshView view(input);
  MemoryMeshSink sinks[2];
  MeshSink* sink_ptrs[2] = {&sinks[0], &sinks[1]};
  PyramidStats stats;
  ASSERT_TRUE(resamplePyramidInMemory(view, cells(1e5), 3, sink_ptrs, stats).isOk());
  for (int level = 0; level < 2; ++level) {
    const GridSpec grid = coarsenGrid(stats.levels[0].grid, level);
    const SlabPlan plan(grid, 3);
    MemorySlabStore store(plan.slabCount());
    MemoryMeshSink separate;
    ResampleStats separate_stats;
    ASSERT_TRUE(resample(view, grid, plan, store, separate, separate_stats).isOk());
    test::expectIdenticalMeshes(sinks[level].mesh, separate.mesh);
    EXPECT_LE(worstColourError(sinks[level].mesh), 2.0);
  }
}

TEST(Attributes, SpilledRecordsCarryTheirAttributesByteForByte) {
  const IndexedMesh input = coloured(test::shuffleFaces(test::icosphere({0, 0, 0}, 1.0, 4), 5));
  const IndexedMesh memory = resampleInRam(input, 3e5, 1);
  const IndexedMeshView view(input);
  GridSpec grid;
  ASSERT_TRUE(scanGrid(view, cells(3e5), grid).isOk());
  const SlabPlan plan(grid, 9);
  std::unique_ptr<SpillManager> manager;
  const std::string tmp = test::tempDir();
  ASSERT_TRUE(SpillManager::create(tmp, 0, manager).isOk());
  MemoryMeshSink sink;
  {
    SpillSlabStore store(grid, plan, *manager, 64 << 10, input.attributes.layout.stride());
    ResampleStats stats;
    ASSERT_TRUE(resample(view, grid, plan, store, sink, stats).isOk());
    EXPECT_GT(store.stats().records_spilled, 0u);
  }
  test::expectIdenticalMeshes(sink.mesh, memory);
  EXPECT_LE(worstColourError(sink.mesh), 2.0);
  EXPECT_TRUE(std::filesystem::is_empty(manager->directory()));
}

TEST(Attributes, SpillFramesRoundTripAttributesAndRejectDamage) {
  const SpillKey key{2, Axis::kX, 300, 5};
  std::mt19937 rng(11);
  std::vector<LineRecord> records(5000);
  std::vector<uint8_t> payload(records.size() * key.stride);
  for (size_t i = 0; i < records.size(); ++i) {
    records[i] = {uint32_t(rng() % key.line_count), makeIntercept(rng() % 300, rng() % kInterceptFracOne, rng() & 1)};
    // The payload names its record, so the pairing can be checked after the sort.
    std::memcpy(payload.data() + i * key.stride, &records[i].intercept, 4);
    payload[i * key.stride + 4] = uint8_t(records[i].line);
  }
  auto sorted_records = records;
  auto sorted_payload = payload;
  SpillFrameEncoder encoder;
  std::string frame;
  ASSERT_TRUE(encoder.encode(key, sorted_records, sorted_payload, frame).isOk());
  std::vector<LineRecord> out;
  std::vector<uint8_t> out_payload;
  ASSERT_TRUE(decodeSpillFile("t", frame, key, records.size(), out, &out_payload).isOk());
  ASSERT_EQ(out.size(), records.size());
  ASSERT_EQ(out_payload.size(), payload.size());
  for (size_t i = 0; i < out.size(); ++i) {
    uint32_t low;
    std::memcpy(&low, out_payload.data() + i * key.stride, 4);
    ASSERT_EQ(low, uint32_t(out[i].intercept));
    ASSERT_EQ(out_payload[i * key.stride + 4], uint8_t(out[i].line));
  }
  // Another stride, a flipped byte, a cut frame: all corruption.
  SpillKey other = key;
  other.stride = 4;
  out.clear();
  out_payload.clear();
  EXPECT_EQ(decodeSpillFile("t", frame, other, records.size(), out, &out_payload).code(), StatusCode::kCorruption);
  std::string bad = frame;
  bad[bad.size() / 2] ^= 0x10;
  EXPECT_EQ(decodeSpillFile("t", bad, key, records.size(), out, &out_payload).code(), StatusCode::kCorruption);
  EXPECT_EQ(decodeSpillFile("t", frame.substr(0, frame.size() - 3), key, records.size(), out, &out_payload).code(),
            StatusCode::kCorruption);
}

TEST(Attributes, FileRunUnderABudgetMatchesTheInMemoryRun) {
  const IndexedMesh input = coloured(test::icosphere({0, 0, 0}, 1.0, 4));
  const std::string dir = test::tempDir();
  const std::string path = dir + "/coloured.ply";
  ASSERT_TRUE(writeMesh(path, input, OutputFormat::kPlyBinary).isOk());
  // The float file rounds the positions: compare against the in-RAM run of what it holds.
  IndexedMesh read;
  ASSERT_TRUE(readMesh(path, read).isOk());
  ASSERT_TRUE(read.attributes.layout == input.attributes.layout);
  EXPECT_EQ(read.attributes.values, input.attributes.values);
  const IndexedMesh memory = resampleInRam(read, 2e5, 1);
  for (int slabs : {0, 6}) {
    MemoryMeshSink sink;
    BudgetOptions options;
    options.max_ram_bytes = uint64_t(256) << 20;
    options.tmp_dir = dir;
    options.slabs = slabs;
    BudgetStats stats;
    ASSERT_TRUE(resampleFileWithinBudget(path, cells(2e5), options, sink, stats).isOk());
    EXPECT_EQ(stats.attributes.stride(), 3u);
    test::expectIdenticalMeshes(sink.mesh, memory);
  }
}

TEST(Attributes, NormalsAreInterpolatedAndRenormalized) {
  IndexedMesh input = test::icosphere({0, 0, 0}, 1.0, 3);
  for (const char* c : {"nx", "ny", "nz"}) input.attributes.layout.add(c, AttributeType::kFloat32);
  for (const Vec3d& p : input.positions) {
    const float n[3] = {float(p.x), float(p.y), float(p.z)};
    const auto* bytes = reinterpret_cast<const uint8_t*>(n);
    input.attributes.values.insert(input.attributes.values.end(), bytes, bytes + sizeof n);
  }
  const IndexedMesh out = resampleInRam(input, 5e4, 2);
  const auto& props = out.attributes.layout.properties();
  ASSERT_EQ(props.size(), 3u);
  ASSERT_EQ(out.attributes.layout.normal(2), 2);
  for (size_t v = 0; v < out.positions.size(); ++v) {
    const Vec3d n{attributeValue(props[0], out.attributes.vertex(v)),
                  attributeValue(props[1], out.attributes.vertex(v)),
                  attributeValue(props[2], out.attributes.vertex(v))};
    ASSERT_NEAR(length(n), 1.0, 1e-6) << "vertex " << v;
    // On the unit sphere the normal is the position; flat facets of the input bend it a little.
    const Vec3d p = out.positions[v] * (1.0 / length(out.positions[v]));
    ASSERT_GT(dot(n, p), 0.999) << "vertex " << v;
  }
}

TEST(Attributes, ScalarPropertiesOfAnyTypeAreInterpolated) {
  // A linear field is reproduced exactly by interpolation on the (flat) triangles.
  IndexedMesh input = test::torus({0, 0, 0}, 1.0, 0.4, 48, 24);
  input.attributes.layout.add("quality", AttributeType::kFloat64);
  input.attributes.layout.add("confidence", AttributeType::kInt16);
  input.attributes.layout.add("intensity", AttributeType::kFloat32);
  auto quality = [](const Vec3d& p) { return 3 * p.x - 2 * p.y + 10 * p.z; };
  for (const Vec3d& p : input.positions) {
    std::vector<uint8_t> v(input.attributes.layout.stride());
    const auto& props = input.attributes.layout.properties();
    storeAttributeValue(props[0], quality(p), v.data());
    storeAttributeValue(props[1], 1000 * p.z, v.data());
    storeAttributeValue(props[2], 0.25, v.data());
    input.attributes.values.insert(input.attributes.values.end(), v.begin(), v.end());
  }
  const IndexedMesh out = resampleInRam(input, 1e5, 3);
  test::expectWatertightManifoldOriented(out);
  const auto& props = out.attributes.layout.properties();
  for (size_t v = 0; v < out.positions.size(); ++v) {
    const uint8_t* a = out.attributes.vertex(v);
    ASSERT_NEAR(attributeValue(props[0], a), quality(out.positions[v]), 1e-6);
    // Rounding of the input and of the output: at most one unit off the linear field.
    ASSERT_NEAR(attributeValue(props[1], a), 1000 * out.positions[v].z, 1.0 + 1e-6);
    ASSERT_EQ(attributeValue(props[2], a), 0.25);
  }
}

TEST(Attributes, ObjVertexColoursAreRead) {
  const std::string path = test::tempDir() + "/coloured.obj";
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 3);
  std::string text;
  for (const Vec3d& p : sphere.positions) {
    const auto c = colourAt(p);
    text += "v " + std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + " " +
            std::to_string(c[0] / 255) + " " + std::to_string(c[1] / 255) + " " + std::to_string(c[2] / 255) + "\n";
  }
  for (const TriangleIndices& t : sphere.triangles)
    text += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  FILE* f = std::fopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
  IndexedMesh input;
  ASSERT_TRUE(readMesh(path, input).isOk());
  ASSERT_EQ(input.attributes.layout.properties().size(), 3u);
  EXPECT_EQ(input.attributes.layout.properties()[0].name, "red");
  EXPECT_EQ(input.attributes.layout.properties()[0].type, AttributeType::kFloat32);
  const IndexedMesh out = resampleInRam(input, 5e4, 1);
  const auto& props = out.attributes.layout.properties();
  for (size_t v = 0; v < out.positions.size(); ++v) {
    const auto expected = colourAt(out.positions[v]);
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(255 * attributeValue(props[size_t(c)], out.attributes.vertex(v)), expected[size_t(c)], 2.0);
  }
}

TEST(Attributes, PlyOutputKeepsNamesAndTypesAndReadsBack) {
  IndexedMesh input = coloured(test::icosphere({0, 0, 0}, 1.0, 3));
  const IndexedMesh out = resampleInRam(input, 3e4, 1);
  const std::string dir = test::tempDir();
  for (OutputFormat format : {OutputFormat::kPlyBinary, OutputFormat::kPlyAscii}) {
    const std::string path = dir + "/out.ply";
    ASSERT_TRUE(writeMesh(path, out, format).isOk());
    IndexedMesh back;
    ASSERT_TRUE(readMesh(path, back).isOk());
    ASSERT_TRUE(back.attributes.layout == input.attributes.layout);
    EXPECT_EQ(back.attributes.values, out.attributes.values);
  }
}

TEST(Attributes, SelectionKeepsTheNamedPropertiesAndRejectsUnknownOnes) {
  VertexAttributes a = coloured(test::icosphere({0, 0, 0}, 1.0, 1)).attributes;
  AttributeSelection selection;
  ASSERT_TRUE(AttributeSelection::parse("blue,red", selection).isOk());
  VertexAttributes kept = a;
  ASSERT_TRUE(selectAttributes(selection, "in.ply", kept).isOk());
  ASSERT_EQ(kept.layout.properties().size(), 2u);
  EXPECT_EQ(kept.layout.properties()[0].name, "red");  // input order
  for (size_t v = 0; v < kept.values.size() / 2; ++v) {
    EXPECT_EQ(kept.values[2 * v], a.values[3 * v]);
    EXPECT_EQ(kept.values[2 * v + 1], a.values[3 * v + 2]);
  }
  ASSERT_TRUE(AttributeSelection::parse("none", selection).isOk());
  kept = a;
  ASSERT_TRUE(selectAttributes(selection, "in.ply", kept).isOk());
  EXPECT_TRUE(kept.empty());
  ASSERT_TRUE(AttributeSelection::parse("red,quality", selection).isOk());
  kept = a;
  const Status unknown = selectAttributes(selection, "in.ply", kept);
  EXPECT_EQ(unknown.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.message().find("in.ply"), std::string::npos);
  EXPECT_NE(unknown.message().find("quality"), std::string::npos);
  EXPECT_FALSE(AttributeSelection::parse("red,,blue", selection).isOk());
}

TEST(Attributes, EqualInterceptsAreOrderedByTheirAttributesWhateverTheirArrival) {
  // Two surface points within 2^-31 cells share one packed intercept: with different colours
  // the survivor of removal must not depend on which record came first.
  const Intercept a = makeIntercept(4, 1000, true), b = makeIntercept(4, 1000, true);
  const Intercept leave = makeIntercept(4, 2000, false);
  auto build = [&](bool swapped) {
    RecordBatch batch;
    batch.records = {{0, swapped ? b : a}, {0, leave}, {0, swapped ? a : b}};
    batch.payload = swapped ? std::vector<uint8_t>{9, 5, 1} : std::vector<uint8_t>{1, 5, 9};
    FamilyTable t;
    buildFamilyTable(1, std::move(batch), 1, t);
    return t;
  };
  const FamilyTable first = build(false), second = build(true);
  EXPECT_EQ(first.values, second.values);
  EXPECT_EQ(first.payload, second.payload);
  // Entering, entering, leaving on one edge: the pair cancels and the lower payload survives.
  ASSERT_EQ(first.values.size(), 1u);
  EXPECT_EQ(first.payload, std::vector<uint8_t>{1});
}

TEST(Attributes, BooleanTakesTheAttributesOfTheSurfaceEachVertexLiesOn) {
  auto paint = [](IndexedMesh m, uint8_t red, bool with_quality) {
    m.attributes.layout.add("red", AttributeType::kUint8);
    if (with_quality) m.attributes.layout.add("quality", AttributeType::kFloat32);
    for (size_t v = 0; v < m.positions.size(); ++v) {
      std::vector<uint8_t> bytes(m.attributes.layout.stride());
      storeAttributeValue(m.attributes.layout.properties()[0], red, bytes.data());
      if (with_quality) storeAttributeValue(m.attributes.layout.properties()[1], 0.5, bytes.data());
      m.attributes.values.insert(m.attributes.values.end(), bytes.begin(), bytes.end());
    }
    return m;
  };
  const Vec3d ca{-0.4, 0, 0}, cb{0.4, 0.05, 0.03};
  const IndexedMesh a = paint(test::icosphere(ca, 1.0, 4), 200, true);
  const IndexedMesh b = paint(test::icosphere(cb, 1.0, 4), 40, false);
  Aabb bounds;
  bounds.add(a.bounds());
  bounds.add(b.bounds());
  GridSpec grid;
  ASSERT_TRUE(makeGrid(bounds, cells(1e5), grid).isOk());
  const SlabPlan plan(grid, 3);
  const IndexedMeshView va(a), vb(b);
  for (BoolOp op : {BoolOp::kUnion, BoolOp::kDifference}) {
    MemorySlabStore sa(plan.slabCount()), sb(plan.slabCount());
    MeshSlabSource ra(va, grid, plan, sa), rb(vb, grid, plan, sb);
    ASSERT_TRUE(ra.discretize().isOk());
    ASSERT_TRUE(rb.discretize().isOk());
    BooleanSource result(op, {&ra, &rb});
    MemoryMeshSink sink;
    ReconstructStats r;
    StageSeconds seconds;
    ASSERT_TRUE(reconstructSlabs(result, grid, plan, sink, r, seconds).isOk());
    const IndexedMesh& out = sink.mesh;
    test::expectWatertightManifoldOriented(out);
    // Merged by name: red from both, quality from A (0 on B's surface).
    const auto& props = out.attributes.layout.properties();
    ASSERT_EQ(props.size(), 2u);
    size_t on_a = 0, on_b = 0;
    for (size_t v = 0; v < out.positions.size(); ++v) {
      const double da = std::abs(length(out.positions[v] - ca) - 1.0),
                   db = std::abs(length(out.positions[v] - cb) - 1.0);
      if (std::abs(da - db) < 0.01) continue;  // on the intersection curve, either is right
      const bool near_a = da < db;
      on_a += near_a;
      on_b += !near_a;
      ASSERT_EQ(attributeValue(props[0], out.attributes.vertex(v)), near_a ? 200 : 40) << "vertex " << v;
      ASSERT_EQ(attributeValue(props[1], out.attributes.vertex(v)), near_a ? 0.5 : 0.0) << "vertex " << v;
    }
    EXPECT_GT(on_a, 100u);
    EXPECT_GT(on_b, 100u);
  }
}

}  // namespace
}  // namespace mi::ooc
