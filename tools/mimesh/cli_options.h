// Flags and helpers every mimesh subcommand that writes a mesh shares: grid sizing, output
// format, timing.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <optional>
#include <string>

#include "mi/elapsed.h"
#include "mi/grid.h"
#include "mi/ooc/mesh_writer.h"

namespace mi::cli {

/// The three mutually exclusive ways to size the grid.
struct GridFlags {
  double cells = 0, cell_size = 0, resolution = 0;
};

/// Validators of numeric flags, with a message naming the value refused: a positive finite
/// number (grid sizes); a finite number (--grid-anchor); a number in [0, 1) (--grid-shift).
CLI::Validator positiveFiniteNumber();
CLI::Validator finiteNumber();
CLI::Validator unitFraction();

/// Adds --cells, --cell-size and --resolution (mutually exclusive, each a positive finite
/// number) to `cmd`.
void addGridFlags(CLI::App& cmd, GridFlags& flags);

/// The grid sizing the flags ask for; without a flag, `fallback`, else about 100000 cells
/// (boolean and csg; resample sizes its default grid from the input, grid_sizing.h).
/// kInvalidArgument when more than one sizing flag is given.
Status gridOptionsFromFlags(const GridFlags& flags, const std::optional<GridOptions>& fallback, GridOptions& out);

/// Adds --format.
void addFormatFlag(CLI::App& cmd, std::string& format);

/// Adds --attributes all|none|NAME,... (vertex_attributes.h; default all).
void addAttributesFlag(CLI::App& cmd, std::string& spec);

/// The output format named by --format, or from the output path's extension when empty
/// (binary PLY for "-", standard output).
Status outputFormatFromFlag(const std::string& format, const std::string& output, ooc::OutputFormat& out);

}  // namespace mi::cli
