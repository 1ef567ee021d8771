// A run's files as one result: its outputs are never its inputs (nor each other), and the mesh
// files and the JSON report appear together or not at all.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mi/grid.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/output_file.h"
#include "mi/status.h"

namespace mi::cli {

/// Before anything is written: kInvalidArgument naming both paths when one of `outputs` is
/// one of `inputs` (same device and inode, output_file.h) or two outputs are one file. Empty
/// paths (an output not asked for) are skipped.
Status checkRunFiles(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs);

/// Renames the prepared mesh files (MeshFileWriter::prepare) and the closed report (may be
/// null) onto their paths, the report first. When a rename fails, the files renamed before it
/// are removed again, so that no mesh stays without its report.
Status commitResult(const std::vector<ooc::MeshFileWriter*>& meshes, ooc::OutputFile* report);

/// kUnsupported (exit 1) naming `input` and `grid` when a run gave no triangle (`level` >= 0: that level
/// of a pyramid): an empty mesh is no result, unless the input has no faces, which the scan
/// refuses before.
Status refuseEmptyOutput(const std::string& input, const GridSpec& grid, uint64_t triangles, int level = -1);

/// The size of a prepared output, for the report; none when it is written in place.
std::optional<uint64_t> outputBytes(const ooc::MeshFileWriter& writer);

}  // namespace mi::cli
