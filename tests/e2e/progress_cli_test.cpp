// The progress line as a user sees it: the binary runs on a pseudo-terminal, and the frames it
// draws are checked for every stage of every mode, percent that never goes back within a
// stage, no rate before a stage has warmed up, and silence off a terminal unless asked.
#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <string>
#include <vector>

#include "cli_run.h"
#include "mi/ooc/mesh_writer.h"
#include "support/test_env.h"
#include "support/test_meshes.h"

namespace mi {
namespace {

struct Frame {
  int index = 0, count = 0;
  std::string stage;
  int percent = -1;  ///< -1: no percent shown
  bool rate = false, done = false;
};

// Splits what the terminal received at carriage returns and newlines and parses the lines
// "mimesh [i/n] stage [p%] [rate] elapsed m:ss [ETA m:ss]" and "mimesh [i/n] stage done ...".
std::vector<Frame> frames(const std::string& terminal) {
  static const std::regex line(R"(^mimesh \[(\d+)/(\d+)\] ([a-z ]+?)( done| +(\d+)%|  elapsed)(.*)$)");
  std::vector<Frame> out;
  std::string current;
  auto flush = [&] {
    std::string text;
    for (size_t i = 0; i < current.size(); ++i) {
      if (current[i] == '\033') {  // CSI sequence: ESC [ ... final byte
        while (i < current.size() && !(current[i] >= '@' && current[i] <= '~' && current[i] != '[')) ++i;
        continue;
      }
      text += current[i];
    }
    current.clear();
    std::smatch m;
    if (!std::regex_match(text, m, line)) return;
    Frame f;
    f.index = std::stoi(m[1]);
    f.count = std::stoi(m[2]);
    f.stage = m[3];
    f.done = m[4] == " done";
    if (m[5].matched) f.percent = std::stoi(m[5]);
    f.rate = std::string(m[6]).find("/s") != std::string::npos;
    out.push_back(f);
  };
  for (char c : terminal) {
    if (c == '\r' || c == '\n') flush();
    else current += c;
  }
  flush();
  return out;
}

void expectStages(const std::vector<Frame>& fs, const std::vector<std::string>& stages, const std::string& what) {
  std::set<std::string> seen;
  for (const Frame& f : fs) seen.insert(f.stage);
  for (const std::string& s : stages) EXPECT_TRUE(seen.count(s)) << what << ": no frame of stage '" << s << "'";
  // Within a stage: the same position in the plan, percent never decreasing, no rate on the
  // frame that enters it; stages go forward.
  int index = 0, percent = -1;
  std::string stage;
  for (const Frame& f : fs) {
    EXPECT_GE(f.index, index) << what << ": stage " << f.stage << " came back";
    EXPECT_LE(f.index, f.count) << what;
    if (f.stage != stage || f.index != index) {
      EXPECT_FALSE(f.rate) << what << ": a rate on the first frame of " << f.stage;
      stage = f.stage;
      index = f.index;
      percent = -1;
    }
    if (f.percent >= 0) {
      EXPECT_GE(f.percent, percent) << what << ": percent of " << f.stage << " went back";
      EXPECT_LE(f.percent, 100) << what;
      percent = f.percent;
    }
  }
}

std::string sphere(const std::string& name, int level) {
  return test::writeTempMesh(name, test::icosphere({0, 0, 0}, 1, level));
}

TEST(ProgressLine, ResampleShowsEveryStageOnATerminal) {
  const std::string in = sphere("progress_sphere.ply", 6), out = test::tempDir() + "/progress_out.ply";
  const test::CliResult r = test::runMimeshInTerminal({"resample", in, "-o", out, "--cells", "200000"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expectStages(frames(r.err), {"scan", "plan", "discretize", "reconstruct", "write"}, "resample");
  // The summary follows the cleared line.
  EXPECT_NE(r.err.find("mimesh " + in + " -> " + out), std::string::npos) << r.err;
}

TEST(ProgressLine, EveryModeShowsItsStages) {
  const std::string in = sphere("progress_modes.ply", 5), other = test::tempDir() + "/progress_other.ply";
  ASSERT_TRUE(ooc::writeMesh(other, test::icosphere({0.5, 0, 0}, 1, 5), ooc::OutputFormat::kPlyBinary).isOk());
  const std::string obj = test::tempDir() + "/progress_modes.obj";
  ASSERT_TRUE(ooc::writeMesh(obj, test::icosphere({0, 0, 0}, 1, 5), ooc::OutputFormat::kObj).isOk());
  const std::string scene = test::tempDir() + "/progress_scene.json";
  test::writeFileBytes(scene, R"({"grid": {"cells": 20000}, "root": {"op": "union", "children": [
                                 {"primitive": "box", "size": [2, 2, 2]}, {"primitive": "sphere", "radius": 1.25}]}})");
  const std::string out = test::tempDir() + "/progress_mode_out.ply";
  struct Mode {
    std::vector<std::string> args, stages;
  };
  const std::vector<Mode> modes = {
      {{"resample", obj, "-o", out, "--cells", "20000"}, {"read", "scan", "discretize", "reconstruct", "write"}},
      {{"resample", in, "-o", out, "--cells", "20000", "--target-faces", "2000"},
       {"scan", "discretize", "reconstruct", "simplify", "write"}},
      // A pyramid maps its binary PLY under the budget, as a resample does: no read stage.
      {{"resample", in, "-o", out, "--cells", "20000", "--lods", "2"},
       {"scan", "plan", "discretize", "reconstruct", "write"}},
      {{"resample", obj, "-o", out, "--cells", "20000", "--lods", "2"},
       {"read", "scan", "plan", "discretize", "reconstruct", "write"}},
      {{"boolean", "union", in, other, "-o", out, "--cells", "20000"}, {"read", "discretize", "reconstruct", "write"}},
      {{"csg", scene, "-o", out}, {"discretize", "reconstruct", "write"}},
  };
  for (const Mode& m : modes) {
    const test::CliResult r = test::runMimeshInTerminal(m.args);
    ASSERT_EQ(r.exit_code, 0) << m.args[0] << ": " << r.err;
    expectStages(frames(r.err), m.stages, m.args[0] + " " + m.args.back());
  }
}

TEST(ProgressLine, SilentOffATerminalUnlessAskedAndWithQuiet) {
  const std::string in = sphere("progress_quiet.ply", 4), out = test::tempDir() + "/progress_quiet_out.ply";
  const test::CliResult piped = test::runMimesh({"resample", in, "-o", out, "--cells", "20000"});
  ASSERT_EQ(piped.exit_code, 0) << piped.err;
  EXPECT_TRUE(frames(piped.err).empty()) << piped.err;
  const test::CliResult forced = test::runMimesh({"resample", in, "-o", out, "--cells", "20000", "--progress"});
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_FALSE(frames(forced.err).empty()) << forced.err;
  EXPECT_EQ(forced.err.find('\r'), std::string::npos) << "log mode writes whole lines";
  const test::CliResult quiet = test::runMimeshInTerminal({"resample", in, "-o", out, "--cells", "20000", "-q"});
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_TRUE(frames(quiet.err).empty()) << quiet.err;
}

}  // namespace
}  // namespace mi
