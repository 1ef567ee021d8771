// mimesh: Marching Intersections resampling from the command line. Every subcommand hands its
// outcome here (commands.h), which turns it into a message on stderr and an exit code: 0
// success, 1 failure, 2 bad usage, 128 + the signal after SIGINT (130) or SIGTERM (143),
// whatever the run returned.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "commands.h"
#include "interrupt.h"
#include "mi/version.h"
#if MI_WITH_MPI
#include "mi/dist/mpi_batch_ranks.h"
#include "mi/dist/mpi_session.h"
#endif

namespace {

// Prints a failure (once per job: under mpirun rank 0 tells what the ranks agreed on) and
// gives the exit code: 0 success, 1 failure or defects found, 2 usage error.
int exitCodeOf(const mi::cli::Outcome& outcome) {
  if (outcome.status.isOk()) return outcome.found_defects ? 1 : 0;
  if (mi::cli::isReportingRank()) std::fprintf(stderr, "mimesh: %s\n", outcome.status.toString().c_str());
  return outcome.usage_failure || outcome.status.code() == mi::StatusCode::kInvalidArgument ? 2 : 1;
}

}  // namespace

int main(int argc, char** argv) {
#if MI_WITH_MPI
  // Under mpirun every rank runs the command (docs/distributed.md); alone, MPI stays untouched.
  mi::dist::MpiSession mpi(argc, argv);
  if (mi::dist::MpiSession::active() &&
      (argc < 2 || (std::string(argv[1]) != "resample" && std::string(argv[1]) != "batch"))) {
    if (mi::dist::MpiSession::worldRank() == 0)
      std::fputs("mimesh: only `resample` and `batch` run across MPI ranks\n", stderr);
    return 2;
  }
#endif
  CLI::App app{"mimesh: Marching Intersections resampling of triangle meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mimesh " MIMESH_VERSION);
  mi::cli::Outcome outcome;
  mi::cli::addResampleCommand(app, outcome);
  mi::cli::addCompareCommand(app, outcome);
  mi::cli::addCheckCommand(app, outcome);
  mi::cli::addBooleanCommand(app, outcome);
  mi::cli::addCsgCommand(app, outcome);
#if MI_WITH_MPI
  mi::cli::addBatchCommand(app, outcome, []() -> std::unique_ptr<mi::ooc::BatchRanks> {
    if (!mi::dist::MpiSession::active()) return nullptr;
    return std::make_unique<mi::dist::MpiBatchRanks>(&mi::cli::interruptToken());
  });
#else
  mi::cli::addBatchCommand(app, outcome);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const std::bad_alloc&) {
    // Sizes are checked before allocating; this is the last line, reached only when the
    // machine has less memory than it reported. Catching unwinds the run, so its
    // temporaries are removed.
    std::fputs("mimesh: out of memory\n", stderr);
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mimesh: internal error: %s\n", e.what());
    return 1;
  }
  const int code = exitCodeOf(outcome);
  if (const int signo = mi::cli::interruptSignal()) {
#if MI_WITH_MPI
    mpi.abandon();  // the other ranks may be waiting for this one
#endif
    return 128 + signo;
  }
  return code;
}
