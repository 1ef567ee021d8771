// The contract of every command's files and numbers, through the binary: an output never
// replaces an input; the mesh and its report appear together or not at all; "-", symbolic
// links, FIFOs and devices are written as what they are; grid flags that size no grid are
// usage errors; an empty result is a failure; problems of the input are input errors naming
// the file and the place; `check` counts faces of no area as defects.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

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
      {"--cells", "0"},       {"--cells", "-5"},          {"--cells", "nan"},         {"--cells", "inf"},
      {"--cells", "1e999"},   {"--cells", "12x"},         {"--resolution", "0"},      {"--resolution", "nan"},
      {"--cell-size", "0"},   {"--cell-size", "-0.01"},   {"--cell-size", "nan"},     {"--cell-size", "inf"},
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
  for (const auto& flag : std::vector<std::vector<std::string>>{
           {"--grid-anchor", "inf,0,0"}, {"--grid-anchor", "0,nan,0"}, {"--grid-shift", "1,0,0"},
           {"--grid-shift", "nan,0,0"}, {"--grid-shift", "-0.5,0,0"}}) {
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

}  // namespace
}  // namespace mi::test
