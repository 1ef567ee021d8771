// The mimesh subcommands. Each adds itself to the CLI and hands its outcome to main(), which
// prints a failure and decides the exit code.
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

/// What the command that ran found, for main() to print and turn into an exit code: 0 after
/// success, 1 after a failure, 2 after a usage error (kInvalidArgument) found by the command.
struct Outcome {
  Status status;               ///< a failure, printed by main() as "mimesh: <message>"
  bool usage_failure = false;  ///< a failure exits 2 whatever its code (`check` of an unreadable file)
  bool found_defects = false;  ///< success, but exit 1: `check` of a defective mesh, a batch with a failed mesh
};

void addResampleCommand(CLI::App& app, Outcome& outcome);
void addCompareCommand(CLI::App& app, Outcome& outcome);
void addCheckCommand(CLI::App& app, Outcome& outcome);
void addBooleanCommand(CLI::App& app, Outcome& outcome);
void addCsgCommand(CLI::App& app, Outcome& outcome);
void addBatchCommand(CLI::App& app, Outcome& outcome, BatchRanksMaker make_ranks = nullptr);

/// Whether this process prints the run's messages: always alone; under mpirun, rank 0 (the
/// ranks agreed on the failure, slab_ranks.h), or every rank that runs a mesh of its own (`alone`).
bool isReportingRank(bool alone = false);

}  // namespace mi::cli
