#include "cli_options.h"

namespace mi::cli {

void addGridFlags(CLI::App& cmd, GridFlags& flags) {
  auto* cells = cmd.add_option("--cells", flags.cells, "About N virtual cells over the bounding box");
  auto* size = cmd.add_option("--cell-size", flags.cell_size, "Cell edge length in input units");
  auto* res = cmd.add_option("--resolution", flags.resolution, "Cells along the longest bounding-box axis");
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
  if (format.empty()) return ooc::outputFormatFromPath(output, out);
  if (format == "ply") out = ooc::OutputFormat::kPlyBinary;
  else if (format == "ply-ascii") out = ooc::OutputFormat::kPlyAscii;
  else if (format == "obj") out = ooc::OutputFormat::kObj;
  else if (format == "stl") out = ooc::OutputFormat::kStl;
  else return invalidArgument("unknown --format '" + format + "' (ply, ply-ascii, obj, stl)");
  return Status::ok();
}

}  // namespace mi::cli
