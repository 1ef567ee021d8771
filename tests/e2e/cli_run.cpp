#include "cli_run.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "mi/ooc/mesh_writer.h"
#include "support/test_env.h"

namespace mi::test {

namespace {

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

CliResult runMimesh(const std::vector<std::string>& args) {
  static int counter = 0;
  const std::string err_path = tempDir() + "/stderr-" + std::to_string(counter++) + ".txt";
  std::string command = shellQuote(MI_MIMESH_BINARY);
  for (const std::string& a : args) command += " " + shellQuote(a);
  command += " >/dev/null 2>" + shellQuote(err_path) + " </dev/null";
  const int status = std::system(command.c_str());
  CliResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.err = readFileBytes(err_path);
  return result;
}

std::string readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeFileBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  EXPECT_TRUE(out.good()) << path;
}

bool fileExists(const std::string& path) { return std::filesystem::exists(path); }

std::string writeTempMesh(const std::string& name, const IndexedMesh& mesh) {
  const std::string path = tempDir() + "/" + name;
  EXPECT_TRUE(ooc::writeMesh(path, mesh, ooc::OutputFormat::kPlyBinary).isOk()) << path;
  return path;
}

}  // namespace mi::test
