// The whole mimesh process stays under --max-ram: peak RSS of a child run (getrusage through
// wait4, mapped file pages included) on a generated mesh with a budget that forces slabs.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "mi/lod.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/ram_budget.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

struct Child {
  int exit_code = -1;
  uint64_t peak_rss_bytes = 0;
  double seconds = 0;
  std::string err;  ///< what the child wrote to stderr
};

Child runMimesh(std::vector<std::string> args) {
  args.insert(args.begin(), MI_MIMESH_PATH);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string err_path = test::tempDir() + "/child.stderr";
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd >= 0) ::dup2(fd, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  Child c;
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  c.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  c.peak_rss_bytes = uint64_t(usage.ru_maxrss) * 1024;
  std::ifstream err(err_path);
  c.err.assign(std::istreambuf_iterator<char>(err), {});
  return c;
}

// The budget a refusal names ("the smallest budget that would work is about 37M"), 0 if none.
uint64_t namedBudget(const std::string& err) {
  const std::string key = "would work is about ";
  const size_t at = err.find(key);
  if (at == std::string::npos) return 0;
  size_t end = at + key.size();
  while (end < err.size() && !std::isspace(static_cast<unsigned char>(err[end]))) ++end;
  uint64_t bytes = 0;
  return ooc::parseByteSize(err.substr(at + key.size(), end - at - key.size()), bytes).isOk() ? bytes : 0;
}

constexpr uint64_t kMiB = uint64_t(1) << 20;

std::string writeSphere(const std::string& name, int subdivisions, ooc::OutputFormat format, Vec3d center = {0, 0, 0}) {
  const std::string path = test::tempDir() + "/" + name;
  EXPECT_TRUE(ooc::writeMesh(path, test::icosphere(center, 1.0, subdivisions), format).isOk());
  return path;
}

// A bumpy scanned statue (tools/meshgen --statue, indexed PLY with colours) of about `faces`
// faces, with meshgen's `flags` (e.g. --shuffle).
std::string writeStatue(const std::string& name, uint64_t faces, const std::string& flags) {
  const std::string path = test::tempDir() + "/" + name;
  const std::string command = std::string(MI_MESHGEN_PATH) + " --statue -n " + std::to_string(faces) + " " + flags +
                              " " + path + " 2>/dev/null";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  return path;
}

void expectClosedOutput(const std::string& path) {
  IndexedMesh out;
  ASSERT_TRUE(ooc::readMesh(path, out).isOk()) << path;
  EXPECT_TRUE(test::isWatertightManifoldOriented(out)) << path;
}

// The budget named in the refusal `err` of `args` under `budget` is larger, and `args` run
// under it (their last argument: the --max-ram value) succeed within it.
void expectNamedBudgetWorks(std::vector<std::string> args, uint64_t budget, const std::string& err) {
  const uint64_t named = namedBudget(err);
  ASSERT_GT(named, budget) << err;
  args.back() = ooc::formatByteSize(named);
  const Child at_named = runMimesh(args);
  ASSERT_EQ(at_named.exit_code, 0) << "the named budget " << ooc::formatByteSize(named) << " fails: " << at_named.err;
  EXPECT_LE(at_named.peak_rss_bytes, named);
}

// A run either stays under `budget` with exit 0, or is refused up front (exit 1, in
// `refusal_seconds`) naming a budget that then works and keeps its own peak.
void expectWithinBudgetOrNamed(std::vector<std::string> args, uint64_t budget, const std::string& output,
                               double refusal_seconds = 5) {
  args.push_back("--max-ram");
  args.push_back(ooc::formatByteSize(budget));
  const Child c = runMimesh(args);
  if (c.exit_code == 0) {
    EXPECT_LE(c.peak_rss_bytes, budget);
    expectClosedOutput(output);
    return;
  }
  ASSERT_EQ(c.exit_code, 1) << c.err;
  EXPECT_LE(c.peak_rss_bytes, budget) << "refused after the memory was spent: " << c.err;
  EXPECT_LE(c.seconds, refusal_seconds) << "refused after the time was spent: " << c.err;
  EXPECT_FALSE(std::filesystem::exists(output));
  expectNamedBudgetWorks(args, budget, c.err);
  expectClosedOutput(output);
}

