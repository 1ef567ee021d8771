// Spill throughput: intercept records (16 B each in RAM) encoded into spill frames, written to
// a file and read back, in MB/s of records, and the bytes each intercept takes on disk.
// The records are those of a real discretization (a sphere at 10M cells), one family, since
// the encoding's gain comes from their structure.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "bench_meshes.h"
#include "mi/mesh_slab_source.h"
#include "mi/mesh_view.h"
#include "mi/ooc/spill_file.h"
#include "mi/slab_store.h"

namespace mi::bench {
namespace {

// Records per frame: the spill store flushes buffers of this order.
constexpr size_t kFrameRecords = size_t(1) << 18;

struct Records {
  std::vector<LineRecord> records;
  ooc::SpillKey key;
};

const Records& xRecords() {
  static const Records r = [] {
    Records out;
    const IndexedMesh& mesh = sphere(8);
    const GridSpec grid = gridAround(mesh, 1e7);
    const IndexedMeshView view(mesh);
    const SlabPlan plan(grid, 1);
    MemorySlabStore store(1);
    MeshSlabSource source(view, grid, plan, store);
    (void)source.discretize();
    RecordBatch batch;
    (void)store.take(0, Axis::kX, batch);
    out.records = std::move(batch.records);
    out.key = {0, Axis::kX, LineLayout(grid, 0, grid.cells(2)).lineCount(Axis::kX)};
    return out;
  }();
  return r;
}

// Encodes every record into frames; returns the spill file's bytes.
std::string encodeAll(ooc::SpillFrameEncoder& encoder, const Records& r, std::vector<LineRecord>& scratch) {
  std::string file, frame;
  for (size_t i = 0; i < r.records.size(); i += kFrameRecords) {
    const size_t n = std::min(kFrameRecords, r.records.size() - i);
    scratch.assign(r.records.begin() + long(i), r.records.begin() + long(i + n));
    if (!encoder.encode(r.key, scratch, frame).isOk()) return {};
    file += frame;
  }
  return file;
}

void setCounters(benchmark::State& state, const Records& r, size_t file_bytes) {
  const double raw = double(r.records.size() * sizeof(LineRecord));
  state.counters["MB/s"] = benchmark::Counter(raw * double(state.iterations()) / 1e6, benchmark::Counter::kIsRate);
  state.counters["bytes/intercept"] = double(file_bytes) / double(r.records.size());
  state.counters["ratio"] = raw / double(file_bytes);
}

void BM_SpillEncode(benchmark::State& state) {
  const Records& r = xRecords();
  ooc::SpillFrameEncoder encoder(int(state.range(0)));
  std::vector<LineRecord> scratch;
  size_t bytes = 0;
  for (auto _ : state) bytes = encodeAll(encoder, r, scratch).size();
  setCounters(state, r, bytes);
}

void BM_SpillDecode(benchmark::State& state) {
  const Records& r = xRecords();
  ooc::SpillFrameEncoder encoder(int(state.range(0)));
  std::vector<LineRecord> scratch, out;
  const std::string file = encodeAll(encoder, r, scratch);
  for (auto _ : state) {
    out.clear();
    if (!ooc::decodeSpillFile("bench", file, r.key, r.records.size(), out).isOk()) state.SkipWithError("decode");
  }
  setCounters(state, r, file.size());
}

// Encode, append to a file in $TMPDIR (page cache: the disk is not the bottleneck measured),
// read back, decode: one record's whole trip through the spill store.
void BM_SpillRoundTrip(benchmark::State& state) {
  const Records& r = xRecords();
  ooc::SpillFrameEncoder encoder(int(state.range(0)));
  std::vector<LineRecord> scratch, out;
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/mimesh-spill-bench-" + std::to_string(getpid());
  size_t bytes = 0;
  for (auto _ : state) {
    std::remove(path.c_str());
    const std::string file = encodeAll(encoder, r, scratch);
    bytes = file.size();
    std::string back;
    out.clear();
    if (!ooc::appendToFile(path, file).isOk() || !ooc::readWholeFile(path, back).isOk() ||
        !ooc::decodeSpillFile(path, back, r.key, r.records.size(), out).isOk())
      state.SkipWithError("round trip");
  }
  std::remove(path.c_str());
  setCounters(state, r, bytes);
}

BENCHMARK(BM_SpillEncode)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SpillDecode)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SpillRoundTrip)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mi::bench

BENCHMARK_MAIN();
