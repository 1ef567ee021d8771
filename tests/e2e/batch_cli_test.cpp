// `mimesh batch` through the binary (tools/mimesh/batch_command.cpp): a folder of generated
// meshes with a broken file records the failure and resamples the rest, each output byte for
// byte the one of a single `mimesh resample` and its report that run's JSON; the summary and
// the CSV say so; a second run skips what is done and reruns what changed; SIGINT half-way
// exits 130 leaving only complete outputs, and the next run finishes the rest; two shards
// make the whole; lists, and the refusals that protect inputs. Last, a folder of a handful of
// the shared meshes (MIMESH_MESHES), killed half-way and finished.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "support/mesh_checks.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::test {
namespace {

namespace fs = std::filesystem;

// The grid of every batch here: small, so each mesh takes a fraction of a second.
const std::vector<std::string> kGrid = {"--cells", "4000"};

nlohmann::json readJson(const fs::path& path) {
  const std::string text = readFileBytes(path.string());
  EXPECT_FALSE(text.empty()) << path;
  return text.empty() ? nlohmann::json() : nlohmann::json::parse(text);
}

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Every file under `dir`, relative to it, sorted.
std::vector<std::string> filesUnder(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

// Per-mesh reports in place under `dir` (0 before it exists).
size_t reportsUnder(const fs::path& dir) {
  size_t n = 0;
  if (fs::exists(dir))
    for (const std::string& f : filesUnder(dir)) n += f.size() > 9 && f.compare(f.size() - 9, 9, ".ply.json") == 0;
  return n;
}

bool anyTemporary(const fs::path& dir) {
  for (const std::string& f : filesUnder(dir))
    if (f.find(".tmp-") != std::string::npos || f.find(".part") != std::string::npos) return true;
  return false;
}

// RFC 4180 records: fields split at commas outside quotes, "" inside quotes a quote.
std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1, std::vector<std::string>(1));
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') rows.back().back() += text[++i];
      else if (c == '"') quoted = false;
      else rows.back().back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().emplace_back();
    } else if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') {
      ++i;
      rows.emplace_back(1);
    } else {
      rows.back().back() += c;
    }
  }
  if (rows.back() == std::vector<std::string>(1)) rows.pop_back();
  return rows;
}

// The figures of a report that describe the result, not the run's timing, memory or paths.
nlohmann::json resultFigures(nlohmann::json report) {
  // "budget": the default budget is half the memory available at the time of the run.
  for (const char* volatile_key : {"output", "seconds", "peak_rss_bytes", "batch", "budget"})
    report.erase(volatile_key);
  if (report.contains("dereference")) report["dereference"].erase("seconds");
  return report;
}

struct Tree {
  fs::path dir = freshTempDir("batch-in");
  std::vector<std::string> meshes;  // relative paths of the good meshes
  std::string broken = "sub/broken.ply";
  Tree() {
    fs::create_directories(dir / "sub" / "deep");
    const std::vector<std::pair<std::string, IndexedMesh>> good = {
        {"ball.ply", icosphere({0, 0, 0}, 1.0, 3)},
        {"sub/ring.stl", torus({0, 0, 0}, 1.0, 0.3, 40, 16)},
        {"sub/deep/cube.obj", subdividedBox({0, 0, 0}, {1, 2, 1}, 4)},
        {"sub/deep/egg.ply", scale(uvSphere({0, 0, 0}, 1.0, 12, 24), {1, 1, 1.6})},
    };
    for (const auto& [name, mesh] : good) {
      ooc::OutputFormat format;
      EXPECT_TRUE(ooc::outputFormatFromPath(name, format).isOk());
      EXPECT_TRUE(ooc::writeMesh((dir / name).string(), mesh, format).isOk()) << name;
      meshes.push_back(name);
    }
    writeFileBytes((dir / broken).string(),
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                   "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 1\n");
    writeFileBytes((dir / "notes.txt").string(), "not a mesh, not listed\n");
  }
  // The output a batch writes for a mesh: its path with the extension .ply.
  static std::string outputOf(const std::string& mesh) { return fs::path(mesh).replace_extension(".ply").string(); }
};