// A binary STL three times the budget: the mapped face pages must be dropped behind the
// reader (a leak of one large folio per batch used to double the peak), and the slabs planned
// from a 40M budget must not grow past it either.
TEST(MaxRam, PeakRssOfTheWholeProcessStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  const std::string input = dir + "/sphere.stl", output = dir + "/out.ply", json = dir + "/run.json";
  ASSERT_TRUE(ooc::writeMesh(input, test::icosphere({0, 0, 0}, 1.0, 8), ooc::OutputFormat::kStl).isOk());
  const uint64_t budget = uint64_t(40) << 20;
  ASSERT_GT(std::filesystem::file_size(input), 3 * budget / 2);
  const Child c = runMimesh({"resample", input, "-o", output, "--cells", "8000000", "--max-ram", "40M", "--tmp-dir",
                             dir, "-q", "--threads", "2", "--json", json});
  ASSERT_EQ(c.exit_code, 0);
  EXPECT_LE(c.peak_rss_bytes, budget);
  IndexedMesh out;
  ASSERT_TRUE(ooc::readMesh(output, out).isOk());
  EXPECT_TRUE(test::isWatertightManifoldOriented(out));
}

// The indexed PLY of the same sphere: its vertex array stays resident and is charged.
TEST(MaxRam, IndexedPlyStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  const std::string input = dir + "/sphere.ply", output = dir + "/out.ply";
  ASSERT_TRUE(ooc::writeMesh(input, test::icosphere({0, 0, 0}, 1.0, 8), ooc::OutputFormat::kPlyBinary).isOk());
  // The process part is charged 10.9M, which leaves the 7.5 MiB vertex array resident (it
  // takes at most a quarter of the rest, planWindow). At 40M the array no longer fitted from a
  // process part of 10.0M on (then a windowed run, refused), inside the 9.7M to 10.0M the
  // process part was measured at from run to run.
  const uint64_t budget = uint64_t(44) << 20;
  const Child c = runMimesh({"resample", input, "-o", output, "--cells", "8000000", "--max-ram", "44M", "--tmp-dir",
                             dir, "-q", "--threads", "2"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_LE(c.peak_rss_bytes, budget);
  EXPECT_TRUE(std::filesystem::exists(output));
}

// Many thin slabs: every thread's record buffers are bounded in all (not per slab), and the
// spill buckets by what they hold allocated, so 400 slabs cost what 4 do.
TEST(MaxRam, ManySlabsDoNotMultiplyTheDiscretizerBuffers) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = writeSphere("many_slabs.stl", 7, ooc::OutputFormat::kStl);
  const std::string output = test::tempDir() + "/many_slabs.ply";
  const Child c = runMimesh({"resample", input, "-o", output, "--cells", "8000000", "--slabs", "400", "--max-ram",
                             "40M", "--tmp-dir", test::tempDir(), "-q", "--threads", "2"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_LE(c.peak_rss_bytes, 40 * kMiB);
  expectClosedOutput(output);
}

// 300 MB of zeros in a .zst of a few KB: decompression stops at once (zeros are no PLY or text
// header, and as a binary STL they announce no triangle), before the RAM or the spill disk fills.
TEST(MaxRam, DecompressionBombStopsAtTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = test::tempDir() + "/bomb.ply.zst";
  {
    std::unique_ptr<ZSTD_CCtx, size_t (*)(ZSTD_CCtx*)> cctx(ZSTD_createCCtx(), ZSTD_freeCCtx);
    const std::string zeros(size_t(1) << 20, '\0');
    std::string out(ZSTD_CStreamOutSize(), '\0'), file;
    for (int mib = 0; mib < 300; ++mib) {
      ZSTD_inBuffer in{zeros.data(), zeros.size(), 0};
      const ZSTD_EndDirective end = mib + 1 == 300 ? ZSTD_e_end : ZSTD_e_continue;
      for (size_t left = 1; in.pos < in.size || (end == ZSTD_e_end && left != 0);) {
        ZSTD_outBuffer o{out.data(), out.size(), 0};
        left = ZSTD_compressStream2(cctx.get(), &o, &in, end);
        ASSERT_FALSE(ZSTD_isError(left));
        file.append(out.data(), o.pos);
      }
    }
    std::ofstream(input, std::ios::binary) << file;
  }
  const std::string output = test::tempDir() + "/bomb_out.ply";
  const Child c = runMimesh({"resample", input, "-o", output, "--max-ram", "64M", "--tmp-dir", test::tempDir(), "-q"});
  EXPECT_EQ(c.exit_code, 1) << c.err;
  EXPECT_NE(c.err.find("bomb.ply.zst: decompresses to more than"), std::string::npos) << c.err;
  EXPECT_LE(c.peak_rss_bytes, 64 * kMiB);
  EXPECT_FALSE(std::filesystem::exists(output));
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A compressed binary STL larger than the budget once decompressed: decompressed to the spill
// disk and mapped like the plain file, not inflated into RAM, so it runs under the budget the
// plain file runs under and gives its bytes.
TEST(MaxRam, CompressedInputIsDecompressedToTheSpillDiskNotIntoRam) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  const std::string plain = writeSphere("zst_sphere.stl", 8, ooc::OutputFormat::kStl);
  const std::string input = plain + ".zst";
  {
    const std::string bytes = readBytes(plain);
    std::string packed(ZSTD_compressBound(bytes.size()), '\0');
    const size_t n = ZSTD_compress(packed.data(), packed.size(), bytes.data(), bytes.size(), 1);
    ASSERT_FALSE(ZSTD_isError(n));
    std::ofstream(input, std::ios::binary).write(packed.data(), std::streamsize(n));
  }
  const uint64_t budget = uint64_t(40) << 20;
  ASSERT_GT(std::filesystem::file_size(plain), 3 * budget / 2);
  const std::string out_plain = dir + "/zst_plain.ply", out_packed = dir + "/zst_packed.ply";
  for (const auto& [in, out] : {std::pair{plain, out_plain}, std::pair{input, out_packed}}) {
    const Child c = runMimesh({"resample", in, "-o", out, "--cells", "1000000", "--max-ram", "40M", "--tmp-dir", dir,
                               "-q", "--threads", "2"});
    ASSERT_EQ(c.exit_code, 0) << in << ": " << c.err;
    EXPECT_LE(c.peak_rss_bytes, budget) << in;
  }
  EXPECT_EQ(readBytes(out_plain), readBytes(out_packed));
  expectClosedOutput(out_packed);
}

// A text input is parsed with the pages it has passed given back, so it costs its mesh and not
// also its size: the OBJ of a 1.3M-face sphere (about 68 MB of text, a mesh of 48M) runs within
// the budget it is given or the one its refusal names (it used to take the text's size more).
TEST(MaxRam, TextInputCostsItsMeshNotItsSize) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = writeSphere("text_sphere.obj", 8, ooc::OutputFormat::kObj);
  const std::string output = test::tempDir() + "/text_sphere_out.ply";
  ASSERT_GT(std::filesystem::file_size(input), 64 * kMiB);
  expectWithinBudgetOrNamed(
      {"resample", input, "-o", output, "--cells", "1000000", "--tmp-dir", test::tempDir(), "-q", "--threads", "2"},
      48 * kMiB, output);
}

// A grid whose Z-line counters alone are terabytes is refused before any sampling or scan of
// the grid, in well under a second of work.
TEST(MaxRam, HugeGridIsRefusedUpFront) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = writeSphere("huge_grid.ply", 4, ooc::OutputFormat::kPlyBinary);
  const std::string output = test::tempDir() + "/huge_grid_out.ply";
  const Child c = runMimesh({"resample", input, "-o", output, "--resolution", "1000000", "--max-ram", "256M",
                             "--tmp-dir", test::tempDir(), "-q"});
  EXPECT_EQ(c.exit_code, 1) << c.err;
  EXPECT_NE(c.err.find("--max-ram 256M is too small"), std::string::npos) << c.err;
  EXPECT_LE(c.peak_rss_bytes, 64 * kMiB);
  EXPECT_LE(c.seconds, 5);
  EXPECT_FALSE(std::filesystem::exists(output));
}

// With --slabs given, the budget a refusal names is the one that holds those slabs.
TEST(MaxRam, BudgetNamedForRequestedSlabsWorks) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = writeSphere("named.ply", 6, ooc::OutputFormat::kPlyBinary);
  const std::string output = test::tempDir() + "/named_out.ply";
  expectWithinBudgetOrNamed({"resample", input, "-o", output, "--cells", "3e7", "--slabs", "3", "--tmp-dir",
                             test::tempDir(), "-q", "--threads", "2"},
                            24 * kMiB, output);
}

