// One mesh across MPI ranks (docs/distributed.md), through `mpirun mimesh resample` on this
// machine: the output bytes are those of the single-process run for 1, 2 and 3 ranks, spilling
// or not, attributes included; every rank stays within --max-ram; a rank that cannot read its
// range of the faces fails the whole job with one message, no output and no temporary file; a
// killed rank ends the job without output, and the next run removes what it left; a full spill
// disk fails the job the same way. `mpirun mimesh-mpi batch` shares the meshes of a folder out
// across the ranks: the outputs, reports and summary rows of the single-process batch, each
// mesh run by exactly one rank.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"
#include "mi/ooc/mesh_writer.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::test {
namespace {

namespace fs = std::filesystem;

constexpr uint64_t kMiB = uint64_t(1) << 20;

// mpirun -np R mimesh-mpi, oversubscribing the machine's cores (CI has two); as root, which CI is.
std::vector<std::string> mpirun(int ranks, bool with_binary = true) {
  std::vector<std::string> launcher{MI_MPIRUN, "--oversubscribe", "-np", std::to_string(ranks)};
  if (::geteuid() == 0) launcher.push_back("--allow-run-as-root");
  if (with_binary) launcher.push_back(MI_MIMESH_MPI_BINARY);
  return launcher;
}

// `mpirun ... mimesh-mpi args...`.
CliResult runRanked(int ranks, const std::vector<std::string>& args) { return runCommand(mpirun(ranks), args); }

// A closed blob with holes and an overlapping sheet, as binary STL (mapped, no vertex array:
// every rank reads only its faces), generated once.
const std::string& blob() {
  static const std::string path = [] {
    const std::string p = tempDir() + "/blob.stl";
    const std::string command =
        std::string(MI_MESHGEN_PATH) + " -n 60000 --holes 2 --sheets 1 --stl '" + p + "' 2>/dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0);
    return p;
  }();
  return path;
}

nlohmann::json readJson(const std::string& path) { return nlohmann::json::parse(readFileBytes(path)); }

const std::vector<std::string> kGrid{"--resolution", "400", "--threads", "1"};

// The run without MPI, under a budget that makes it spill (the bytes do not depend on it).
std::string singleProcessBytes() {
  static const std::string bytes = [] {
    const std::string out = tempDir() + "/single.ply", json = tempDir() + "/single.json";
    std::vector<std::string> args{
        "resample", blob(), "-o",     out, "-q", "--max-ram", std::to_string(48 + kSanitizerBudgetMiB) + "M",
        "--slabs",  "12",   "--json", json};
    args.insert(args.end(), kGrid.begin(), kGrid.end());
    const CliResult r = runMimesh(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    // It spills at 48M; under AddressSanitizer the budget it needs holds every slab in RAM.
    if (kSanitizerBudgetMiB == 0) {
      EXPECT_GT(readJson(json)["spill"]["intercepts_spilled"].get<uint64_t>(), 0u);
    }
    return readFileBytes(out);
  }();
  return bytes;
}

// 1, 2 and 3 ranks give the single process's bytes; with `budgeted`, under --max-ram with
// every rank's peak within it.
void expectRanksGiveTheSingleProcessBytes(bool budgeted) {
  ASSERT_FALSE(singleProcessBytes().empty());
  for (int ranks = 1; ranks <= 3; ++ranks) {
    const std::string label = std::to_string(ranks) + (budgeted ? " ranks under --max-ram" : " ranks");
    const fs::path dir = freshTempDir("mpi-" + std::to_string(ranks) + (budgeted ? "-budget" : ""));
    const std::string out = (dir / "out.ply").string(), json = (dir / "run.json").string();
    std::vector<std::string> args{"resample", blob(), "-o", out, "-q", "--json", json, "--tmp-dir", dir.string()};
    args.insert(args.end(), kGrid.begin(), kGrid.end());
    // Each rank is a process of its own with MPI's buffers: 64M where one process takes 48M.
    const uint64_t budget = 64 * kMiB;
    if (budgeted) args.insert(args.end(), {"--max-ram", "64M", "--slabs", "12"});
    const CliResult r = runRanked(ranks, args);
    ASSERT_EQ(r.exit_code, 0) << label << ": " << r.err;
    EXPECT_TRUE(readFileBytes(out) == singleProcessBytes()) << label;
    const nlohmann::json report = readJson(json);
    ASSERT_EQ(report["ranks"].size(), size_t(ranks)) << label;
    uint64_t faces = 0;
    for (const auto& rank : report["ranks"]) {
      faces += rank["faces"].get<uint64_t>();
      if (budgeted) {
        EXPECT_LE(rank["peak_rss_bytes"].get<uint64_t>(), budget) << label << ", rank " << rank["rank"];
      }
      // Every rank owns slabs, and sends the records of the others' slabs, only those.
      EXPECT_LT(rank["slabs"][0].get<int>(), rank["slabs"][1].get<int>()) << label;
      if (ranks > 1) {
        EXPECT_GT(rank["records_sent"].get<uint64_t>(), 0u) << label;
      } else {
        EXPECT_EQ(rank["records_sent"].get<uint64_t>(), 0u) << label;
      }
    }
    EXPECT_EQ(faces, report["input_triangles"].get<uint64_t>()) << label;
    EXPECT_EQ(entryCount(dir.string()), 2u) << label << ": only the output and its report are left";
  }
}

TEST(Mpi, RanksGiveTheSingleProcessBytes) { expectRanksGiveTheSingleProcessBytes(false); }

TEST(Mpi, RanksUnderABudgetGiveTheSingleProcessBytesAndStayWithinIt) {
  MI_SKIP_UNDER_SANITIZER();
  expectRanksGiveTheSingleProcessBytes(true);
}

TEST(Mpi, ARankThatCannotReadItsFacesFailsTheJobCleanly) {
  // A non-finite coordinate in the middle rank's range of faces: only rank 1 of 3 meets it.
  std::string bytes = readFileBytes(blob());
  uint32_t faces = 0;
  std::memcpy(&faces, bytes.data() + 80, 4);
  const uint32_t bad = faces / 2;
  const float nan = std::nanf("");
  std::memcpy(bytes.data() + 84 + 50 * size_t(bad) + 12, &nan, 4);
  const fs::path dir = freshTempDir("mpi-bad-range");
  const std::string input = (dir / "bad.stl").string(), out = (dir / "out.ply").string();
  writeFileBytes(input, bytes);
  const fs::path tmp = freshTempDir("mpi-bad-range-tmp");
  std::vector<std::string> args{"resample", input, "-o", out, "--tmp-dir", tmp.string()};
  args.insert(args.end(), kGrid.begin(), kGrid.end());
  const CliResult r = runRanked(3, args);
  EXPECT_NE(r.exit_code, 0);
  // One message, from rank 0, naming the file, the byte and the face. Every rank checks the
  // bounds of the whole mapped file (FaceRangeView::knownBounds), so the rank named is the
  // lowest of those that agree on the failure, not necessarily rank 1.
  size_t messages = 0;
  for (size_t at = r.err.find("mimesh: "); at != std::string::npos; at = r.err.find("mimesh: ", at + 1)) ++messages;
  EXPECT_EQ(messages, 1u) << r.err;
  EXPECT_NE(r.err.find(": " + input + ": byte " + std::to_string(84 + 50 * size_t(bad) + 12) +
                       ": non-finite coordinate in triangle " + std::to_string(bad)),
            std::string::npos)
      << r.err;
  EXPECT_EQ(entryCount(dir.string()), 1u) << "no output, no temporary beside it";
  EXPECT_EQ(entryCount(tmp.string()), 0u) << "no spill directory of any rank";
}

TEST(Mpi, AttributesCrossRanksWithTheirRecords) {
  const std::string input = tempDir() + "/colored.ply";
  const std::string command = std::string(MI_MESHGEN_PATH) + " -n 30000 --colors --holes 1 '" + input + "' 2>/dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const std::string single = tempDir() + "/colored-single.ply", ranked = tempDir() + "/colored-ranked.ply";
  ASSERT_EQ(runMimesh({"resample", input, "-o", single, "--resolution", "200", "-q"}).exit_code, 0);
  const CliResult r = runRanked(2, {"resample", input, "-o", ranked, "--resolution", "200", "--slabs", "6", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string bytes = readFileBytes(single);
  EXPECT_NE(bytes.find("property uchar red"), std::string::npos);
  EXPECT_TRUE(readFileBytes(ranked) == bytes);
}

// The pid of the mimesh process that is rank `rank` of the running job whose command line
// holds `marker` (its environment says the rank; the marker keeps other tests' jobs, which
// ctest may run at the same time, out).
pid_t rankPid(int rank, const std::string& marker) {
  const std::string wanted = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank);
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::error_code error;
    if (fs::read_symlink(entry.path() / "exe", error) != fs::path(MI_MIMESH_MPI_BINARY)) continue;
    std::ifstream cmdline(entry.path() / "cmdline", std::ios::binary);
    const std::string args{std::istreambuf_iterator<char>(cmdline), {}};
    if (args.find(marker) == std::string::npos) continue;
    std::ifstream in(entry.path() / "environ", std::ios::binary);
    std::stringstream environ;
    environ << in.rdbuf();
    std::string variable;
    while (std::getline(environ, variable, '\0'))
      if (variable == wanted) return pid_t(std::stoi(name));
  }
  return -1;
}

TEST(Mpi, AKilledRankEndsTheJobAndTheNextRunRemovesItsTemporaries) {
  const fs::path out_dir = freshTempDir("mpi-killed-out"), tmp = freshTempDir("mpi-killed-tmp");
  std::vector<std::string> words = mpirun(3);
  words.insert(words.end(), {"resample", blob(), "-o", (out_dir / "out.ply").string(), "--resolution", "1200",
                             "--threads", "1", "--tmp-dir", tmp.string(), "-q"});
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const pid_t job = ::fork();
  ASSERT_GE(job, 0);
  if (job == 0) {
    ::freopen("/dev/null", "w", stderr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  // Once every rank has its spill directory, kill rank 2 without a chance to clean up.
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  while (entryCount(tmp.string()) < 3 && elapsed() < 20) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const std::string marker = out_dir.string();
  const pid_t ranks[3] = {rankPid(0, marker), rankPid(1, marker), rankPid(2, marker)};
  ASSERT_GT(ranks[2], 0) << "rank 2 not found";
  ::kill(ranks[2], SIGKILL);
  int status = 0;
  while (::waitpid(job, &status, WNOHANG) == 0 && elapsed() < 60)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_LT(elapsed(), 60) << "the job did not end after a rank was killed";
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  // mpirun ends the other ranks (SIGTERM: they clean up; SIGKILL after a delay: they cannot).
  for (const pid_t pid : ranks)
    while (pid > 0 && ::kill(pid, 0) == 0 && elapsed() < 60) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(fs::exists(out_dir / "out.ply"));

  const std::string next = (out_dir / "next.ply").string();
  const CliResult r =
      runMimesh({"resample", blob(), "-o", next, "--resolution", "100", "--tmp-dir", tmp.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string left;
  for (const auto& entry : fs::directory_iterator(out_dir)) left += " " + entry.path().filename().string();
  EXPECT_EQ(entryCount(out_dir.string()), 1u) << "only the next run's output; left:" << left;
  EXPECT_EQ(entryCount(tmp.string()), 0u) << "the spill directories of every rank are gone";
}

// A spill disk that fills part-way: the rank whose spill write fails ends the job with one
// message naming the spill file, no output, and no spill directory of any rank left. The disk is
// a 512 KiB tmpfs, so the test needs to mount one (root, outside a restricted container).
TEST(Mpi, AFullSpillDiskFailsTheJobCleanly) {
  MI_SKIP_UNDER_SANITIZER();  // it spills under a 96M budget, which an instrumented process passes (81 MiB)
  const fs::path out_dir = freshTempDir("mpi-full-out"), tmp = freshTempDir("mpi-full-tmp");
  const std::string mount = "mount -t tmpfs -o size=512k tmpfs '" + tmp.string() + "' 2>/dev/null";
  if (::geteuid() != 0 || std::system(mount.c_str()) != 0) GTEST_SKIP() << "cannot mount a small tmpfs here";
  std::vector<std::string> args{"resample",
                                blob(),
                                "-o",
                                (out_dir / "out.ply").string(),
                                "--resolution",
                                "1200",
                                "--threads",
                                "1",
                                "--max-ram",
                                "96M",
                                "--tmp-dir",
                                tmp.string(),
                                "-q"};
  const CliResult r = runRanked(3, args);
  const size_t left = entryCount(tmp.string());
  EXPECT_EQ(std::system(("umount '" + tmp.string() + "'").c_str()), 0);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  size_t messages = 0;
  for (size_t at = r.err.find("mimesh: "); at != std::string::npos; at = r.err.find("mimesh: ", at + 1)) ++messages;
  EXPECT_EQ(messages, 1u) << r.err;
  EXPECT_NE(r.err.find("mimesh: no space left: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(".spill: write failed at byte "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(": No space left on device"), std::string::npos) << r.err;
  EXPECT_EQ(entryCount(out_dir.string()), 0u) << "no output, no temporary beside it";
  EXPECT_EQ(left, 0u) << "no spill directory of any rank";
}

// Every regular file under `dir`, relative to it, with its bytes.
std::map<std::string, std::string> filesUnder(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = readFileBytes(e.path().string());
  return out;
}

// A summary's rows as the figures that do not depend on who ran them or how fast.
std::vector<std::vector<std::string>> summaryRows(const fs::path& out_dir) {
  std::vector<std::vector<std::string>> rows;
  const nlohmann::json summary = readJson((out_dir / "summary.json").string());
  for (const auto& row : summary["rows"])
    rows.push_back({row["input"].dump(), row["status"].dump(), row["faces"].dump(), row["output_faces"].dump(),
                    row["closed"].dump(), row["error"].dump()});
  return rows;
}

TEST(Mpi, ABatchSharesItsMeshesAcrossRanksEachRunOnceAsTheSingleBatchRunsThem) {
  const fs::path in = freshTempDir("mpi-batch-in");
  const std::vector<std::pair<std::string, IndexedMesh>> meshes = {
      {"ball.ply", icosphere({0, 0, 0}, 1.0, 3)},
      {"small-ball.ply", icosphere({0, 0, 0}, 1.0, 1)},
      {"ring.stl", torus({0, 0, 0}, 1.0, 0.3, 40, 16)},
      {"thin-ring.stl", torus({0, 0, 0}, 1.0, 0.1, 24, 8)},
      {"cube.obj", subdividedBox({0, 0, 0}, {1, 2, 1}, 4)},
      {"egg.ply", scale(uvSphere({0, 0, 0}, 1.0, 12, 24), {1, 1, 1.6})},
  };
  for (const auto& [name, mesh] : meshes) {
    ooc::OutputFormat format;
    ASSERT_TRUE(ooc::outputFormatFromPath(name, format).isOk());
    ASSERT_TRUE(ooc::writeMesh((in / name).string(), mesh, format).isOk()) << name;
  }
  // A broken mesh: recorded as failed by whichever rank takes it, and the batch goes on.
  writeFileBytes((in / "broken.ply").string(),
                 "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                 "end_header\n0\n");
  const size_t total = meshes.size() + 1;
  const std::vector<std::string> grid{"--cells", "4000", "--threads", "1"};
  const auto batchArgs = [&](const fs::path& out) {
    std::vector<std::string> args{"batch", in.string(), "-o", out.string()};
    args.insert(args.end(), grid.begin(), grid.end());
    return args;
  };

  const fs::path single = freshTempDir("mpi-batch-single");
  const CliResult s = runMimesh(batchArgs(single));
  ASSERT_EQ(s.exit_code, 1) << "the broken mesh failed: " << s.err;
  std::map<std::string, std::string> single_files = filesUnder(single);
  single_files.erase("summary.json");
  single_files.erase("summary.csv");
  ASSERT_EQ(single_files.size(), 2 * meshes.size() + 1) << "an output and a report per mesh, the broken one's report";

  const std::regex mesh_line(R"(mimesh batch (\d+)/(\d+) ([^:]+): )");
  for (int ranks : {2, 3}) {
    const std::string label = std::to_string(ranks) + " ranks";
    const fs::path out = freshTempDir("mpi-batch-" + std::to_string(ranks));
    const CliResult r = runRanked(ranks, batchArgs(out));
    EXPECT_EQ(r.exit_code, 1) << label << ": " << r.err;
    // Every mesh has exactly one line, from the one rank that ran it.
    std::map<std::string, int> lines;
    for (auto it = std::sregex_iterator(r.err.begin(), r.err.end(), mesh_line); it != std::sregex_iterator(); ++it) {
      EXPECT_EQ((*it)[2].str(), std::to_string(total)) << label;
      ++lines[(*it)[3].str()];
    }
    EXPECT_EQ(lines.size(), total) << label << ": " << r.err;
    for (const auto& [input, count] : lines) EXPECT_EQ(count, 1) << label << ": " << input << " run more than once";
    std::map<std::string, std::string> files = filesUnder(out);
    const std::string summary_json = files["summary.json"];
    files.erase("summary.json");
    files.erase("summary.csv");
    ASSERT_EQ(files.size(), single_files.size()) << label;
    for (const auto& [name, bytes] : single_files) {
      if (name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0) {
        nlohmann::json a = nlohmann::json::parse(bytes), b = nlohmann::json::parse(files[name]);
        for (nlohmann::json* report : {&a, &b})
          for (const char* key : {"output", "seconds", "peak_rss_bytes", "budget"}) report->erase(key);
        EXPECT_EQ(a, b) << label << ": report " << name;
      } else {
        EXPECT_TRUE(files[name] == bytes) << label << ": " << name << " differs from the single batch's";
      }
    }
    ASSERT_EQ(summaryRows(single).size(), total);
    EXPECT_EQ(summaryRows(out), summaryRows(single)) << label;
    const nlohmann::json summary = nlohmann::json::parse(summary_json);
    EXPECT_EQ(summary["counts"]["run"], meshes.size()) << label;
    EXPECT_EQ(summary["counts"]["failed"], 1) << label;
    EXPECT_EQ(summary["counts"]["skipped"], 0) << label;
    EXPECT_FALSE(summary["interrupted"].get<bool>()) << label;

    // Run again: every good mesh is found done by the rank that claims it, the broken one
    // fails again, and nothing is rewritten.
    const CliResult again = runRanked(ranks, batchArgs(out));
    EXPECT_EQ(again.exit_code, 1) << label << ": " << again.err;
    const nlohmann::json second = readJson((out / "summary.json").string());
    EXPECT_EQ(second["counts"]["skipped"], meshes.size()) << label;
    EXPECT_EQ(second["counts"]["run"], 0) << label;
    EXPECT_EQ(second["counts"]["failed"], 1) << label;
    EXPECT_EQ(summaryRows(out).size(), total) << label;
  }
}

}  // namespace
}  // namespace mi::test
