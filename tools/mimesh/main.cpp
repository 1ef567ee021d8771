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

int main(int argc, char** argv) {
  CLI::App app{"mimesh: Marching Intersections resampling of triangle meshes"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mimesh " MIMESH_VERSION);
  mi::cli::addResampleCommand(app);
  mi::cli::addCompareCommand(app);
  mi::cli::addCheckCommand(app);
  mi::cli::addBooleanCommand(app);
  mi::cli::addCsgCommand(app);
  mi::cli::addBatchCommand(app);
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
  if (const int signo = mi::cli::interruptSignal()) return 128 + signo;
  return mi::cli::exitCode();
}
