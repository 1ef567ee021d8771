// Temporaries of dead processes (stale_temporaries.h) are removed by the next writer or spill
// manager in the same directory; those of live processes and files mimesh never makes stay.
// Cancelled runs (cancel.h) leave no output, temporary or spill file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "mi/ooc/budget_resample.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/spill_slab_store.h"
#include "mi/ooc/stale_temporaries.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::ooc {
namespace {

namespace fs = std::filesystem;

// The PID of a process that has exited and been reaped.
long deadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return long(child);
}

void touch(const fs::path& p) { std::ofstream(p) << "x"; }

fs::path freshDir(const std::string& name) { return test::freshTempDir(name); }

size_t entries(const fs::path& dir) { return test::entryCount(dir.string()); }

TEST(StaleTemporaries, DeadProcessesAreGoneLiveOnesAreNot) {
  EXPECT_TRUE(processIsGone(deadPid()));
  EXPECT_FALSE(processIsGone(long(::getpid())));
  EXPECT_FALSE(processIsGone(1)) << "init exists (kill may say EPERM, which is not gone)";
}

TEST(StaleTemporaries, WriterRemovesOutputTemporariesOfDeadProcesses) {
  const fs::path dir = freshDir("stale-output");
  const long dead = deadPid();
  const std::string stale = outputTemporaryPath((dir / "old.ply").string(), dead);
  touch(stale);
  touch(stale + kVertexPartSuffix);
  touch(stale + kTrianglePartSuffix);
  const std::string live = outputTemporaryPath((dir / "busy.ply").string(), ::getppid());
  touch(live + kVertexPartSuffix);
  touch(dir / ("notes.tmp-" + std::to_string(dead)));  // not mimesh's: no part file beside it
  // This output's own temporary of a dead run (a report has no parts): it is this output's.
  const std::string own = outputTemporaryPath((dir / "new.ply").string(), dead);
  touch(own);

  std::unique_ptr<MeshFileWriter> writer;
  ASSERT_TRUE(MeshFileWriter::open((dir / "new.ply").string(), OutputFormat::kPlyBinary, writer).isOk());
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(stale + kVertexPartSuffix));
  EXPECT_FALSE(fs::exists(stale + kTrianglePartSuffix));
  EXPECT_TRUE(fs::exists(live + kVertexPartSuffix)) << "a live process's temporary was removed";
  EXPECT_TRUE(fs::exists(dir / ("notes.tmp-" + std::to_string(dead))));
  EXPECT_FALSE(fs::exists(own));
}

TEST(StaleTemporaries, SpillManagerRemovesSpillDirectoriesOfDeadProcesses) {
  const fs::path tmp = freshDir("stale-spill");
  const fs::path stale = spillDirectoryPath(tmp.string(), deadPid(), 0);
  fs::create_directories(stale);
  touch(stale / "s0-x.spill");
  touch(stale / "s12-z.spill");
  const fs::path foreign = spillDirectoryPath(tmp.string(), deadPid(), 3);
  fs::create_directories(foreign);
  touch(foreign / "s0-y.spill");
  touch(foreign / "someone-elses.txt");  // keeps its directory
  const fs::path live = spillDirectoryPath(tmp.string(), ::getppid(), 0);
  fs::create_directories(live);
  touch(live / "s0-x.spill");

  std::unique_ptr<SpillManager> manager;
  ASSERT_TRUE(SpillManager::create(tmp.string(), 0, manager).isOk());
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(foreign / "s0-y.spill"));
  EXPECT_TRUE(fs::exists(foreign / "someone-elses.txt"));
  EXPECT_TRUE(fs::exists(live / "s0-x.spill")) << "a live process's spill file was removed";
}

TEST(StaleTemporaries, CancelledRunsLeaveNoOutputTemporaryOrSpillFile) {
  const fs::path dir = freshDir("cancelled");
  const fs::path tmp = freshDir("cancelled-tmp");
  const std::string input = (dir / "in.ply").string(), output = (dir / "out.ply").string();
  ASSERT_TRUE(writeMesh(input, test::icosphere({0, 0, 0}, 1.0, 4), OutputFormat::kPlyBinary).isOk());
  CancelToken cancel;
  cancel.request();
  Status status;
  {
    std::unique_ptr<MeshFileWriter> writer;
    ASSERT_TRUE(MeshFileWriter::open(output, OutputFormat::kPlyBinary, writer, &cancel).isOk());
    BudgetOptions options;
    options.max_ram_bytes = uint64_t(256) << 20;
    options.tmp_dir = tmp.string();
    options.cancel = &cancel;
    BudgetStats stats;
    status = resampleFileWithinBudget(input, GridOptions{}, options, *writer, stats);
    EXPECT_EQ(status.code(), StatusCode::kCancelled) << status.toString();
    // The writer's own stage: assembling the output stops too.
    ASSERT_TRUE(writer->addVertex({0, 0, 0}).isOk());
    EXPECT_EQ(writer->finish().code(), StatusCode::kCancelled);
  }
  EXPECT_EQ(entries(dir), 1u) << "only the input may remain";
  EXPECT_EQ(entries(tmp), 0u) << "spill files left behind";
}

}  // namespace
}  // namespace mi::ooc
