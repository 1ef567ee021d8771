// The whole mimesh process stays under --max-ram: peak RSS of a child run (getrusage through
// wait4, mapped file pages included) on a generated mesh with a budget that forces slabs.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

struct Child {
  int exit_code = -1;
  uint64_t peak_rss_bytes = 0;
};

Child runMimesh(std::vector<std::string> args) {
  args.insert(args.begin(), MI_MIMESH_PATH);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  Child c;
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  c.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  c.peak_rss_bytes = uint64_t(usage.ru_maxrss) * 1024;
  return c;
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
  const Child c = runMimesh({"resample", input, "-o", output, "--cells", "8000000", "--max-ram", "40M",
                             "--tmp-dir", dir, "-q", "--threads", "2", "--json", json});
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
  const uint64_t budget = uint64_t(40) << 20;
  const Child c = runMimesh({"resample", input, "-o", output, "--cells", "8000000", "--max-ram", "40M",
                             "--tmp-dir", dir, "-q", "--threads", "2"});
  ASSERT_EQ(c.exit_code, 0);
  EXPECT_LE(c.peak_rss_bytes, budget);
  EXPECT_TRUE(std::filesystem::exists(output));
}

// A statue (tools/meshgen) whose vertex array is past a quarter of the budget and whose file
// is past the budget: served through vertex windows with the outlier faces dereferenced,
// scan-ordered and shuffled, the process stays under --max-ram.
TEST(MaxRam, WindowedIndexedPlyStaysUnderTheBudget) {
  MI_SKIP_UNDER_SANITIZER();
  const std::string dir = test::tempDir();
  const uint64_t budget = uint64_t(64) << 20;
  for (const std::string flags : {"", "--shuffle"}) {
    const std::string input = dir + "/statue.ply", output = dir + "/out.ply";
    const std::string command = std::string(MI_MESHGEN_PATH) + " --statue -n 4000000 " + flags + " " + input + " 2>/dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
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
