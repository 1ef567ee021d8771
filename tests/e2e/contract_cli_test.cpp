// The contract of every command's files and numbers, through the binary: an output never
// replaces an input; the mesh and its report appear together or not at all; "-", symbolic
// links, FIFOs and devices are written as what they are; grid flags that size no grid are
// usage errors; an empty result is a failure; problems of the input are input errors naming
// the file and the place; `check` counts faces of no area as defects.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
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

const char* kTetraObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

std::string sphere(const std::string& dir, const std::string& name = "sphere.ply") {
  const std::string path = dir + "/" + name;
  EXPECT_TRUE(ooc::writeMesh(path, icosphere({0, 0, 0}, 1, 3), ooc::OutputFormat::kPlyBinary).isOk());
  return path;
}

std::string write(const std::string& path, const std::string& bytes) {
  writeFileBytes(path, bytes);
  return path;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Names in `dir` other than `keep`: what a run left behind.
std::vector<std::string> leftovers(const std::string& dir, const std::vector<std::string>& keep) {
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (std::find(keep.begin(), keep.end(), name) == keep.end()) left.push_back(name);
  }
  return left;
}

// ---- 1. An output is never an input --------------------------------------------------------

TEST(OutputIsInput, RefusedInEveryCommandAndTheInputIsUntouched) {
  const std::string dir = freshTempDir("same-file");
  const std::string in = sphere(dir), other = sphere(dir, "other.ply");
  const std::string bytes = readFileBytes(in);
  ASSERT_EQ(::link(in.c_str(), (dir + "/hard.ply").c_str()), 0);
  ASSERT_EQ(::symlink("sphere.ply", (dir + "/soft.ply").c_str()), 0);
  const std::string scene = write(dir + "/scene.json", R"({"root": {"mesh": "sphere.ply"}})");
  struct Case {
    std::vector<std::string> args;
    std::string named;  // the other path the message names
  };
  const std::vector<Case> cases = {
      {{"resample", in, "-o", in}, in},
      {{"resample", in, "-o", dir + "/hard.ply"}, in},
      {{"resample", in, "-o", dir + "/soft.ply"}, in},
      {{"resample", in, "-o", dir + "/out.ply", "--json", in}, in},
      {{"resample", in, "-o", dir + "/out.ply", "--json", dir + "/out.ply"}, dir + "/out.ply"},
      {{"resample", in, "-o", dir + "/out.ply", "--lods", "2", "--json", dir + "/out_lod1.ply"}, dir + "/out_lod1.ply"},
      {{"boolean", "union", other, in, "-o", in}, in},
      {{"boolean", "union", in, other, "-o", dir + "/out.ply", "--json", other}, other},
      {{"csg", scene, "-o", dir + "/sphere.ply"}, "sphere.ply"},
      {{"csg", scene, "-o", dir + "/out.ply", "--json", scene}, scene},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"--cells", "2000", "-q"});
    const CliResult r = runMimesh(args);
    std::string what;
    for (const std::string& a : c.args) what += a + " ";
    EXPECT_EQ(r.exit_code, 2) << what << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "the same file")) << what << ": " << r.err;
    EXPECT_TRUE(contains(r.err, c.named)) << what << ": " << r.err;
    EXPECT_EQ(readFileBytes(in), bytes) << what;
    EXPECT_TRUE(fs::is_symlink(dir + "/soft.ply"));
    EXPECT_FALSE(fileExists(dir + "/out.ply")) << what;
  }
  EXPECT_EQ(leftovers(dir, {"sphere.ply", "other.ply", "hard.ply", "soft.ply", "scene.json"}),
            std::vector<std::string>{});
}

