// The file layer (mi/ooc/file_io.h) under faults: short transfers are completed and interrupted
// calls retried (the bytes do not change); a disk that fills part-way through an output, a part
// file, a spill file, a dereference file or a decompressed input fails the run with kNoSpace
// naming the file and the byte, as a device error (EIO) writing a part file or reading a spill
// file back fails it with kIoError, and neither leaves output nor temporary behind.
#include "mi/ooc/file_io.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <zstd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "mi/ooc/budget_resample.h"
#include "mi/ooc/external_dereference.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/ooc/stale_temporaries.h"
#include "mi/pipeline.h"
#include "support/file_faults.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::ooc {
namespace {

namespace fs = std::filesystem;
using test::FileFaults;

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

GridOptions cells(double n) {
  GridOptions o;
  o.value = n;
  return o;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Entries of `dir` other than `keep`, for the messages of failed checks.
std::string othersIn(const std::string& dir, const std::string& keep = {}) {
  std::string left;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().string() != keep) left.append(" ").append(e.path().filename().string());
  return left;
}

// The file run of `input` into `output` as `mimesh resample` makes it (writer, run, finish),
// spill and temporaries in `tmp`; the writer is gone when this returns.
Status runFile(const std::string& input, const std::string& output, const std::string& tmp) {
  std::unique_ptr<MeshFileWriter> writer;
  MI_RETURN_IF_ERROR(MeshFileWriter::open(output, OutputFormat::kPlyBinary, writer));
  BudgetOptions options;
  options.max_ram_bytes = uint64_t(512) << 20;
  options.tmp_dir = tmp;
  BudgetStats stats;
  MI_RETURN_IF_ERROR(resampleFileWithinBudget(input, cells(3e5), options, *writer, stats));
  return writer->finish();
}

// The core pipeline through a spill store with a 64 KiB buffer on ten slabs (spill_test.cpp).
Status runSpilled(const IndexedMesh& input, const std::string& tmp, IndexedMesh& out, uint64_t& frames) {
  const IndexedMeshView view(input);
  Aabb bounds;
  MI_RETURN_IF_ERROR(scanBounds(view, bounds));
  GridSpec grid;
  MI_RETURN_IF_ERROR(makeGrid(bounds, cells(3e5), grid));
  const SlabPlan plan(grid, 10);
  std::unique_ptr<SpillManager> manager;
  MI_RETURN_IF_ERROR(SpillManager::create(tmp, 0, manager));
  SpillSlabStore store(grid, plan, *manager, 64 << 10);
  MemoryMeshSink sink;
  ResampleStats stats;
  MI_RETURN_IF_ERROR(resample(view, grid, plan, store, sink, stats));
  out = std::move(sink.mesh);
  frames = store.stats().frames;
  return Status::ok();
}

struct Fixture {
  std::string dir, tmp, input, output;
};

Fixture makeFixture(const std::string& name) {
  Fixture f;
  f.dir = test::freshTempDir(name);
  f.tmp = test::freshTempDir(name + "-tmp");
  f.input = f.dir + "/in.ply";
  f.output = f.dir + "/out.ply";
  EXPECT_TRUE(writeMesh(f.input, test::icosphere({0, 0, 0}, 1.0, 4), OutputFormat::kPlyBinary).isOk());
  return f;
}

// A failed run left only the input in its folder and nothing in the temporary folder.
void expectNothingLeft(const Fixture& f) {
  EXPECT_EQ(test::entryCount(f.dir), 1u) << "output or temporary left:" << othersIn(f.dir, f.input);
  EXPECT_EQ(test::entryCount(f.tmp), 0u) << "spill or part file left:" << othersIn(f.tmp);
}

TEST(FileLayer, ShortWritesAndReadsAreCompleted) {
  const Fixture f = makeFixture("short");
  const std::string reference = f.dir + "/reference.ply";
  ASSERT_TRUE(runFile(f.input, reference, f.tmp).isOk());
  IndexedMesh spilled_reference;
  uint64_t frames = 0;
  const IndexedMesh sphere = test::icosphere({0, 0, 0}, 1.0, 5);
  ASSERT_TRUE(runSpilled(sphere, f.tmp, spilled_reference, frames).isOk());
  ASSERT_GT(frames, 10u);

  FileFaults::Rule rule;
  rule.reads = rule.writes = true;
  rule.short_bytes = 4093;  // a prime: no record or frame boundary lines up with it
  FileFaults faults(rule);
  const Status run = runFile(f.input, f.output, f.tmp);
  ASSERT_TRUE(run.isOk()) << run.toString();
  EXPECT_EQ(readBytes(f.output), readBytes(reference));
  IndexedMesh spilled;
  const Status spill = runSpilled(sphere, f.tmp, spilled, frames);
  ASSERT_TRUE(spill.isOk()) << spill.toString();
  test::expectIdenticalMeshes(spilled, spilled_reference);
  EXPECT_GT(faults.shortened(), 100u);
  EXPECT_EQ(test::entryCount(f.tmp), 0u) << othersIn(f.tmp);
}

TEST(FileLayer, InterruptedCallsAreRetried) {
  const Fixture f = makeFixture("eintr");
  const std::string reference = f.dir + "/reference.ply";
  ASSERT_TRUE(runFile(f.input, reference, f.tmp).isOk());
  FileFaults::Rule rule;
  rule.reads = rule.writes = rule.opens = true;
  rule.interrupt_every_other = true;
  FileFaults faults(rule);
  const Status run = runFile(f.input, f.output, f.tmp);
  ASSERT_TRUE(run.isOk()) << run.toString();
  EXPECT_EQ(readBytes(f.output), readBytes(reference));
  IndexedMesh back;
  const Status read = readMesh(f.output, back);
  ASSERT_TRUE(read.isOk()) << read.toString();
  EXPECT_GT(back.triangles.size(), 0u);
  EXPECT_GT(faults.interrupted(), 10u);
}

TEST(FileLayer, FullDiskPartWayThroughTheOutputFailsNamingItAndLeavesNothing) {
  const Fixture f = makeFixture("full-output");
  FileFaults::Rule rule;
  const std::string output = f.output;
  rule.match = [output](const std::string& name) { return name == output; };
  rule.fail_at_byte = 65536;
  FileFaults faults(rule);
  const Status run = runFile(f.input, f.output, f.tmp);
  EXPECT_EQ(run.code(), StatusCode::kNoSpace) << run.toString();
  EXPECT_TRUE(contains(run.message(), f.output + ": write failed at byte 65536: No space left on device"))
      << run.message();
  EXPECT_GT(faults.failed(), 0u);
  expectNothingLeft(f);
}

TEST(FileLayer, DeviceErrorInAPartFileFailsNamingItAndLeavesNothing) {
  const Fixture f = makeFixture("eio-part");
  FileFaults::Rule rule;
  rule.match = [](const std::string& name) { return contains(name, kTrianglePartSuffix); };
  rule.fail_at_byte = 12000;
  rule.fail_errno = EIO;
  FileFaults faults(rule);
  const Status run = runFile(f.input, f.output, f.tmp);
  EXPECT_EQ(run.code(), StatusCode::kIoError) << run.toString();
  EXPECT_TRUE(contains(run.message(), std::string(kTrianglePartSuffix).append(": write failed at byte 12000: ")))
      << run.message();
  EXPECT_TRUE(contains(run.message(), f.output)) << "the part file is named after its output: " << run.message();
  expectNothingLeft(f);
}

// A spilled run under `rule` on the spill files of a fresh `name` folder: fails with `code`, a
// message naming the spill file and ending in `failure`, and leaves no spill directory.
void expectSpilledRunFails(const std::string& name, FileFaults::Rule rule, StatusCode code,
                           const std::string& failure) {
  const std::string tmp = test::freshTempDir(name);
  rule.match = [](const std::string& file) { return contains(file, ".spill"); };
  FileFaults faults(rule);
  IndexedMesh out;
  uint64_t frames = 0;
  const Status run = runSpilled(test::icosphere({0, 0, 0}, 1.0, 5), tmp, out, frames);
  EXPECT_EQ(run.code(), code) << run.toString();
  EXPECT_TRUE(contains(run.message(), "spill file " + tmp + "/mimesh-")) << run.message();
  EXPECT_TRUE(contains(run.message(), ".spill: " + failure)) << run.message();
  EXPECT_GT(faults.failed(), 0u);
  EXPECT_EQ(test::entryCount(tmp), 0u) << "spill directory left:" << othersIn(tmp);
}

TEST(FileLayer, FullDiskPartWayThroughASpillFileFailsNamingIt) {
  FileFaults::Rule rule;
  rule.fail_at_byte = 2000;
  expectSpilledRunFails("full-spill", rule, StatusCode::kNoSpace, "write failed at byte 2000: No space left on device");
}

TEST(FileLayer, DeviceErrorReadingASpillFileBackFailsNamingIt) {
  FileFaults::Rule rule;
  rule.reads = true;
  rule.writes = false;
  rule.read_errno = EIO;
  expectSpilledRunFails("eio-spill-read", rule, StatusCode::kIoError, "read failed at byte 0: Input/output error");
}

TEST(FileLayer, SpillDirectoryThatCannotBeMadeFailsTheRunNamingIt) {
  const Fixture f = makeFixture("mkdir-refused");
  FileFaults::Rule rule;
  rule.writes = false;
  rule.opens = true;
  rule.open_errno = EACCES;
  rule.match = [&](const std::string& name) { return name.rfind(f.tmp + "/mimesh-", 0) == 0; };
  Status s;
  {
    const FileFaults faults(rule);
    s = runFile(f.input, f.output, f.tmp);
  }
  EXPECT_EQ(s.code(), StatusCode::kIoError) << s.message();
  EXPECT_TRUE(contains(s.message(), "spill directory " + f.tmp + "/mimesh-")) << s.message();
  EXPECT_TRUE(contains(s.message(), "create directory failed: Permission denied")) << s.message();
  expectNothingLeft(f);
}

TEST(FileLayer, DirectoriesAreMadeListedAndRemovedThroughTheLayer) {
  const std::string tmp = test::freshTempDir("directories");
  const std::string dir = tmp + "/made";
  FileFaults::Rule rule;
  rule.writes = false;
  rule.opens = true;
  rule.interrupt_every_other = true;
  {
    const FileFaults faults(rule);
    ASSERT_TRUE(makeDirectory(dir).isOk());  // its first call is interrupted, then retried
    EXPECT_GE(faults.interrupted(), 1u);
  }
  EXPECT_EQ(makeDirectory(dir).code(), StatusCode::kIoError);  // exists
  for (const char* name : {"a", "b"}) std::ofstream(dir + "/" + name) << name;
  std::vector<std::string> names;
  ASSERT_TRUE(listDirectory(dir, names).isOk());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a", "b"}));
  // A symbolic link to a directory is not followed; a file is not a directory.
  fs::create_directory_symlink(dir, tmp + "/link");
  const Status link = listDirectory(tmp + "/link", names);
  EXPECT_EQ(link.code(), StatusCode::kIoError);
  EXPECT_TRUE(contains(link.message(), tmp + "/link: list directory failed")) << link.message();
  EXPECT_FALSE(listDirectory(dir + "/a", names).isOk());
  EXPECT_FALSE(removePath(dir));  // still holds a and b
  EXPECT_TRUE(removePath(dir + "/a"));
  EXPECT_TRUE(removePath(dir + "/b"));
  EXPECT_TRUE(removePath(dir));
  EXPECT_FALSE(removePath(dir));
  EXPECT_TRUE(removePath(tmp + "/link"));
  EXPECT_EQ(test::entryCount(tmp), 0u) << othersIn(tmp);
}

TEST(FileLayer, FullDiskInADereferenceFileFailsNamingIt) {
  const std::string tmp = test::freshTempDir("full-dereference");
  {
    std::unique_ptr<SpillManager> manager;
    ASSERT_TRUE(SpillManager::create(tmp, 0, manager).isOk());
    std::unique_ptr<SpillBucket> bucket;
    ASSERT_TRUE(SpillBucket::create(*manager, bucket).isOk());
    FileFaults::Rule rule;
    rule.match = [](const std::string& name) { return contains(name, "dereference spill file"); };
    rule.fail_at_byte = 300000;
    FileFaults faults(rule);
    const std::string chunk(100000, 'x');
    Status status;
    for (int i = 0; i < 5 && status.isOk(); ++i) status = bucket->append(chunk.data(), chunk.size());
    EXPECT_EQ(status.code(), StatusCode::kNoSpace) << status.toString();
    EXPECT_TRUE(contains(status.message(), "dereference spill file in " + manager->directory() +
                                               ": write failed at byte 300000: No space left on device"))
        << status.message();
  }
  EXPECT_EQ(test::entryCount(tmp), 0u) << "spill directory left:" << othersIn(tmp);
}

TEST(FileLayer, FullDiskWhileDecompressingTheInputFailsNamingIt) {
  Fixture f = makeFixture("full-inflate");
  const std::string plain = f.input;
  f.input = plain + ".zst";
  {
    const std::string bytes = readBytes(plain);
    std::string packed(ZSTD_compressBound(bytes.size()), '\0');
    const size_t n = ZSTD_compress(packed.data(), packed.size(), bytes.data(), bytes.size(), 1);
    ASSERT_FALSE(ZSTD_isError(n));
    std::ofstream(f.input, std::ios::binary).write(packed.data(), std::streamsize(n));
    fs::remove(plain);
  }
  FileFaults::Rule rule;
  rule.match = [](const std::string& name) { return contains(name, "the decompressed "); };
  rule.fail_at_byte = 4096;
  FileFaults faults(rule);
  const Status run = runFile(f.input, f.output, f.tmp);
  EXPECT_EQ(run.code(), StatusCode::kNoSpace) << run.toString();
  EXPECT_TRUE(contains(run.message(), "the decompressed " + f.input + " in " + f.tmp + "/mimesh-")) << run.message();
  EXPECT_TRUE(contains(run.message(), ": write failed at byte 4096: No space left on device")) << run.message();
  expectNothingLeft(f);
}

TEST(FileLayer, ReadPastTheEndIsCorruptionNamingTheFileAndByte) {
  const std::string path = test::freshTempDir("short-file") + "/ten";
  std::ofstream(path, std::ios::binary) << "0123456789";
  File file;
  ASSERT_TRUE(File::open(path, O_RDONLY, file).isOk());
  char buffer[16];
  const Status read = file.pread(buffer, 16, 4, "sixteen bytes");
  EXPECT_EQ(read.code(), StatusCode::kCorruption);
  EXPECT_EQ(read.message(), path + ": byte 10: the file ends 10 bytes short of sixteen bytes");
  size_t got = 0;
  ASSERT_TRUE(file.preadSome(buffer, 16, 4, got).isOk());
  EXPECT_EQ(got, 6u);
  EXPECT_EQ(std::string(buffer, got), "456789");
}

}  // namespace
}  // namespace mi::ooc
