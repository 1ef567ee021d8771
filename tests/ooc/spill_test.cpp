// Spill files and the spill store: round trips, corruption detection, full and unwritable
// disks, and spilled runs byte-identical to the in-memory run.
#include <gtest/gtest.h>
#include <link.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>
#include <zstd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "mi/ooc/budget_resample.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/spill_file.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/pipeline.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::ooc {
namespace {

std::vector<LineRecord> randomRecords(size_t n, uint32_t lines, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<LineRecord> r(n);
  for (auto& x : r)
    x = {uint32_t(rng() % lines), makeIntercept(rng() % 300, rng() % (kInterceptFracOne + 1), rng() & 1)};
  return r;
}

bool sameMultiset(std::vector<LineRecord> a, std::vector<LineRecord> b) {
  auto less = [](const LineRecord& p, const LineRecord& q) {
    return p.line != q.line ? p.line < q.line : p.intercept < q.intercept;
  };
  std::sort(a.begin(), a.end(), less);
  std::sort(b.begin(), b.end(), less);
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](auto& p, auto& q) {
           return p.line == q.line && p.intercept == q.intercept;
         });
}

TEST(SpillFile, RoundTripsTwoFramesLosslessly) {
  const SpillKey key{3, Axis::kY, 5000};
  const auto a = randomRecords(20000, 5000, 1), b = randomRecords(7, 5000, 2);
  SpillFrameEncoder encoder;
  std::string file, frame;
  auto a_copy = a, b_copy = b;
  ASSERT_TRUE(encoder.encode(key, a_copy, frame).isOk());
  file += frame;
  ASSERT_TRUE(encoder.encode(key, b_copy, frame).isOk());
  file += frame;
  std::vector<LineRecord> out;
  ASSERT_TRUE(decodeSpillFile("t", file, key, a.size() + b.size(), out).isOk());
  auto all = a;
  all.insert(all.end(), b.begin(), b.end());
  EXPECT_TRUE(sameMultiset(out, all));
}

// The header of a frame written on this machine, read byte by byte against the table of
// docs/spill_format.md: every integer little-endian, whatever the host's order.
TEST(SpillFile, FrameHeaderHasTheDocumentedLittleEndianLayout) {
  const SpillKey key{0x01020304, Axis::kZ, 70000, 3};
  auto records = randomRecords(1000, 70000, 3);
  std::vector<uint8_t> attributes(records.size() * key.stride, 7);
  SpillFrameEncoder encoder;
  std::string frame;
  ASSERT_TRUE(encoder.encode(key, records, attributes, frame).isOk());
  ASSERT_GT(frame.size(), kSpillHeaderBytes);
  const auto* b = reinterpret_cast<const uint8_t*>(frame.data());
  auto le = [&](size_t offset, size_t bytes) {
    uint64_t v = 0;
    for (size_t i = 0; i < bytes; ++i) v |= uint64_t(b[offset + i]) << (8 * i);
    return v;
  };
  EXPECT_EQ(std::string(frame.data(), 4), "MSPL");
  EXPECT_EQ(le(0, 4), 0x4c50534du);
  EXPECT_EQ(le(4, 2), 2u);  // version
  EXPECT_EQ(b[6], 2u);      // Z lines
  EXPECT_EQ(b[7], 0u);      // flags
  EXPECT_EQ(le(8, 4), 0x01020304u);
  EXPECT_EQ(le(12, 4), 3u);  // attribute bytes per record
  EXPECT_EQ(le(16, 8), 1000u);
  const uint64_t payload_bytes = le(24, 8), compressed_bytes = le(32, 8);
  EXPECT_EQ(compressed_bytes, frame.size() - kSpillHeaderBytes);
  EXPECT_EQ(ZSTD_getFrameContentSize(frame.data() + kSpillHeaderBytes, compressed_bytes), payload_bytes);
  std::string hashed(frame.data(), 40);
  hashed.append(frame, kSpillHeaderBytes, std::string::npos);
  EXPECT_EQ(le(40, 8), XXH64(hashed.data(), hashed.size(), 0));
}

