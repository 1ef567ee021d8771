#include "cli_options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace mi::cli {

namespace {

// The number `text` spells in full (strtod's syntax), else nothing.
std::optional<double> fullNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE) return std::nullopt;
  return v;
}

// A validator that accepts a number spelled in full for which `accepts` holds, and otherwise
// says what the flag needs and the value it was given.
CLI::Validator numberCheck(bool (*accepts)(double), const std::string& requirement, const std::string& name) {
  return CLI::Validator(
      [accepts, requirement](std::string& text) -> std::string {
        const std::optional<double> v = fullNumber(text);
        if (v && accepts(*v)) return {};
        return requirement + ", not '" + text + "'";
      },
      name);
}

}  // namespace

CLI::Validator positiveFiniteNumber() {
  return numberCheck([](double v) { return std::isfinite(v) && v > 0; }, "must be a positive finite number",
                     "POSITIVE");
}

CLI::Validator finiteNumber() {
  return numberCheck([](double v) { return bool(std::isfinite(v)); }, "must be a finite number", "FINITE");
}

CLI::Validator unitFraction() {
  return numberCheck([](double v) { return v >= 0 && v < 1; }, "each component must lie in [0, 1)", "[0,1)");
}

void addGridFlags(CLI::App& cmd, GridFlags& flags) {
  // Checked here, so that 0, a negative, nan or inf is a usage error (exit 2) in every command
  // that sizes a grid, instead of silently meaning "no flag" (gridOptionsFromFlags tests > 0).
  auto* cells = cmd.add_option("--cells", flags.cells, "About N virtual cells over the bounding box")
                    ->check(positiveFiniteNumber());
  auto* size =
      cmd.add_option("--cell-size", flags.cell_size, "Cell edge length in input units")->check(positiveFiniteNumber());
  auto* res = cmd.add_option("--resolution", flags.resolution, "Cells along the longest bounding-box axis")
                  ->check(positiveFiniteNumber());
  cells->excludes(size)->excludes(res);
  size->excludes(res);
}

Status gridOptionsFromFlags(const GridFlags& flags, const std::optional<GridOptions>& fallback, GridOptions& out) {
  const int given = (flags.cells > 0) + (flags.cell_size > 0) + (flags.resolution > 0);
  if (given > 1) return invalidArgument("give only one of --cells, --cell-size, --resolution");
  if (given == 0) {
    out = fallback.value_or(GridOptions());
    return Status::ok();
  }
  out = GridOptions();
  if (flags.cell_size > 0) {
    out.sizing = GridOptions::Sizing::kCellSize;
    out.value = flags.cell_size;
  } else if (flags.resolution > 0) {
    out.sizing = GridOptions::Sizing::kResolution;
    out.value = flags.resolution;
  } else {
    out.sizing = GridOptions::Sizing::kCells;
    out.value = flags.cells;
  }
  return Status::ok();
}

void addFormatFlag(CLI::App& cmd, std::string& format) {
  cmd.add_option("--format", format, "Output format: ply (binary), ply-ascii, obj, stl (default: from extension)");
}

void addAttributesFlag(CLI::App& cmd, std::string& spec) {
  cmd.add_option("--attributes", spec,
                 "Vertex attributes carried to the output vertices, interpolated on the input triangles: all "
                 "(default), none, or NAME,... (PLY vertex properties such as red,green,blue,alpha, nx,ny,nz, "
                 "quality, intensity, confidence; OBJ vertex colours). PLY output keeps their names and types, "
                 "OBJ keeps colours, STL none. Texture coordinates are not carried");
}

Status outputFormatFromFlag(const std::string& format, const std::string& output, ooc::OutputFormat& out) {
  if (format.empty() && output == "-") {
    out = ooc::OutputFormat::kPlyBinary;  // standard output has no extension to go by
    return Status::ok();
  }
  if (format.empty()) return ooc::outputFormatFromPath(output, out);
  if (format == "ply") out = ooc::OutputFormat::kPlyBinary;
  else if (format == "ply-ascii") out = ooc::OutputFormat::kPlyAscii;
  else if (format == "obj") out = ooc::OutputFormat::kObj;
  else if (format == "stl") out = ooc::OutputFormat::kStl;
  else return invalidArgument("unknown --format '" + format + "' (ply, ply-ascii, obj, stl)");
  return Status::ok();
}

}  // namespace mi::cli