// Single `mimesh resample` runs of each mesh of `tree`: output bytes and report.
struct Singles {
  std::map<std::string, std::string> bytes;
  std::map<std::string, nlohmann::json> reports;
  Singles(const Tree& tree, const std::vector<std::string>& grid) {
    const fs::path dir = freshTempDir("batch-singles");
    int n = 0;
    for (const std::string& mesh : tree.meshes) {
      const std::string out = (dir / (std::to_string(n) + ".ply")).string(), json = out + ".json";
      ++n;
      const CliResult r =
          runMimesh(with({"resample", (tree.dir / mesh).string(), "-o", out, "--json", json, "-q"}, grid));
      EXPECT_EQ(r.exit_code, 0) << mesh << ": " << r.err;
      bytes[mesh] = readFileBytes(out);
      reports[mesh] = readJson(json);
    }
  }
};

void expectOutputsOfSingles(const Tree& tree, const Singles& singles, const fs::path& out, const std::string& what) {
  for (const std::string& mesh : tree.meshes) {
    const fs::path output = out / Tree::outputOf(mesh);
    EXPECT_TRUE(readFileBytes(output.string()) == singles.bytes.at(mesh)) << what << ": " << output << " differs";
    const nlohmann::json report = readJson(output.string() + ".json");
    EXPECT_EQ(resultFigures(report), resultFigures(singles.reports.at(mesh))) << what << ": report of " << mesh;
  }
}

TEST(Batch, FolderWithABrokenFileRecordsItAndResamplesTheRestAsSingleRunsDo) {
  const Tree tree;
  const Singles singles(tree, kGrid);
  const fs::path out = fs::path(tempDir()) / "batch-out";
  fs::remove_all(out);
  const CliResult r = runMimesh(with({"batch", tree.dir.string(), "-o", out.string(), "-q"}, kGrid));
  EXPECT_EQ(r.exit_code, 1) << "one mesh failed: " << r.err;

  expectOutputsOfSingles(tree, singles, out, "first run");
  for (const std::string& mesh : tree.meshes) {
    IndexedMesh result;
    ASSERT_TRUE(ooc::readMesh((out / Tree::outputOf(mesh)).string(), result).isOk()) << mesh;
    expectWatertightManifoldOriented(result);
    EXPECT_EQ(readJson((out / Tree::outputOf(mesh)).string() + ".json")["batch"]["options"]["grid_value"], 4000.0);
  }
  // The broken file: its report names the error, no output; nothing half-written anywhere.
  const nlohmann::json broken = readJson((out / Tree::outputOf(tree.broken)).string() + ".json");
  EXPECT_NE(broken["error"].get<std::string>().find("broken.ply: line 10"), std::string::npos) << broken.dump();
  EXPECT_FALSE(fileExists((out / Tree::outputOf(tree.broken)).string()));
  EXPECT_FALSE(anyTemporary(out));

  const nlohmann::json summary = readJson(out / "summary.json");
  EXPECT_EQ(summary["meshes"], 5);
  EXPECT_EQ(summary["counts"], (nlohmann::json{{"run", 4}, {"skipped", 0}, {"failed", 1}, {"not run", 0}}));
  EXPECT_EQ(summary["interrupted"], false);
  uint64_t faces = 0;
  for (const auto& [mesh, report] : singles.reports) faces += report["input_triangles"].get<uint64_t>();
  EXPECT_EQ(summary["faces"], faces);

  const auto csv = parseCsv(readFileBytes((out / "summary.csv").string()));
  ASSERT_EQ(csv.size(), 6u) << readFileBytes((out / "summary.csv").string());
  EXPECT_EQ(csv[0], (std::vector<std::string>{"input", "output", "status", "faces", "output_faces", "seconds",
                                              "peak_memory_bytes", "closed", "error"}));
  std::set<std::string> listed;
  for (size_t i = 1; i < csv.size(); ++i) {
    const std::vector<std::string>& row = csv[i];
    ASSERT_EQ(row.size(), 9u);
    const std::string mesh = fs::relative(row[0], tree.dir).string();
    listed.insert(mesh);
    if (mesh == tree.broken) {
      EXPECT_EQ(row[2], "failed");
      EXPECT_NE(row[8].find("broken.ply"), std::string::npos) << row[8];
      EXPECT_EQ(row[3], "");
      continue;
    }
    const nlohmann::json& single = singles.reports.at(mesh);
    EXPECT_EQ(row[2], "run") << mesh;
    EXPECT_EQ(row[3], std::to_string(single["input_triangles"].get<uint64_t>())) << mesh;
    EXPECT_EQ(row[4], std::to_string(single["output_triangles"].get<uint64_t>())) << mesh;
    EXPECT_GT(std::stod(row[5]), 0.0) << mesh;
    EXPECT_GT(std::stoull(row[6]), 0u) << mesh;
    EXPECT_EQ(row[7], "true") << mesh;
    EXPECT_EQ(row[8], "") << mesh;
  }
  EXPECT_EQ(listed.size(), 5u) << "notes.txt is not a mesh";
  EXPECT_FALSE(listed.count("notes.txt"));
}

