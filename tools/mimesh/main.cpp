// mimesh: Marching Intersections resampling from the command line. Every subcommand turns a
// Status into a message on stderr and an exit code: 0 success, 1 failure, 2 bad usage, 128 +
// the signal after SIGINT (130) or SIGTERM (143), whatever the run returned.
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
  mi::cli::addResampleCommand(app);
  mi::cli::addCompareCommand(app);
  mi::cli::addCheckCommand(app);
  mi::cli::addBooleanCommand(app);
  mi::cli::addCsgCommand(app);
#if MI_WITH_MPI
  mi::cli::addBatchCommand(app, []() -> std::unique_ptr<mi::ooc::BatchRanks> {
    if (!mi::dist::MpiSession::active()) return nullptr;
    return std::make_unique<mi::dist::MpiBatchRanks>(&mi::cli::interruptToken());
  });
#else
  mi::cli::addBatchCommand(app);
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
  if (const int signo = mi::cli::interruptSignal()) {
#if MI_WITH_MPI
    mpi.abandon();  // the other ranks may be waiting for this one
#endif
    return 128 + signo;
  }
  return mi::cli::exitCode();
}
