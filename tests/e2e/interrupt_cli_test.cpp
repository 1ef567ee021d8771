// Interrupts, temporaries and blocking inputs through the binary (tools/mimesh/interrupt.h):
// SIGINT and SIGTERM end every mode with 130 and 143, no file left, and under a second of CPU
// work after the signal (wall time on the shared test machine mostly measures its load); a run
// killed outright leaves temporaries that the next run in the same directories removes; a
// FIFO input is refused at once instead of hanging.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::test {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::path(tempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> names(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// CPU seconds (user + system, all threads) a live child has used so far.
double cpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(stat.substr(stat.rfind(')') + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i)
    if (i == 14 || i == 15) ticks += std::stod(field);  // utime, stime
  return ticks / double(::sysconf(_SC_CLK_TCK));
}

struct Inputs {
  fs::path dir = freshDir("interrupt-inputs");
  std::string a = writeTempMesh("interrupt-a.ply", icosphere({0, 0, 0}, 1.0, 5));
  std::string b = writeTempMesh("interrupt-b.ply", icosphere({0.5, 0.2, 0.1}, 0.8, 5));
  std::string scene = (dir / "scene.json").string();
  Inputs() {
    writeFileBytes(scene, R"({"root": {"op": "difference", "children": [
      {"primitive": "sphere", "radius": 1},
      {"implicit": "x*x + y*y - 0.2", "bounds": [[-2, -2, -2], [2, 2, 2]]}]}})");
  }
};

// Long runs of every mode (several seconds each), one output directory each.
std::vector<std::vector<std::string>> longRuns(const Inputs& in, const std::string& out) {
  return {
      {"resample", in.a, "-o", out, "--resolution", "2000", "--max-ram", "256M", "-q"},
      {"resample", in.a, "-o", out, "--resolution", "1000", "--lods", "3", "-q"},
      {"boolean", "union", in.a, in.b, "-o", out, "--resolution", "1500", "--max-ram",
       std::to_string(128 + kSanitizerBudgetMiB) + "M", "-q"},
      {"csg", in.scene, "-o", out, "--resolution", "1500", "--slabs", "64", "-q"},
  };
}

TEST(Interrupt, SigintAndSigtermEndEveryModeWithinASecondLeavingNothing) {
  const Inputs in;
  // SIGINT early (reading, scanning, planning), SIGTERM later (discretizing, reconstructing).
  for (const auto& [signo, delay] : {std::pair{SIGINT, 0.3}, std::pair{SIGTERM, 1.0}}) {
    {
      const fs::path out_dir = freshDir("interrupt-out"), tmp = freshDir("interrupt-tmp");
      for (const auto& args : longRuns(in, (out_dir / "out.ply").string())) {
        const std::string what = args[0] + " " + args[4] + " " + args[5] + ", signal " + std::to_string(signo) +
                                 " after " + std::to_string(delay) + " s";
        const pid_t pid = spawnMimesh(args, tmp);
        std::this_thread::sleep_for(std::chrono::duration<double>(delay));
        int status = 0;
        ASSERT_EQ(::waitpid(pid, &status, WNOHANG), 0) << what << ": the run ended before the signal";
        const double cpu_before = cpuSeconds(pid);
        ::kill(pid, signo);
        double cpu_total = 0;
        const int code = waitExit(pid, 30, &cpu_total);
        EXPECT_EQ(code, 128 + signo) << what;
        // The work done after the signal: within a second. Wall time on a shared machine is
        // mostly the load (each process gets a slice of a core); 30 s catches a run that
        // ignores the signal.
        EXPECT_LT(cpu_total - cpu_before, 1.0 * kSanitizerSlowdown) << what;
        EXPECT_TRUE(names(out_dir).empty()) << what << ": left " << ::testing::PrintToString(names(out_dir));
        EXPECT_TRUE(names(tmp).empty()) << what << ": left " << ::testing::PrintToString(names(tmp));
      }
    }
  }
}

TEST(Interrupt, TemporariesOfAKilledRunAreRemovedByTheNextRun) {
  const Inputs in;
  const fs::path out_dir = freshDir("killed-out"), tmp = freshDir("killed-tmp");
  const pid_t pid = spawnMimesh(longRuns(in, (out_dir / "out.ply").string())[0], tmp);
  // Wait for the spill directory and the output parts, then kill without a chance to clean.
  const auto start = Clock::now();
  while ((names(tmp).empty() || names(out_dir).empty()) &&
         std::chrono::duration<double>(Clock::now() - start).count() < 10)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGKILL);
  EXPECT_EQ(waitExit(pid, 10), 128 + SIGKILL);
  ASSERT_FALSE(names(tmp).empty()) << "the killed run left no spill directory to clean";
  ASSERT_FALSE(names(out_dir).empty()) << "the killed run left no output temporary to clean";

  const std::string next = (out_dir / "next.ply").string();
  const CliResult r = runMimesh({"resample", in.b, "-o", next, "--cells", "20000", "--tmp-dir", tmp.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(names(out_dir), std::vector<std::string>{"next.ply"});
  EXPECT_TRUE(names(tmp).empty()) << ::testing::PrintToString(names(tmp));
}

TEST(Interrupt, FifoInputsAreRefusedAtOnceWithoutTemporaries) {
  const Inputs in;
  const fs::path dir = freshDir("fifo");
  const std::string fifo = (dir / "input.ply").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string out = (dir / "out.ply").string();
  const std::vector<std::vector<std::string>> runs = {
      {"resample", fifo, "-o", out},
      {"check", fifo},
      {"compare", fifo, in.a},
      {"compare", in.a, fifo},
      {"boolean", "union", fifo, in.a, "-o", out},
      {"csg", fifo, "-o", out},
  };
  for (const auto& args : runs) {
    const pid_t pid = spawnMimesh(args, dir);
    const int code = waitExit(pid, 5);
    // check says 2 for an unreadable file (check_command.cpp); the rest 1.
    EXPECT_TRUE(code == 1 || (code == 2 && args[0] == "check"))
        << args[0] << " " << args[1] << ": exit " << code << ", must fail at once, not wait for a writer";
    EXPECT_EQ(names(dir), std::vector<std::string>{"input.ply"}) << args[0];
  }
  const CliResult r = runMimesh({"resample", fifo, "-o", out});
  EXPECT_NE(r.err.find(fifo + ": not a regular file (a FIFO)"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace mi::test