// The plan needs about 41.6M (the process part charged 10.9M). At 40M it was refused or not
// as the measured process part varied, 9.7M to 10.0M with the pages the kernel had mapped of
// the executable (RamBudget.ProcessPartDoesNotDependOnTheResidentPagesOfTheExecutable).
TEST(MaxRam, LodPyramidStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = writeSphere("lods.stl", 6, ooc::OutputFormat::kStl);
  const std::string output = test::tempDir() + "/lods.ply";
  const Child c = runMimesh({"resample", input, "-o", output, "--cells", "3e7", "--lods", "3", "--max-ram", "44M",
                             "--tmp-dir", test::tempDir(), "-q", "--threads", "2"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_LE(c.peak_rss_bytes, 44 * kMiB);
  for (int level = 0; level < 3; ++level) expectClosedOutput(lodOutputPath(output, level));
}

// Refused without --slabs, a pyramid names a budget at which it then runs: the refusal and the
// run plan from the same sampled load. (A refused budget the grid did not fit used to plan from
// the faces' areas, which a bumpy statue's load passes: 48M named 63M, which named 72M.)
TEST(MaxRam, LodPyramidRefusalNamesABudgetThatWorks) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = writeStatue("lods_named.ply", 600000, "");
  const std::string output = test::tempDir() + "/lods_named_out.ply";
  expectWithinBudgetOrNamed({"resample", input, "-o", output, "--resolution", "600", "--lods", "3", "--tmp-dir",
                             test::tempDir(), "-q", "--threads", "2"},
                            48 * kMiB, output, 2);
}

// The simplifier needs the whole output in RAM: the run fits or is refused before
// discretizing, naming a budget that holds the output and the simplifier's working set.
TEST(MaxRam, TargetFacesFitsOrIsRefusedUpFront) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string input = writeSphere("target.stl", 6, ooc::OutputFormat::kStl);
  const std::string output = test::tempDir() + "/target_out.ply";
  expectWithinBudgetOrNamed({"resample", input, "-o", output, "--cells", "4e6", "--target-faces", "20000", "--tmp-dir",
                             test::tempDir(), "-q", "--threads", "2"},
                            24 * kMiB, output);
}

