// Runs the built mimesh binary from tests (its path comes from the build: MI_MIMESH_BINARY).
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

#include "mi/types.h"

namespace mi::test {

struct CliResult {
  int exit_code = -1;
  std::string err;  ///< everything the command wrote to stderr
  std::string out;  ///< what it wrote to stdout (runMimeshKeepingStdout only)
};

/// Runs `mimesh args...` with stdout discarded and stderr captured.
CliResult runMimesh(const std::vector<std::string>& args);
/// Runs `mimesh args...` with stdout (a regular file) and stderr captured.
CliResult runMimeshKeepingStdout(const std::vector<std::string>& args);
/// Runs `program... args...` the same way (e.g. program = mpirun -np 3 mimesh-mpi).
CliResult runCommand(const std::vector<std::string>& program, const std::vector<std::string>& args);

/// Runs `mimesh args...` on a pseudo-terminal (its stdin, stdout and stderr) and returns all
/// the terminal received, as a user would see it, in `err`.
CliResult runMimeshInTerminal(const std::vector<std::string>& args);

/// Starts `mimesh args...` with TMPDIR=tmp, stdout and stderr discarded; returns its pid.
pid_t spawnMimesh(const std::vector<std::string>& args, const std::string& tmp);

/// Exit status of a spawned child (128 + signal when killed by one), or -1 after `limit` wall
/// seconds (the child is then killed). `cpu`, when given, receives the child's CPU seconds.
int waitExit(pid_t pid, double limit, double* cpu = nullptr);

/// Whole content of a file ("" when absent).
std::string readFileBytes(const std::string& path);
bool fileExists(const std::string& path);
/// Writes `bytes` to `path`, replacing it (a failed write is a test failure).
void writeFileBytes(const std::string& path, const std::string& bytes);

/// Writes `mesh` as binary PLY to tempDir()/name for a command to read; returns the path
/// (a failed write is a test failure).
std::string writeTempMesh(const std::string& name, const IndexedMesh& mesh);

}  // namespace mi::test