TEST(OutputIsInput, BatchRefusesItsInputsAsOutputsThroughHardLinksToo) {
  const std::string dir = freshTempDir("same-file-batch");
  const std::string in = sphere(dir);
  const std::string bytes = readFileBytes(in);
  // Into its own folder: refused up front by path.
  const CliResult own = runMimesh({"batch", dir, "-o", dir, "--cells", "2000", "-q"});
  EXPECT_EQ(own.exit_code, 2) << own.err;
  EXPECT_TRUE(contains(own.err, in)) << own.err;
  EXPECT_EQ(readFileBytes(in), bytes);
  EXPECT_FALSE(fileExists(in + ".json"));
  // Into a folder where the output's name is a hard link of the input: the same inode.
  const std::string out_dir = freshTempDir("same-file-batch-out");
  ASSERT_EQ(::link(in.c_str(), (out_dir + "/sphere.ply").c_str()), 0);
  const CliResult linked =
      runMimesh({"batch", write(dir + "/list.txt", in + "\n"), "-o", out_dir, "--cells", "2000", "-q"});
  EXPECT_EQ(linked.exit_code, 1) << linked.err;
  EXPECT_EQ(readFileBytes(in), bytes);
  const nlohmann::json report = nlohmann::json::parse(readFileBytes(out_dir + "/sphere.ply.json"));
  EXPECT_TRUE(contains(report["error"].get<std::string>(), "the same file")) << report.dump();
}

// ---- 2. The mesh and its report are one result ----------------------------------------------

TEST(OneResult, AReportThatCannotBeWrittenLeavesNoMesh) {
  const std::string dir = freshTempDir("one-result");
  const std::string in = sphere(dir);
  fs::create_directory(dir + "/folder");
  const std::string out = dir + "/out.ply";
  for (const std::string& json : {std::string("/dev/full"), dir + "/folder", dir + "/missing/r.json"}) {
    for (const std::vector<std::string>& mode :
         {std::vector<std::string>{"resample", in}, {"resample", in, "--lods", "2"}, {"boolean", "union", in, in}}) {
      std::vector<std::string> args = mode;
      args.insert(args.end(), {"-o", out, "--json", json, "--cells", "2000", "-q"});
      const CliResult r = runMimesh(args);
      EXPECT_EQ(r.exit_code, 1) << json << ": " << r.err;
      EXPECT_TRUE(contains(r.err, json)) << r.err;
      EXPECT_FALSE(contains(r.err, "Success")) << r.err;
      EXPECT_EQ(leftovers(dir, {"sphere.ply", "folder"}), std::vector<std::string>{}) << mode[0] << " " << json;
    }
  }
  // check and compare say why as well.
  const CliResult check = runMimesh({"check", in, "--json", dir + "/folder"});
  EXPECT_EQ(check.exit_code, 2) << check.err;
  EXPECT_TRUE(contains(check.err, dir + "/folder") && contains(check.err, "directory")) << check.err;
}

