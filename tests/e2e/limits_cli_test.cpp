// Hostile but fair inputs and arguments through the binary: no subcommand dies by a signal or
// an uncaught exception; nesting is bounded with a clear error; sizes are refused before any
// allocation, quickly, with no output and no temporary file left.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "cli_run.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi::test {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) { return test::freshTempDir(name); }

size_t entries(const fs::path& dir) { return test::entryCount(dir.string()); }

std::string repeat(const std::string& s, size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (size_t i = 0; i < n; ++i) out += s;
  return out;
}

// Runs mimesh with the output in a fresh folder; expects `exit_code`, a message containing
// `message`, no output, no temporary file, and a prompt answer.
void expectRefused(const std::string& name, std::vector<std::string> args, int exit_code, const std::string& message) {
  const fs::path out_dir = freshDir("limits-" + name);
  for (std::string& a : args)
    if (a == "OUT") a = (out_dir / "out.ply").string();
  const auto start = std::chrono::steady_clock::now();
  const CliResult r = runMimesh(args);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, exit_code) << name << ": " << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << name << ": " << r.err;
  EXPECT_EQ(entries(out_dir), 0u) << name << ": files left behind";
  EXPECT_LT(seconds, 10.0) << name << ": a refusal must come before the work";
}

std::string writeScene(const std::string& name, const std::string& json) {
  const std::string path = tempDir() + "/" + name;
  writeFileBytes(path, json);
  return path;
}

TEST(Limits, DeeplyNestedScenesAreRefusedWithTheNode) {
  const size_t depth = 5000;
  std::string json = "{\"root\": ";
  for (size_t i = 0; i < depth; ++i) json += "{\"op\": \"union\", \"children\": [";
  json += "{\"primitive\": \"sphere\", \"radius\": 1}";
  for (size_t i = 0; i < depth; ++i) json += "]}";
  json += "}";
  expectRefused("nested-scene", {"csg", writeScene("nested.json", json), "-o", "OUT"}, 1,
                "the scene nests deeper than 256 levels");
}

TEST(Limits, DeeplyNestedExpressionsAreRefusedWithTheColumn) {
  const std::string parens = repeat("(", 30000) + "x" + repeat(")", 30000);
  const std::string minus = repeat("-", 200000) + "x";
  for (const auto& [name, expression] : {std::pair{"parentheses", parens}, std::pair{"minus", minus}}) {
    const std::string scene =
        writeScene(std::string(name) + ".json",
                   R"({"root": {"implicit": ")" + expression + R"(", "bounds": [[-1, -1, -1], [1, 1, 1]]}})");
    expectRefused(name, {"csg", scene, "-o", "OUT"}, 1, "nests deeper than 256 levels");
  }
}

TEST(Limits, NumbersBeyondDoubleAreAJsonError) {
  const std::string scene = writeScene("huge.json", R"({"root": {"primitive": "sphere", "radius": 1e999}})");
  expectRefused("radius-1e999", {"csg", scene, "-o", "OUT"}, 1, "malformed JSON: number overflow");
}

TEST(Limits, HugeGridsAreRefusedBeforeAllocation) {
  const std::string sphere = writeScene("sphere.json", R"({"root": {"primitive": "sphere", "radius": 1}})");
  const std::string in_file =
      writeScene("sphere-grid.json", R"({"grid": {"cells": 1e12}, "root": {"primitive": "sphere", "radius": 1}})");
  const std::string a = writeTempMesh("limits-a.ply", icosphere({0, 0, 0}, 1, 2));
  const std::string b = writeTempMesh("limits-b.ply", icosphere({0.3, 0, 0}, 1, 2));
  expectRefused("csg-cells", {"csg", sphere, "-o", "OUT", "--cells", "1e12"}, 1, "before any intercept");
  expectRefused("csg-grid-cells", {"csg", in_file, "-o", "OUT"}, 1, "before any intercept");
  // A grid whose one layer passes the budget is refused by the run planner, naming a budget.
  const std::string named = "is too small for this run";
  expectRefused("csg-resolution", {"csg", sphere, "-o", "OUT", "--resolution", "1000000"}, 1, named);
  expectRefused("boolean-resolution", {"boolean", "union", a, b, "-o", "OUT", "--resolution", "1000000"}, 1, named);
  expectRefused("boolean-cells", {"boolean", "union", a, b, "-o", "OUT", "--cells", "1e12"}, 1, "before any intercept");
}

TEST(Limits, CompareSampleCountsAreBounded) {
  const std::string a = writeTempMesh("limits-c.ply", icosphere({0, 0, 0}, 1, 2));
  for (const char* samples : {"10000000000", "18446744073709551615"}) {
    const CliResult r = runMimesh({"compare", a, a, "--samples", samples});
    EXPECT_EQ(r.exit_code, 2) << samples << ": " << r.err;
    EXPECT_NE(r.err.find("--samples"), std::string::npos) << r.err;
  }
}

// An output folder on a disk that fills part-way through the output (a 256 KiB tmpfs; the
// output takes megabytes): exit 1, one message naming the output and the byte, and the
// folder and the spill folder left empty. Needs root to mount the tmpfs, else skipped.
TEST(Limits, AFullOutputDiskFailsTheRunCleanly) {
  const fs::path out_dir = freshDir("limits-full-output"), tmp = freshDir("limits-full-output-tmp");
  const std::string mount = "mount -t tmpfs -o size=256k tmpfs '" + out_dir.string() + "' 2>/dev/null";
  if (::geteuid() != 0 || std::system(mount.c_str()) != 0) GTEST_SKIP() << "cannot mount a small tmpfs here";
  const std::string input = writeTempMesh("limits_full_output.ply", test::icosphere({0, 0, 0}, 1.0, 4));
  const std::string output = (out_dir / "out.ply").string();
  const CliResult r =
      runMimesh({"resample", input, "-o", output, "--resolution", "200", "--tmp-dir", tmp.string(), "-q"});
  const size_t left = entries(out_dir);
  EXPECT_EQ(std::system(("umount '" + out_dir.string() + "'").c_str()), 0);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("mimesh: no space left: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(": write failed at byte "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(output), std::string::npos) << r.err;
  EXPECT_EQ(left, 0u) << "no output, no temporary or part file beside it";
  EXPECT_EQ(entries(tmp), 0u) << "no spill directory";
}

}  // namespace
}  // namespace mi::test