TEST(SpillFile, RejectsEveryTruncationEveryBitFlipAndTrailingBytes) {
  const SpillKey key{0, Axis::kZ, 64};
  auto records = randomRecords(40, 64, 3);
  SpillFrameEncoder encoder;
  std::string frame;
  ASSERT_TRUE(encoder.encode(key, records, frame).isOk());
  std::vector<LineRecord> out;
  for (size_t len = 0; len < frame.size(); ++len) {
    out.clear();
    const Status s = decodeSpillFile("t", std::string_view(frame).substr(0, len), key, records.size(), out);
    ASSERT_EQ(s.code(), StatusCode::kCorruption) << "length " << len;
  }
  for (size_t bit = 0; bit < frame.size() * 8; ++bit) {
    std::string bad = frame;
    bad[bit / 8] = char(bad[bit / 8] ^ (1 << (bit % 8)));
    out.clear();
    ASSERT_EQ(decodeSpillFile("t", bad, key, records.size(), out).code(), StatusCode::kCorruption) << "bit " << bit;
  }
  const Status trailing = decodeSpillFile("spill.x", frame + "x", key, records.size(), out);
  EXPECT_EQ(trailing.code(), StatusCode::kCorruption);
  EXPECT_NE(trailing.message().find("spill.x"), std::string::npos) << trailing.message();
  // A different slab's frame is refused too.
  EXPECT_EQ(decodeSpillFile("t", frame, SpillKey{1, Axis::kZ, 64}, records.size(), out).code(),
            StatusCode::kCorruption);
}

struct Spilled {
  IndexedMesh mesh;
  SpillStoreStats spill;
  uint64_t files = 0;
  Status status;
};

// Runs the core pipeline through a spill store with a tiny buffer on a `slabs`-slab plan.
Spilled runSpilled(const IndexedMesh& input, const GridOptions& options, int slabs, const std::string& tmp,
                   uint64_t disk_cap = 0) {
  Spilled r;
  const IndexedMeshView view(input);
  Aabb bounds;
  EXPECT_TRUE(scanBounds(view, bounds).isOk());
  GridSpec grid;
  EXPECT_TRUE(makeGrid(bounds, options, grid).isOk());
  const SlabPlan plan(grid, slabs);
  std::unique_ptr<SpillManager> manager;
  r.status = SpillManager::create(tmp, disk_cap, manager);
  if (!r.status.isOk()) return r;
  SpillSlabStore store(grid, plan, *manager, 64 << 10);
  MemoryMeshSink sink;
  ResampleStats stats;
  r.status = resample(view, grid, plan, store, sink, stats);
  r.mesh = std::move(sink.mesh);
  r.spill = store.stats();
  r.files = manager->filesCreated();
  return r;
}

GridOptions cells(double n) {
  GridOptions o;
  o.value = n;
  return o;
}

TEST(SpillSlabStore, SpilledRunWithTenSlabsIsByteIdenticalToInMemoryRun) {
  const IndexedMesh input = test::shuffleFaces(test::torus({0, 0, 0}, 1.0, 0.35, 160, 80), 7);
  MemoryMeshSink memory;
  ResampleStats stats;
  const IndexedMeshView view(input);
  ASSERT_TRUE(resampleInMemory(view, cells(3e5), 1, memory, stats).isOk());
  const std::string tmp = test::tempDir();
  const Spilled spilled = runSpilled(input, cells(3e5), 10, tmp);
  ASSERT_TRUE(spilled.status.isOk()) << spilled.status.toString();
  EXPECT_GT(spilled.spill.records_spilled, 0u);
  EXPECT_GE(spilled.files, 10u);
  test::expectIdenticalMeshes(spilled.mesh, memory.mesh);
  test::expectWatertightManifoldOriented(spilled.mesh);
  EXPECT_TRUE(std::filesystem::is_empty(tmp)) << "spill files left behind";
}

TEST(SpillSlabStore, FullDiskFailsWithNoSpaceAndRemovesItsFiles) {
  const IndexedMesh input = test::icosphere({0, 0, 0}, 1.0, 5);
  const std::string tmp = test::tempDir();
  const Spilled spilled = runSpilled(input, cells(3e5), 10, tmp, 16 << 10);
  EXPECT_EQ(spilled.status.code(), StatusCode::kNoSpace) << spilled.status.toString();
  EXPECT_NE(spilled.status.message().find("full"), std::string::npos);
  EXPECT_TRUE(std::filesystem::is_empty(tmp)) << "spill files left behind";
}

TEST(BudgetResample, UnwritableTmpDirFailsCleanlyWithoutOutput) {
  const std::string dir = test::tempDir();
  const std::string input = dir + "/in.ply", output = dir + "/out.ply";
  ASSERT_TRUE(writeMesh(input, test::icosphere({0, 0, 0}, 1.0, 4), OutputFormat::kPlyBinary).isOk());
  Status status;
  {
    std::unique_ptr<MeshFileWriter> writer;
    ASSERT_TRUE(MeshFileWriter::open(output, OutputFormat::kPlyBinary, writer).isOk());
    BudgetOptions options;
    options.max_ram_bytes = uint64_t(256) << 20;
    options.tmp_dir = "/proc/self/mimesh-no-such-dir";  // cannot be created, even by root
    BudgetStats stats;
    status = resampleFileWithinBudget(input, cells(1e5), options, *writer, stats);
  }
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_NE(status.message().find("/proc/self/mimesh-no-such-dir"), std::string::npos) << status.message();
  EXPECT_FALSE(std::filesystem::exists(output));
  size_t files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) files += e.path() != input;
  EXPECT_EQ(files, 0u) << "temporary files left behind";
}

