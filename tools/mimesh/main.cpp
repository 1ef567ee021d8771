// mimesh: Marching Intersections resampling from the command line. Every subcommand turns a
// Status into a message on stderr and an exit code: 0 success, 1 failure, 2 bad usage.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "commands.h"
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return mi::cli::exitCode();
}