TEST(Batch, ASecondRunSkipsWhatIsDoneAndRerunsWhatChanged) {
  const Tree tree;
  const fs::path out = fs::path(tempDir()) / "batch-resume";
  fs::remove_all(out);
  const std::vector<std::string> run = with({"batch", tree.dir.string(), "-o", out.string(), "-q"}, kGrid);
  ASSERT_EQ(runMimesh(run).exit_code, 1);
  std::map<std::string, fs::file_time_type> written;
  for (const std::string& mesh : tree.meshes) written[mesh] = fs::last_write_time(out / Tree::outputOf(mesh));

  // Same options: nothing is written again; the broken file is tried again (and fails).
  EXPECT_EQ(runMimesh(run).exit_code, 1);
  nlohmann::json summary = readJson(out / "summary.json");
  EXPECT_EQ(summary["counts"], (nlohmann::json{{"run", 0}, {"skipped", 4}, {"failed", 1}, {"not run", 0}}));
  for (const std::string& mesh : tree.meshes)
    EXPECT_EQ(fs::last_write_time(out / Tree::outputOf(mesh)), written[mesh]) << mesh << " was written again";
  // The skipped rows keep the figures of the run that made them.
  for (const auto& row : summary["rows"])
    if (row["status"] == "skipped") {
      EXPECT_GT(row["faces"].get<uint64_t>(), 0u) << row.dump();
    }

  // A replaced input is run again, the others still skipped.
  ASSERT_TRUE(
      ooc::writeMesh((tree.dir / "ball.ply").string(), icosphere({0, 0, 0}, 2.0, 3), ooc::OutputFormat::kPlyBinary)
          .isOk());
  EXPECT_EQ(runMimesh(run).exit_code, 1);
  summary = readJson(out / "summary.json");
  EXPECT_EQ(summary["counts"], (nlohmann::json{{"run", 1}, {"skipped", 3}, {"failed", 1}, {"not run", 0}}));

  // Other options (a different grid, another inside rule) run everything again; threads,
  // slabs and the budget do not change the output, so they do not.
  EXPECT_EQ(runMimesh(with(run, {"--threads", "1", "--slabs", "3", "--max-ram", "512M"})).exit_code, 1);
  EXPECT_EQ(readJson(out / "summary.json")["counts"]["skipped"], 4);
  EXPECT_EQ(runMimesh(with(run, {"--inside", "evenodd"})).exit_code, 1);
  EXPECT_EQ(readJson(out / "summary.json")["counts"]["run"], 4);
  EXPECT_EQ(runMimesh({"batch", tree.dir.string(), "-o", out.string(), "-q", "--cells", "5000"}).exit_code, 1);
  EXPECT_EQ(readJson(out / "summary.json")["counts"]["run"], 4);
  const Singles singles(tree, {"--cells", "5000"});
  expectOutputsOfSingles(tree, singles, out, "after rerunning at --cells 5000");
}