// `check` and `compare` read whole meshes and analyse them in RAM: under a budget too small
// they are refused before the analysis (or, when the mesh alone passes the budget, during the
// read), within the budget and naming one at which they then run, within it.
void expectAnalysisRefusedThenRunsAtTheNamedBudget(std::vector<std::string> args, uint64_t budget, int refused_exit) {
  args.push_back("--max-ram");
  args.push_back(ooc::formatByteSize(budget));
  const Child c = runMimesh(args);
  ASSERT_EQ(c.exit_code, refused_exit) << c.err;
  EXPECT_LE(c.peak_rss_bytes, budget) << c.err;
  EXPECT_LE(c.seconds, 5) << c.err;
  expectNamedBudgetWorks(args, budget, c.err);
}

TEST(MaxRam, CheckAndCompareRunUnderTheBudgetOrNameOneThatWorks) {
  MI_SKIP_UNDER_SANITIZER();
  // 1.3M faces: the 32 MiB meshes pass 40M beside the process and the read's window, so the
  // read stops; 327k faces: the 8 MiB meshes fit, their analysis does not.
  for (const int subdivisions : {8, 7}) {
    SCOPED_TRACE(subdivisions);
    const std::string ply = writeSphere("analysed.ply", subdivisions, ooc::OutputFormat::kPlyBinary);
    const std::string stl = writeSphere("analysed.stl", subdivisions, ooc::OutputFormat::kStl, {0.01, 0, 0});
    expectAnalysisRefusedThenRunsAtTheNamedBudget({"check", ply, "--self-intersections", "-q"}, 40 * kMiB, 2);
    expectAnalysisRefusedThenRunsAtTheNamedBudget({"check", stl, "-q"}, 40 * kMiB, 2);
    expectAnalysisRefusedThenRunsAtTheNamedBudget({"compare", ply, stl, "--samples", "200000", "-q"}, 40 * kMiB, 1);
  }
}

