// The meshes of `mimesh batch`: read from a list file or found in a directory tree, each with
// its output and report mirrored under the output folder, in one deterministic order, split
// into shards for the jobs of a scheduler's array.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mi/status.h"

namespace mi::cli {

/// One mesh of a batch: a work item that needs nothing else to be run (batch_item.h).
struct BatchItem {
  std::string input;         ///< as listed, or as found under the directory
  std::string relative;      ///< its path under the batch's root, mesh extensions dropped
  std::string output;        ///< out_dir/relative + the output format's extension
  std::string report;        ///< output + ".json" (never a summary's name: that has no mesh extension)
  uint64_t input_bytes = 0;  ///< the file's size when listed (0 when it cannot be read)
};

/// The meshes of `source`, largest first (ties by relative path):
///  - a directory: every regular file under it (symlinks to files followed, to directories
///    not) named *.ply, *.obj, *.stl or *.off, optionally .gz or .zst, case-insensitively (the
///    name picks the files, the content their format), except those under `out_dir`; the
///    root is the directory;
///  - a list file: one path per line, relative to the current directory; blank lines and
///    lines starting with '#' skipped, a trailing CR dropped; the root is the deepest
///    directory holding every entry. An entry that does not exist is kept (its run fails and
///    the batch records it).
/// Each item writes out_dir/relative with `extension` (".ply", ".obj", ".stl") and its report
/// beside it, named after the output with ".json" appended. kInvalidArgument when source is neither, names a mesh
/// instead of a list, has no mesh, or when two items would write one output or an output would replace an input (the
/// message names both); kIoError when a directory cannot be read.
Status listBatch(const std::string& source, const std::string& out_dir, const std::string& extension,
                 std::vector<BatchItem>& out);

/// Shard `index` of `count` (0 <= index < count) of a listBatch() order: the items at
/// positions index, index + count, index + 2 count, ... Shards are disjoint, together the
/// whole list, each largest first and about as heavy as the others.
std::vector<BatchItem> shardOf(const std::vector<BatchItem>& items, int index, int count);

/// Parses "I/N" (--shard): kInvalidArgument unless 0 <= I < N.
Status parseShard(const std::string& text, int& index, int& count);

}  // namespace mi::cli
