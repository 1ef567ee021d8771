// Where and how an output file is written, for every file mimesh writes (meshes, reports,
// summaries). A regular file only ever appears complete: it is written to a temporary beside
// it and renamed onto it. Anything else the user names is written as it is: "-" is standard
// output; a symbolic link is written through to its target (the link stays); a FIFO or a
// device (/dev/null, /dev/stdout, a terminal) is opened and written in place, where a
// temporary and a rename would replace it with a regular file.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "mi/cancel.h"
#include "mi/ooc/file_io.h"
#include "mi/status.h"

namespace mi::ooc {

/// Whether `a` and `b` name the same file: the same device and inode when both exist (through
/// symbolic links and hard links, as cp decides), else the same absolute path once the
/// existing part is resolved; "-" (standard output) is only the same as "-".
bool isSameFile(const std::string& a, const std::string& b);

/// kInvalidArgument naming both paths when the output `output` is the same file as `other`,
/// an input (role "input") or another output of the run (role "mesh output"): the run would
/// replace one with the other. Called before any output is created.
Status refuseSameFile(const std::string& output, const std::string& other, const std::string& role);

/// One output file, written through a buffer. After close() the whole content is written: at
/// the temporary name for a regular file, in place otherwise; commit() then renames the
/// temporary onto the file. Destroyed before commit(), it removes its temporary (an output
/// written in place keeps what was written: a stream cannot be taken back). Errors name the
/// path given (kNoSpace when the disk is full). Not thread-safe.
class OutputFile {
 public:
  /// Resolves `path` and creates the temporary ("<target>.tmp-<pid>", stale_temporaries.h) or
  /// opens the file in place; a FIFO without a reader is waited for, checking `cancel` (may be
  /// null; must outlive the file). kIoError for a directory, a missing folder, a refused open.
  static Status open(const std::string& path, std::unique_ptr<OutputFile>& out, const CancelToken* cancel = nullptr);

  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();

  Status append(const void* data, size_t bytes);
  Status append(const std::string& text) { return append(text.data(), text.size()); }
  /// Formatters build records directly in the buffer, then call maybeFlush().
  std::string& buffer() { return buffer_; }
  Status maybeFlush();

  /// Writes what is buffered and closes the file: the content is complete. Call once.
  Status close();
  /// After close(): renames the temporary onto the target (nothing to do in place).
  Status commit();
  /// Removes a committed regular file again (its partner in a result failed to commit).
  void removeCommitted();

  /// Written in place (standard output, FIFO, device): no temporary, no rename.
  bool inPlace() const { return in_place_; }
  /// The file holding the content after close(): the temporary until commit(), then the target;
  /// empty in place.
  const std::string& contentPath() const { return committed_ ? target_ : tmp_path_; }
  const std::string& path() const { return path_; }
  uint64_t bytesWritten() const { return bytes_written_; }

 private:
  OutputFile(std::string path, std::string target, bool in_place, File file, std::string tmp_path);
  Status flush();

  std::string path_;    ///< as the user named it
  std::string target_;  ///< the file the path leads to, through symbolic links
  bool in_place_;
  File file_;             ///< named as the user named the output
  std::string tmp_path_;  ///< empty in place
  std::string buffer_;
  uint64_t bytes_written_ = 0;
  bool closed_ = false, committed_ = false;
};

/// Writes `text` to `path` through an OutputFile, committed at once.
Status writeOutputFile(const std::string& path, const std::string& text);

}  // namespace mi::ooc