TEST(MaxRam, BooleanStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string a = writeSphere("bool_a.ply", 6, ooc::OutputFormat::kPlyBinary);
  const std::string b = writeSphere("bool_b.ply", 6, ooc::OutputFormat::kPlyBinary, {0.7, 0.1, 0});
  const std::string output = test::tempDir() + "/bool_out.ply";
  const Child c = runMimesh({"boolean", "union", a, b, "-o", output, "--cells", "8e6", "--max-ram", "40M", "--tmp-dir",
                             test::tempDir(), "-q", "--threads", "2"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_LE(c.peak_rss_bytes, 40 * kMiB);
  expectClosedOutput(output);
  const std::string tight = test::tempDir() + "/bool_tight.ply";
  expectWithinBudgetOrNamed(
      {"boolean", "union", a, b, "-o", tight, "--cells", "8e6", "--tmp-dir", test::tempDir(), "-q", "--threads", "2"},
      24 * kMiB, tight);
}

// Binary STL inputs of a boolean are read into RAM: welded through a compact index, with the
// mapped pages dropped behind the reader, so the read costs the mesh and not the file too
// (two 16 MiB STLs of blobs refused at 40M peaked at 47 MiB before, 31 MiB now).
TEST(MaxRam, BooleanReadsStlInputsAtTheCostOfTheirMeshes) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string a = writeSphere("bool_stl_a.stl", 7, ooc::OutputFormat::kStl);
  const std::string b = writeSphere("bool_stl_b.stl", 7, ooc::OutputFormat::kStl, {0.7, 0.1, 0});
  const std::string output = test::tempDir() + "/bool_stl_out.ply";
  expectWithinBudgetOrNamed(
      {"boolean", "union", a, b, "-o", output, "--cells", "1e6", "--tmp-dir", test::tempDir(), "-q", "--threads", "2"},
      40 * kMiB, output);
}

TEST(MaxRam, CsgSceneStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string scene = test::tempDir() + "/scene.json";
  {
    std::ofstream out(scene);
    out << R"({"root": {"op": "difference", "children": [
             {"primitive": "box", "size": 2},
             {"primitive": "sphere", "radius": 1.25}]}})";
  }
  const std::string output = test::tempDir() + "/scene_out.ply";
  const Child c = runMimesh({"csg", scene, "-o", output, "--cells", "8e6", "--max-ram", "32M", "-q", "--threads", "2"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_LE(c.peak_rss_bytes, 32 * kMiB);
  expectClosedOutput(output);
  const std::string tight = test::tempDir() + "/scene_tight.ply";
  expectWithinBudgetOrNamed({"csg", scene, "-o", tight, "--cells", "8e6", "-q", "--threads", "2"}, 8 * kMiB, tight);
}

// A statue (tools/meshgen) whose vertex array is past a quarter of the budget and whose file
// is past the budget: served through vertex windows with the outlier faces dereferenced,
// scan-ordered and shuffled, the process stays under --max-ram.
TEST(MaxRam, WindowedIndexedPlyStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  const uint64_t budget = uint64_t(64) << 20;
  for (const std::string flags : {"", "--shuffle"}) {
    const std::string input = writeStatue("statue.ply", 4000000, flags), output = dir + "/out.ply";
    ASSERT_GT(std::filesystem::file_size(input), budget);
    const Child c = runMimesh({"resample", input, "-o", output, "--cells", "2000000", "--max-ram", "64M", "--tmp-dir",
                               dir, "-q", "--threads", "2"});
    ASSERT_EQ(c.exit_code, 0) << flags;
    EXPECT_LE(c.peak_rss_bytes, budget) << flags;
    IndexedMesh out;
    ASSERT_TRUE(ooc::readMesh(output, out).isOk());
    EXPECT_TRUE(test::isWatertightManifoldOriented(out)) << flags;
  }
}

// A large output from a small input: a high resolution under a tight budget plans hundreds of
// slabs, and neither the discretizer's buffers (once one per slab and thread) nor the layers
// a slab holds while it is reconstructed may push the peak past the budget.
TEST(MaxRam, HighResolutionOutputStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  const std::string input = dir + "/sphere.ply", output = dir + "/out.ply", json = dir + "/run.json";
  ASSERT_TRUE(ooc::writeMesh(input, test::icosphere({0, 0, 0}, 1.0, 4), ooc::OutputFormat::kPlyBinary).isOk());
  const uint64_t budget = uint64_t(40) << 20;
  const Child c = runMimesh({"resample", input, "-o", output, "--resolution", "500", "--max-ram", "40M", "--tmp-dir",
                             dir, "-q", "--threads", "2", "--json", json});
  ASSERT_EQ(c.exit_code, 0);
  EXPECT_LE(c.peak_rss_bytes, budget);
  IndexedMesh out;
  ASSERT_TRUE(ooc::readMesh(output, out).isOk());
  EXPECT_GT(out.triangles.size(), size_t(1500000));
  EXPECT_TRUE(test::isWatertightManifoldOriented(out));
}

}  // namespace
}  // namespace mi