TEST(BudgetResample, TooSmallBudgetIsReportedUpFrontWithTheSmallestThatWorks) {
  const std::string dir = test::tempDir();
  const std::string input = dir + "/in.ply";
  ASSERT_TRUE(writeMesh(input, test::icosphere({0, 0, 0}, 1.0, 4), OutputFormat::kPlyBinary).isOk());
  MemoryMeshSink sink;
  BudgetOptions options;
  options.max_ram_bytes = 4 << 20;
  options.tmp_dir = dir;
  BudgetStats stats;
  const Status status = resampleFileWithinBudget(input, cells(1e5), options, sink, stats);
  ASSERT_EQ(status.code(), StatusCode::kBudgetExceeded);
  const std::string m = status.message();
  const size_t at = m.find("would work is about ");
  ASSERT_NE(at, std::string::npos) << m;
  uint64_t smallest = 0;
  ASSERT_TRUE(parseByteSize(m.substr(at + 20), smallest).isOk()) << m;
  EXPECT_TRUE(sink.mesh.triangles.empty());
  // The size it names does work, and gives the same mesh as a generous budget.
  MemoryMeshSink ok_sink, big_sink;
  options.max_ram_bytes = smallest;
  const Status at_smallest = resampleFileWithinBudget(input, cells(1e5), options, ok_sink, stats);
  ASSERT_TRUE(at_smallest.isOk()) << at_smallest.toString();
  options.max_ram_bytes = uint64_t(1) << 30;
  ASSERT_TRUE(resampleFileWithinBudget(input, cells(1e5), options, big_sink, stats).isOk());
  test::expectIdenticalMeshes(ok_sink.mesh, big_sink.mesh);
}

TEST(RamBudget, ParsesSizes) {
  uint64_t b = 0;
  ASSERT_TRUE(parseByteSize("256M", b).isOk());
  EXPECT_EQ(b, uint64_t(256) << 20);
  ASSERT_TRUE(parseByteSize("4G", b).isOk());
  EXPECT_EQ(b, uint64_t(4) << 30);
  ASSERT_TRUE(parseByteSize("1.5k", b).isOk());
  EXPECT_EQ(b, 1536u);
  for (const char* bad : {"", "M", "12Q", "-3M", "0", "1e99G"}) EXPECT_FALSE(parseByteSize(bad, b).isOk()) << bad;
  RamBudget budget(1000);
  Reservation r1, r2;
  ASSERT_TRUE(budget.reserve(MemoryTag::kSlab, 600, r1).isOk());
  EXPECT_EQ(budget.reserve(MemoryTag::kSlab, 600, r2).code(), StatusCode::kBudgetExceeded);
  r1.release();
  EXPECT_TRUE(budget.reserve(MemoryTag::kSlab, 600, r2).isOk());
}

uint64_t residentBytes() {
  std::ifstream statm("/proc/self/statm");
  uint64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * uint64_t(sysconf(_SC_PAGESIZE));
}

// A plan's process part is the same whatever the kernel happens to have mapped of the
// executable's pages (the cached pages around each fault): with this binary's read-only
// segments unmapped (MADV_DONTNEED; they fault back in from the page cache as they run), the
// estimate does not move. It used to measure them resident, and MaxRam.LodPyramidStaysUnderTheBudget
// was refused in some runs and not in others.
// Under AddressSanitizer the estimate's anonymous part moves with the runtime's own allocations
// (116 KiB between two calls in the CI's ASan build), so the equality does not apply there.
TEST(RamBudget, ProcessPartDoesNotDependOnTheResidentPagesOfTheExecutable) {
  MI_SKIP_UNDER_SANITIZER();
  (void)estimateProcessBytes(2);
  const uint64_t before = estimateProcessBytes(2), resident_before = residentBytes();
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        const uint64_t page = uint64_t(sysconf(_SC_PAGESIZE));
        for (int i = 0; i < info->dlpi_phnum; ++i) {
          const auto& ph = info->dlpi_phdr[i];
          if (ph.p_type != PT_LOAD || (ph.p_flags & PF_W)) continue;
          const uint64_t lo = (info->dlpi_addr + ph.p_vaddr + page - 1) / page * page;
          const uint64_t hi = (info->dlpi_addr + ph.p_vaddr + ph.p_memsz) / page * page;
          if (hi > lo) {
            EXPECT_EQ(::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED), 0);
          }
        }
        return 1;  // the executable only
      },
      nullptr);
  const uint64_t resident_after = residentBytes();
  ASSERT_LT(resident_after + (uint64_t(256) << 10), resident_before) << "no code page was unmapped";
  EXPECT_EQ(estimateProcessBytes(2), before);
}

}  // namespace
}  // namespace mi::ooc
