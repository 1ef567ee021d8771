// Temporary files of runs that did not end. A run that is killed (SIGKILL, a second Ctrl-C)
// cannot remove its temporaries, so every run removes those of dead processes in the
// directories it writes to. Each temporary name carries the PID of the process that made it;
// the process is gone when kill(pid, 0) fails with ESRCH. Only names mimesh makes are ever
// touched: "<output>.tmp-<pid>" with its ".vertices" and ".triangles" parts beside an output
// (mesh_writer.h), and "mimesh-<pid>-<n>" spill directories with their spill files under the
// temporary directory (spill_slab_store.h). Removal is best effort: errors are ignored.
#pragma once

#include <cstdint>
#include <string>

namespace mi::ooc {

inline constexpr const char* kVertexPartSuffix = ".vertices";
inline constexpr const char* kTrianglePartSuffix = ".triangles";

/// "<path>.tmp-<pid>": the file a writer assembles before renaming it onto `path`; its part
/// files add kVertexPartSuffix and kTrianglePartSuffix.
std::string outputTemporaryPath(const std::string& path, long pid);

/// "<tmp_dir>/mimesh-<pid>-<n>": the n-th spill directory of process `pid`.
std::string spillDirectoryPath(const std::string& tmp_dir, long pid, uint64_t n);

/// Whether no process `pid` exists. A process of another user exists (EPERM): never gone.
bool processIsGone(long pid);

/// Removes the output temporaries of gone processes in the directory of `output_path`: those
/// of any output name identified by a part file, and "<output_path>.tmp-<pid>" itself (a
/// report, which has no parts). Returns the number of files removed.
uint64_t removeStaleOutputTemporaries(const std::string& output_path);

/// Removes the spill directories of gone processes under `tmp_dir`, with their spill files.
/// Returns the number of files and directories removed.
uint64_t removeStaleSpillDirectories(const std::string& tmp_dir);

}  // namespace mi::ooc