TEST(Batch, SigintHalfWayLeavesOnlyCompleteOutputsAndTheNextRunFinishesTheRest) {
  // Five meshes of a few tenths of a second each (at 120 cells across they took 0.05 s, and a
  // loaded machine let the batch end before the signal): the signal comes while the second or a
  // later one runs.
  Tree tree;
  for (int i = 0; i < 5; ++i) {
    const std::string name = "long" + std::to_string(i) + ".ply";
    ASSERT_TRUE(ooc::writeMesh((tree.dir / name).string(), icosphere({0, 0, 0}, 1.0 + 0.1 * i, 4),
                               ooc::OutputFormat::kPlyBinary)
                    .isOk());
    tree.meshes.push_back(name);
  }
  const std::vector<std::string> grid = {"--resolution", "250"};
  const Singles singles(tree, grid);
  const fs::path out = fs::path(tempDir()) / "batch-interrupt", tmp = freshTempDir("batch-interrupt-tmp");
  fs::remove_all(out);
  const std::vector<std::string> run = with({"batch", tree.dir.string(), "-o", out.string(), "-q"}, grid);
  const pid_t pid = spawnMimesh(run, tmp.string());
  // Wait for the first report (largest meshes first: a long one), then interrupt.
  const auto start = std::chrono::steady_clock::now();
  while (reportsUnder(out) == 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 60)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGINT);
  ASSERT_EQ(waitExit(pid, 30), 130) << "the batch must stop at SIGINT with 130 (it may have ended before the signal)";

  EXPECT_FALSE(anyTemporary(out)) << ::testing::PrintToString(filesUnder(out));
  EXPECT_TRUE(fs::is_empty(tmp)) << "spill files left";
  const nlohmann::json summary = readJson(out / "summary.json");
  EXPECT_EQ(summary["interrupted"], true);
  EXPECT_GE(summary["counts"]["run"].get<int>(), 1);
  EXPECT_GE(summary["counts"]["not run"].get<int>(), 1);
  // What is there is complete: every output with its report, every report of a finished run.
  for (const std::string& mesh : tree.meshes) {
    const fs::path output = out / Tree::outputOf(mesh);
    EXPECT_EQ(fileExists(output.string()), fileExists(output.string() + ".json")) << mesh;
    if (fileExists(output.string())) {
      EXPECT_TRUE(readFileBytes(output.string()) == singles.bytes.at(mesh)) << mesh;
    }
  }

  EXPECT_EQ(runMimesh(run).exit_code, 1) << "only the broken file fails";
  const nlohmann::json resumed = readJson(out / "summary.json");
  EXPECT_EQ(resumed["counts"]["skipped"].get<int>(), summary["counts"]["run"].get<int>());
  EXPECT_EQ(resumed["counts"]["run"].get<int>() + resumed["counts"]["skipped"].get<int>(), int(tree.meshes.size()));
  EXPECT_EQ(resumed["counts"]["not run"], 0);
  expectOutputsOfSingles(tree, singles, out, "after the resumed run");
}

TEST(Batch, TwoShardsMakeTheWholeBatchWithoutOverlap) {
  const Tree tree;
  const fs::path whole = fs::path(tempDir()) / "batch-whole", shards = fs::path(tempDir()) / "batch-shards";
  fs::remove_all(whole);
  fs::remove_all(shards);
  ASSERT_EQ(runMimesh(with({"batch", tree.dir.string(), "-o", whole.string(), "-q"}, kGrid)).exit_code, 1);
  std::set<std::string> inputs;
  size_t rows = 0;
  for (const char* shard : {"0/2", "1/2"}) {
    const CliResult r =
        runMimesh(with({"batch", tree.dir.string(), "-o", shards.string(), "--shard", shard, "-q"}, kGrid));
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
    const std::string stem = std::string("summary-shard-") + shard[0] + "-of-2.json";
    const nlohmann::json summary = readJson(shards / stem);
    EXPECT_EQ(summary["counts"]["skipped"], 0) << "shards overlap";
    for (const auto& row : summary["rows"]) inputs.insert(row["input"].get<std::string>());
    rows += summary["rows"].size();
  }
  EXPECT_EQ(rows, 5u);
  EXPECT_EQ(inputs.size(), 5u);
  std::vector<std::string> expected = filesUnder(whole), got = filesUnder(shards);
  std::erase_if(expected, [](const std::string& f) { return f.rfind("summary", 0) == 0; });
  std::erase_if(got, [](const std::string& f) { return f.rfind("summary", 0) == 0; });
  EXPECT_EQ(got, expected);
  for (const std::string& mesh : tree.meshes)
    EXPECT_TRUE(readFileBytes((shards / Tree::outputOf(mesh)).string()) ==
                readFileBytes((whole / Tree::outputOf(mesh)).string()))
        << mesh;
  // A gather run over the whole list then skips everything and writes the whole summary.
  EXPECT_EQ(runMimesh(with({"batch", tree.dir.string(), "-o", shards.string(), "-q"}, kGrid)).exit_code, 1);
  EXPECT_EQ(readJson(shards / "summary.json")["counts"]["skipped"], 4);
}

