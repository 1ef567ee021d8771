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
