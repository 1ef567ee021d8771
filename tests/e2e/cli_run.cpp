#include "cli_run.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>
#include <thread>

#include "mi/ooc/mesh_writer.h"
#include "support/test_env.h"

extern char** environ;

namespace mi::test {

namespace {

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

CliResult runCapturing(const std::vector<std::string>& program, const std::vector<std::string>& args,
                       bool keep_stdout) {
  static int counter = 0;
  const std::string err_path = tempDir() + "/stderr-" + std::to_string(counter) + ".txt";
  const std::string out_path = tempDir() + "/stdout-" + std::to_string(counter++) + ".txt";
  std::string command;
  for (const std::string& w : program) {
    if (!command.empty()) command += ' ';
    command += shellQuote(w);
  }
  for (const std::string& a : args) command += " " + shellQuote(a);
  command += " >";
  command += keep_stdout ? shellQuote(out_path) : std::string("/dev/null");
  command += " 2>" + shellQuote(err_path) + " </dev/null";
  const int status = std::system(command.c_str());
  CliResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.err = readFileBytes(err_path);
  if (keep_stdout) result.out = readFileBytes(out_path);
  return result;
}

}  // namespace

CliResult runMimesh(const std::vector<std::string>& args) { return runCommand({MI_MIMESH_BINARY}, args); }

CliResult runMimeshKeepingStdout(const std::vector<std::string>& args) {
  return runCapturing({MI_MIMESH_BINARY}, args, /*keep_stdout=*/true);
}

CliResult runCommand(const std::vector<std::string>& program, const std::vector<std::string>& args) {
  return runCapturing(program, args, /*keep_stdout=*/false);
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

pid_t spawnMimesh(const std::vector<std::string>& args, const std::string& tmp) {
  std::vector<std::string> argv_s{MI_MIMESH_BINARY};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s{"TMPDIR=" + tmp};
  for (char** e = environ; *e; ++e)
    if (std::string_view(*e).rfind("TMPDIR=", 0) != 0) env_s.push_back(*e);
  std::vector<char*> env;
  for (std::string& e : env_s) env.push_back(e.data());
  env.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), env.data()), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int waitExit(pid_t pid, double limit, double* cpu) {
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    int status = 0;
    rusage usage{};
    if (::wait4(pid, &status, WNOHANG, &usage) == pid) {
      if (cpu)
        *cpu = double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
               1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > limit) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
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