TEST(Batch, TheProgressLineSaysMeshesDoneOfTheTotalAndTheirRate) {
  const Tree tree;
  const fs::path out = fs::path(tempDir()) / "batch-progress";
  fs::remove_all(out);
  const CliResult r = runMimeshInTerminal(with({"batch", tree.dir.string(), "-o", out.string()}, kGrid));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  static const std::regex frame(R"(mimesh batch (\d+)/(\d+) done  (\S+) \[\d+/\d+\] [a-z ]+)");
  int last_done = 0, frames = 0;
  for (auto it = std::sregex_iterator(r.err.begin(), r.err.end(), frame); it != std::sregex_iterator(); ++it) {
    const int done = std::stoi((*it)[1]);
    EXPECT_GE(done, last_done) << "meshes done went back";
    EXPECT_EQ((*it)[2], "5");
    EXPECT_TRUE(fs::exists(std::string((*it)[3]))) << (*it)[3] << " is not the input of the mesh under way";
    last_done = done;
    ++frames;
  }
  EXPECT_GT(frames, 0) << r.err;
  // From the second mesh on, the line gives the rate of the meshes done.
  std::smatch m;
  EXPECT_TRUE(std::regex_search(r.err, m, std::regex(R"(mimesh batch [1-4]/5 done  \S+ \[[^\r\n]*faces/s)"))) << r.err;
  // A line per mesh finished, then the counts.
  EXPECT_NE(r.err.find("mimesh batch: 5 mesh(es): 4 run, 0 skipped (done earlier), 1 failed, 0 not run"),
            std::string::npos)
      << r.err;
}

TEST(Batch, AListFileMirrorsItsEntriesUnderTheirCommonFolder) {
  const Tree tree;
  const fs::path list = fs::path(tempDir()) / "meshes.txt", out = fs::path(tempDir()) / "batch-list";
  fs::remove_all(out);
  // Relative to the current directory; comments, blank lines, CRLF; one entry missing.
  const fs::path cwd = fs::current_path();
  fs::current_path(tree.dir.parent_path());
  const std::string folder = tree.dir.filename().string();
  writeFileBytes(list.string(), "# the archive\n" + folder + "/sub/ring.stl\r\n\n" + folder + "/sub/deep/egg.ply\n" +
                                    folder + "/sub/missing.ply\n");
  const CliResult r = runMimesh(with({"batch", list.string(), "-o", out.string(), "-q"}, kGrid));
  fs::current_path(cwd);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(filesUnder(out), (std::vector<std::string>{"deep/egg.ply", "deep/egg.ply.json", "missing.ply.json",
                                                       "ring.ply", "ring.ply.json", "summary.csv", "summary.json"}));
  const nlohmann::json missing = readJson(out / "missing.ply.json");
  EXPECT_NE(missing["error"].get<std::string>().find("missing.ply"), std::string::npos) << missing.dump();
  EXPECT_EQ(readJson(out / "summary.json")["counts"],
            (nlohmann::json{{"run", 2}, {"skipped", 0}, {"failed", 1}, {"not run", 0}}));
}