TEST(OneResult, AnEarlierOutputStaysWhenTheReportFails) {
  const std::string dir = freshTempDir("one-result-earlier");
  const std::string in = sphere(dir), out = dir + "/out.ply";
  write(out, "earlier");
  const CliResult r = runMimesh({"resample", in, "-o", out, "--json", "/dev/full", "--cells", "2000", "-q"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(readFileBytes(out), "earlier");
}

// ---- 3. Standard output, links, FIFOs and devices -------------------------------------------

TEST(OutputKinds, DashWritesTheMeshOrTheReportToStdoutAlone) {
  const std::string dir = freshTempDir("stdout");
  const std::string in = sphere(dir), out = dir + "/out.ply", json = dir + "/out.json";
  ASSERT_EQ(runMimesh({"resample", in, "-o", out, "--cells", "2000", "--json", json, "-q"}).exit_code, 0);
  const std::string mesh = readFileBytes(out);
  ASSERT_FALSE(mesh.empty());

  const CliResult to_stdout = runMimeshKeepingStdout({"resample", in, "-o", "-", "--cells", "2000"});
  EXPECT_EQ(to_stdout.exit_code, 0) << to_stdout.err;
  EXPECT_TRUE(to_stdout.out == mesh) << to_stdout.out.size() << " bytes on stdout, " << mesh.size() << " in the file";
  EXPECT_TRUE(contains(to_stdout.err, "triangles")) << "the summary goes to stderr: " << to_stdout.err;
  EXPECT_FALSE(fileExists("-"));

  const CliResult report = runMimeshKeepingStdout({"resample", in, "-o", out, "--cells", "2000", "--json", "-"});
  EXPECT_EQ(report.exit_code, 0) << report.err;
  const nlohmann::json j = nlohmann::json::parse(report.out);
  EXPECT_EQ(j["output_triangles"], nlohmann::json::parse(readFileBytes(json))["output_triangles"]);
  EXPECT_EQ(j["output_bytes"].get<uint64_t>(), mesh.size());

  const CliResult check = runMimeshKeepingStdout({"check", write(dir + "/tetra.obj", kTetraObj), "--json", "-"});
  EXPECT_EQ(check.exit_code, 0) << check.err;
  EXPECT_TRUE(nlohmann::json::parse(check.out)["sound"].get<bool>()) << check.out;

  const CliResult both = runMimesh({"resample", in, "-o", "-", "--json", "-", "--cells", "2000"});
  EXPECT_EQ(both.exit_code, 2) << both.err;
  EXPECT_TRUE(contains(both.err, "the same file")) << both.err;
}

TEST(OutputKinds, DevStdoutIsWrittenInPlaceNeverReplaced) {
  const std::string dir = freshTempDir("dev-stdout");
  const std::string in = sphere(dir), out = dir + "/out.ply";
  ASSERT_EQ(runMimesh({"resample", in, "-o", out, "--cells", "2000", "-q"}).exit_code, 0);
  const CliResult r =
      runMimeshKeepingStdout({"resample", in, "-o", "/dev/stdout", "--format", "ply", "--cells", "2000", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out == readFileBytes(out)) << r.out.size() << " bytes on stdout";
  const CliResult j =
      runMimeshKeepingStdout({"resample", in, "-o", out, "--json", "/dev/stdout", "--cells", "2000", "-q"});
  EXPECT_EQ(j.exit_code, 0) << j.err;
  EXPECT_TRUE(nlohmann::json::parse(j.out).contains("output_triangles"));
  EXPECT_TRUE(fs::is_symlink("/dev/stdout"));
  const CliResult null =
      runMimesh({"resample", in, "-o", "/dev/null", "--format", "ply", "--json", "/dev/null", "--cells", "2000", "-q"});
  EXPECT_EQ(null.exit_code, 0) << null.err;
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

TEST(OutputKinds, ASymlinkIsWrittenThroughToItsTarget) {
  const std::string dir = freshTempDir("symlink");
  const std::string in = sphere(dir), reference = dir + "/reference.ply";
  ASSERT_EQ(runMimesh({"resample", in, "-o", reference, "--cells", "2000", "-q"}).exit_code, 0);
  fs::create_directory(dir + "/store");
  write(dir + "/store/target.ply", "old");
  ASSERT_EQ(::symlink("store/target.ply", (dir + "/link.ply").c_str()), 0);
  const CliResult r = runMimesh({"resample", in, "-o", dir + "/link.ply", "--cells", "2000", "-q"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir + "/link.ply"));
  EXPECT_TRUE(readFileBytes(dir + "/store/target.ply") == readFileBytes(reference));
  EXPECT_EQ(leftovers(dir + "/store", {"target.ply"}), std::vector<std::string>{});
}

TEST(OutputKinds, AFifoIsWrittenInPlace) {
  const std::string dir = freshTempDir("fifo-out");
  const std::string in = sphere(dir), reference = dir + "/reference.ply", fifo = dir + "/pipe";
  ASSERT_EQ(runMimesh({"resample", in, "-o", reference, "--cells", "2000", "-q"}).exit_code, 0);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = readFileBytes(fifo); });
  const CliResult r = runMimesh({"resample", in, "-o", fifo, "--format", "ply", "--cells", "2000", "-q"});
  // Should the run have failed before opening the FIFO, this writer releases the reader.
  const int release = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
  if (release >= 0) ::close(release);
  reader.join();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(received == readFileBytes(reference)) << received.size() << " bytes through the FIFO";
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_EQ(leftovers(dir, {"sphere.ply", "reference.ply", "pipe"}), std::vector<std::string>{});
}

// ---- 4. Grid flags --------------------------------------------------------------------------

TEST(GridFlags, ValuesThatSizeNoGridAreUsageErrorsInEveryCommand) {
  const std::string dir = freshTempDir("grid-flags");
  const std::string in = sphere(dir);
  const std::string scene = write(dir + "/scene.json", R"({"root": {"primitive": "sphere", "radius": 1}})");
  const std::vector<std::vector<std::string>> commands = {
      {"resample", in, "-o", dir + "/out.ply"},
      {"batch", in + ".list", "-o", dir + "/batch"},
      {"boolean", "union", in, in, "-o", dir + "/out.ply"},
      {"csg", scene, "-o", dir + "/out.ply"},
  };
  write(in + ".list", in + "\n");
  const std::vector<std::vector<std::string>> bad = {
      {"--cells", "0"},     {"--cells", "-5"},        {"--cells", "nan"},     {"--cells", "inf"},
      {"--cells", "1e999"}, {"--cells", "12x"},       {"--resolution", "0"},  {"--resolution", "nan"},
      {"--cell-size", "0"}, {"--cell-size", "-0.01"}, {"--cell-size", "nan"}, {"--cell-size", "inf"},
  };
  for (const auto& command : commands) {
    for (const auto& flag : bad) {
      std::vector<std::string> args = command;
      args.insert(args.end(), flag.begin(), flag.end());
      args.push_back("-q");
      const CliResult r = runMimesh(args);
      EXPECT_EQ(r.exit_code, 2) << command[0] << " " << flag[0] << " " << flag[1] << ": " << r.err;
      EXPECT_TRUE(contains(r.err, flag[0]) && contains(r.err, "'" + flag[1] + "'"))
          << command[0] << " " << flag[0] << " " << flag[1] << ": " << r.err;
    }
  }
  for (const auto& flag : std::vector<std::vector<std::string>>{{"--grid-anchor", "inf,0,0"},
                                                                {"--grid-anchor", "0,nan,0"},
                                                                {"--grid-shift", "1,0,0"},
                                                                {"--grid-shift", "nan,0,0"},
                                                                {"--grid-shift", "-0.5,0,0"}}) {
    for (const auto& command : {commands[0], commands[1]}) {
      std::vector<std::string> args = command;
      args.insert(args.end(), {flag[0] + "=" + flag[1], "-q"});
      const CliResult r = runMimesh(args);
      EXPECT_EQ(r.exit_code, 2) << flag[0] << " " << flag[1] << ": " << r.err;
      EXPECT_TRUE(contains(r.err, flag[0])) << r.err;
      EXPECT_FALSE(contains(r.err, "nan cells")) << r.err;
    }
  }
  EXPECT_EQ(leftovers(dir, {"sphere.ply", "sphere.ply.list", "scene.json"}), std::vector<std::string>{});
}

TEST(GridFlags, AGridTooFineIsRefusedInFewWords) {
  const std::string dir = freshTempDir("grid-fine");
  const std::string in = sphere(dir);
  for (const char* size : {"1e-300", "1e-9"}) {
    const CliResult r = runMimesh({"resample", in, "-o", dir + "/out.ply", "--cell-size", size, "-q"});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, "grid too large")) << r.err;
    EXPECT_LT(r.err.size(), 200u) << r.err;
    EXPECT_FALSE(fileExists(dir + "/out.ply"));
  }
}

