#include "cli_run.h"

#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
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

CliResult runMimeshInTerminal(const std::vector<std::string>& args) {
  std::vector<std::string> words{MI_MIMESH_BINARY};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  CliResult result;
  if (pid < 0) {
    ADD_FAILURE() << "forkpty failed";
    return result;
  }
  if (pid == 0) {
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(master, buffer, sizeof buffer);
    if (n > 0) result.err.append(buffer, size_t(n));
    else if (n < 0 && errno == EINTR) continue;
    else break;  // EIO once the child has closed the terminal
  }
  ::close(master);
  int status = 0;
  ::waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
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