TEST(Batch, RefusesOutputsThatWouldReplaceInputsOrEachOther) {
  const Tree tree;
  const fs::path out = fs::path(tempDir()) / "batch-refused";
  fs::remove_all(out);
  // Into the input folder: ball.ply would be replaced by its own output.
  CliResult r = runMimesh(with({"batch", tree.dir.string(), "-o", tree.dir.string(), "-q"}, kGrid));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("which is an input of the batch"), std::string::npos) << r.err;
  // Two meshes that differ only by their extension would write one output.
  ASSERT_TRUE(
      ooc::writeMesh((tree.dir / "ball.stl").string(), icosphere({0, 0, 0}, 1, 2), ooc::OutputFormat::kStl).isOk());
  r = runMimesh(with({"batch", tree.dir.string(), "-o", out.string(), "-q"}, kGrid));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("ball.ply"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ball.stl"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("would both write"), std::string::npos) << r.err;
  fs::remove(tree.dir / "ball.stl");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--shard", "2/2"}, {"--shard", "1"}, {"--shard", "-1/3"}, {"--lods", "2"}}) {
    r = runMimesh(with({"batch", tree.dir.string(), "-o", out.string(), "-q"}, args));
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << args[1] << ": " << r.err;
  }
  r = runMimesh({"batch", (tree.dir / "ball.ply").string(), "-o", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("is a mesh"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "a refused batch writes nothing";
}

// A folder of a handful of the shared meshes (links to the six smallest files), killed
// half-way and run again: every output the bytes of a single run.
TEST(Batch, SharedMeshesKilledHalfWayAndFinishedMatchSingleRuns) {
  const auto dir = sharedMeshDir();
  if (!dir) GTEST_SKIP() << "shared meshes folder not found (MIMESH_MESHES)";
  std::vector<std::pair<uintmax_t, std::string>> by_size;
  for (const auto& e : fs::directory_iterator(*dir))
    if (e.is_regular_file() &&
        std::set<std::string>{".ply", ".obj", ".stl", ".off"}.count(e.path().extension().string()))
      by_size.push_back({e.file_size(), e.path().string()});
  std::sort(by_size.begin(), by_size.end());
  by_size.resize(std::min<size_t>(by_size.size(), 6));
  const fs::path folder = freshTempDir("batch-shared-in"), out = fs::path(tempDir()) / "batch-shared";
  fs::remove_all(out);
  for (const auto& [size, path] : by_size) fs::create_symlink(path, folder / fs::path(path).filename());
  const std::vector<std::string> grid = {"--cells", "200000"};
  const std::vector<std::string> run = with({"batch", folder.string(), "-o", out.string(), "-q"}, grid);

  const pid_t pid = spawnMimesh(run, freshTempDir("batch-shared-tmp"));
  const auto start = std::chrono::steady_clock::now();
  while (reportsUnder(out) == 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 60)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGINT);
  ASSERT_EQ(waitExit(pid, 30), 130);
  EXPECT_FALSE(anyTemporary(out));
  const nlohmann::json first = readJson(out / "summary.json");
  EXPECT_GE(first["counts"]["run"].get<int>() + first["counts"]["failed"].get<int>(), 1);
  EXPECT_GE(first["counts"]["not run"].get<int>(), 1);

  const CliResult r = runMimesh(run);
  const nlohmann::json summary = readJson(out / "summary.json");
  EXPECT_EQ(summary["counts"]["skipped"], first["counts"]["run"]);
  EXPECT_EQ(summary["counts"]["not run"], 0);
  EXPECT_EQ(r.exit_code, summary["counts"]["failed"].get<int>() > 0 ? 1 : 0) << r.err;
  const fs::path singles = freshTempDir("batch-shared-singles");
  for (const auto& row : summary["rows"]) {
    const std::string single = (singles / "single.ply").string();
    fs::remove(single);
    const CliResult s = runMimesh(with({"resample", row["input"].get<std::string>(), "-o", single, "-q"}, grid));
    EXPECT_EQ(s.exit_code == 0, row["status"] != "failed") << row.dump() << "\n" << s.err;
    if (s.exit_code == 0) {
      EXPECT_TRUE(readFileBytes(single) == readFileBytes(row["output"].get<std::string>())) << row["input"];
    }
  }
}

}  // namespace
}  // namespace mi::test