// ---- 5. An empty result is a failure --------------------------------------------------------

TEST(EmptyResult, AGridTooCoarseFailsWithoutOutput) {
  const std::string dir = freshTempDir("empty-result");
  const std::string in = sphere(dir);
  for (const std::vector<std::string>& extra : {std::vector<std::string>{}, {"--lods", "2"}}) {
    std::vector<std::string> args = {"resample", in,  "-o", dir + "/out.ply", "--json", dir + "/out.json",
                                     "--cells",  "1", "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const CliResult r = runMimesh(args);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_TRUE(contains(r.err, in) && contains(r.err, "empty") && contains(r.err, "finer grid")) << r.err;
    EXPECT_EQ(leftovers(dir, {"sphere.ply"}), std::vector<std::string>{});
  }
  // A coarse level of a pyramid that comes out empty fails the run too, naming the level.
  const CliResult lods = runMimesh({"resample", in, "-o", dir + "/out.ply", "--cells", "60", "--lods", "4", "-q"});
  EXPECT_EQ(lods.exit_code, 1) << lods.err;
  EXPECT_TRUE(contains(lods.err, "level")) << lods.err;
  EXPECT_EQ(leftovers(dir, {"sphere.ply"}), std::vector<std::string>{});
}

// ---- 6. Input problems are input errors -----------------------------------------------------

TEST(InputErrors, NameTheFileAndThePlaceWithExitOne) {
  const std::string dir = freshTempDir("input-errors");
  auto plyAscii = [](const std::string& vertices, const std::string& faces) {
    return "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 4\nproperty list uchar int vertex_indices\nend_header\n" +
           vertices + faces;
  };
  const std::string tetra_faces = "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  std::string stl(80, ' ');
  const uint32_t one = 1;
  stl.append(reinterpret_cast<const char*>(&one), 4);
  const float corners[12] = {0, 0, 0, 0, 0, 0, 1, NAN, 0, 0, 1, 0};
  stl.append(reinterpret_cast<const char*>(corners), sizeof corners);
  stl.append(2, '\0');
  struct Case {
    std::string name, content, where;
  };
  const std::vector<Case> cases = {
      {"point.ply", plyAscii("1 1 1\n1 1 1\n1 1 1\n1 1 1\n", tetra_faces), "every vertex lies on the plane x = 1"},
      {"flat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n", "plane z = 0"},
      {"nan.stl", stl, "byte 112"},
      {"float_overflow.ply", plyAscii("0 0 0\n1e39 0 0\n0 1 0\n0 0 1\n", tetra_faces), "line 11"},
      {"negative_index.ply", plyAscii("0 0 0\n1 0 0\n0 1 0\n0 0 1\n", "3 0 2 1\n3 0 1 -1\n3 0 3 2\n3 1 2 3\n"),
       "index -1"},
  };
  for (const Case& c : cases) {
    const std::string in = write(dir + "/" + c.name, c.content);
    const CliResult r = runMimesh({"resample", in, "-o", dir + "/out.ply", "--cells", "1000", "-q"});
    EXPECT_EQ(r.exit_code, 1) << c.name << ": " << r.err;
    EXPECT_TRUE(contains(r.err, in + ": ")) << c.name << ": " << r.err;
    EXPECT_TRUE(contains(r.err, c.where)) << c.name << ": " << r.err;
    EXPECT_FALSE(fileExists(dir + "/out.ply")) << c.name;
  }
}

// ---- 7. check: faces of no area are defects -------------------------------------------------

TEST(CheckDegenerate, FacesOfNoAreaMakeTheMeshDefective) {
  const std::string dir = freshTempDir("check-degenerate");
  struct Case {
    std::string name, obj;
    uint64_t zero_area, repeated;
  };
  const std::vector<Case> cases = {
      {"point.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n", 4, 0},
      {"collinear.obj", "v 0 0 0\nv 1 1 1\nv 2 2 2\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n", 1, 0},
      {"repeated.obj", std::string(kTetraObj) + "f 1 1 2\n", 0, 1},
  };
  for (const Case& c : cases) {
    const std::string in = write(dir + "/" + c.name, c.obj);
    const CliResult r = runMimeshKeepingStdout({"check", in, "--json", dir + "/check.json"});
    EXPECT_EQ(r.exit_code, 1) << c.name << ": " << r.out << r.err;
    EXPECT_TRUE(contains(r.out, "DEFECTIVE")) << r.out;
    const nlohmann::json j = nlohmann::json::parse(readFileBytes(dir + "/check.json"));
    EXPECT_EQ(j["zero_area_triangles"].get<uint64_t>(), c.zero_area) << c.name;
    EXPECT_EQ(j["degenerate_triangles"].get<uint64_t>(), c.repeated) << c.name;
    EXPECT_FALSE(j["sound"].get<bool>()) << c.name;
  }
  const CliResult tetra = runMimesh({"check", write(dir + "/tetra.obj", kTetraObj)});
  EXPECT_EQ(tetra.exit_code, 0) << tetra.err;
}

// ---- 8. Simplification targets -------------------------------------------------------------

TEST(SimplifyTargets, MetWithinFivePercentClosedOrAFailureSayingWhy) {
  const std::string dir = freshTempDir("simplify-targets");
  const std::string in = dir + "/tori.ply";
  ASSERT_TRUE(ooc::writeMesh(in, merge(torus({0, 0, 0}, 2.0, 0.6, 96, 48), torus({5.5, 0.4, 0.9}, 1.5, 0.4, 80, 40)),
                             ooc::OutputFormat::kPlyBinary)
                  .isOk());
  auto run = [&](std::vector<std::string> extra, nlohmann::json& report) {
    std::vector<std::string> args = {"resample",        in,  "-o", dir + "/out.ply", "--cells", "200000", "--json",
                                     dir + "/out.json", "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const CliResult r = runMimesh(args);
    if (r.exit_code == 0) report = nlohmann::json::parse(readFileBytes(dir + "/out.json"));
    return r;
  };
  nlohmann::json report;
  for (const std::vector<std::string>& target :
       {std::vector<std::string>{"--target-faces", "3000"}, {"--target-ratio", "0.25"}}) {
    const CliResult r = run(target, report);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const double aimed = double(report["simplify"]["target_triangles"].get<uint64_t>());
    const double got = double(report["simplify"]["output_triangles"].get<uint64_t>());
    EXPECT_LE(got, 1.05 * aimed) << target[0];
    EXPECT_GE(got, 0.95 * aimed) << target[0];
    const CliResult check = runMimesh({"check", dir + "/out.ply"});
    EXPECT_EQ(check.exit_code, 0) << target[0] << ": " << check.err;
  }
  EXPECT_NEAR(double(report["simplify"]["target_triangles"].get<uint64_t>()),
              0.25 * double(report["output_triangles"].get<uint64_t>()), 1.0);
  // An error bound alone: fewer triangles than MI's, within the bound.
  const CliResult bounded = run({"--target-error", "0.002"}, report);
  ASSERT_EQ(bounded.exit_code, 0) << bounded.err;
  EXPECT_LT(report["simplify"]["output_triangles"].get<uint64_t>(), report["output_triangles"].get<uint64_t>());
  EXPECT_LE(report["simplify"]["relative_error"].get<double>(), 0.002);
  // Two tori cannot keep their genus in 8 triangles: a failure that says why, no output.
  fs::remove(dir + "/out.ply");
  fs::remove(dir + "/out.json");
  const CliResult tiny = run({"--target-faces", "8"}, report);
  EXPECT_EQ(tiny.exit_code, 1) << tiny.err;
  EXPECT_TRUE(contains(tiny.err, "closed and manifold") && contains(tiny.err, "coarser grid")) << tiny.err;
  EXPECT_FALSE(fileExists(dir + "/out.ply"));
  EXPECT_EQ(runMimesh({"resample", in, "-o", dir + "/x.ply", "--target-ratio", "1.5"}).exit_code, 2);
  EXPECT_EQ(runMimesh({"resample", in, "-o", dir + "/x.ply", "--target-error", "nan"}).exit_code, 2);
}

}  // namespace
}  // namespace mi::test
