// The mimesh subcommands. Each adds itself to the CLI and records its outcome for main().
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>

#include "mi/status.h"

namespace mi::ooc {
class BatchRanks;
}

namespace mi::cli {

/// Makes the ranks a batch shares its meshes with (mimesh-mpi under mpirun), or null: one process.
using BatchRanksMaker = std::function<std::unique_ptr<ooc::BatchRanks>()>;

void addResampleCommand(CLI::App& app);
void addCompareCommand(CLI::App& app);
void addCheckCommand(CLI::App& app);
void addBooleanCommand(CLI::App& app);
void addCsgCommand(CLI::App& app);
void addBatchCommand(CLI::App& app, BatchRanksMaker make_ranks = nullptr);

/// Prints a failed Status as "mimesh: <message>" and remembers the exit code.
void reportFailure(const Status& status);
/// 0 after success, 1 after a failure, 2 after a usage error found by a command.
int exitCode();
/// Records an exit code without a message (`check` on a defective mesh: 1).
void setExitCode(int code);

}  // namespace mi::cli
