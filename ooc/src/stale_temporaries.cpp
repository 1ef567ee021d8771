#include "mi/ooc/stale_temporaries.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <optional>
#include <string_view>
#include <vector>

#include "mi/ooc/file_io.h"

namespace mi::ooc {

namespace {

constexpr std::string_view kOutputMarker = ".tmp-";
constexpr std::string_view kSpillPrefix = "mimesh-";

// A decimal number of the whole of `digits`, else nothing.
std::optional<long> parseNumber(std::string_view digits) {
  long n = 0;
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
  if (digits.empty() || error != std::errc() || end != digits.data() + digits.size() || n < 0) return std::nullopt;
  return n;
}

std::optional<long> parsePid(std::string_view digits) {
  const auto pid = parseNumber(digits);
  return pid && *pid > 0 ? pid : std::nullopt;
}

bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The PID of a dead process in "<name>.tmp-<pid>", else nothing (also for this process).
std::optional<long> stalePid(std::string_view stem) {
  const size_t marker = stem.rfind(kOutputMarker);
  if (marker == std::string_view::npos || marker == 0) return std::nullopt;
  const auto pid = parsePid(stem.substr(marker + kOutputMarker.size()));
  if (!pid || *pid == long(::getpid()) || !processIsGone(*pid)) return std::nullopt;
  return pid;
}

// Spill files are "s<slab>-<x|y|z>.spill"; "faces.stl" is the dereferenced input of runs
// before the dereference files became unnamed (O_TMPFILE).
bool isSpillName(std::string_view name) {
  if (name == "faces.stl") return true;
  if (name.size() < 10 || name[0] != 's' || !endsWith(name, ".spill")) return false;
  const std::string_view core = name.substr(1, name.size() - 1 - 6);
  const size_t dash = core.find('-');
  return dash != std::string_view::npos && dash + 2 == core.size() && parseNumber(core.substr(0, dash)).has_value() &&
         (core.back() == 'x' || core.back() == 'y' || core.back() == 'z');
}

}  // namespace

std::string outputTemporaryPath(const std::string& path, long pid) {
  return path + std::string(kOutputMarker) + std::to_string(pid);
}

std::string spillDirectoryPath(const std::string& tmp_dir, long pid, uint64_t n) {
  return tmp_dir + "/" + std::string(kSpillPrefix) + std::to_string(pid) + "-" + std::to_string(n);
}

bool processIsGone(long pid) { return ::kill(pid_t(pid), 0) != 0 && errno == ESRCH; }

uint64_t removeStaleOutputTemporaries(const std::string& output_path) {
  const size_t slash = output_path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : output_path.substr(0, slash);
  const std::string prefix = slash == std::string::npos ? "" : output_path.substr(0, slash + 1);
  std::vector<std::string> names;
  if (!listDirectory(dir, names).isOk()) return 0;
  uint64_t removed = 0;
  const std::string own_temporary =
      (slash == std::string::npos ? output_path : output_path.substr(slash + 1)) + std::string(kOutputMarker);
  for (const std::string& name : names) {
    // This very output's temporary (a report has no parts to identify it by).
    if (name.size() > own_temporary.size() && name.rfind(own_temporary, 0) == 0 && stalePid(name)) {
      removed += removePath(prefix + name);
      continue;
    }
    for (std::string_view part : {kVertexPartSuffix, kTrianglePartSuffix}) {
      if (!endsWith(name, part)) continue;
      const std::string stem = name.substr(0, name.size() - part.size());
      if (!stalePid(stem)) continue;
      // The part, and the assembled file when the run died while assembling it.
      removed += removePath(prefix + name);
      removed += removePath(prefix + stem);
    }
  }
  return removed;
}

uint64_t removeStaleSpillDirectories(const std::string& tmp_dir) {
  std::vector<std::string> names, files;
  if (!listDirectory(tmp_dir, names).isOk()) return 0;
  uint64_t removed = 0;
  for (const std::string& name : names) {
    if (name.rfind(kSpillPrefix, 0) != 0) continue;
    const std::string_view rest = std::string_view(name).substr(kSpillPrefix.size());
    const size_t dash = rest.find('-');
    if (dash == std::string_view::npos || !parseNumber(rest.substr(dash + 1))) continue;
    const auto pid = parsePid(rest.substr(0, dash));
    if (!pid || *pid == long(::getpid()) || !processIsGone(*pid)) continue;
    // Not a directory, or a symbolic link (not followed): not a spill directory.
    const std::string dir = tmp_dir + "/" + name;
    if (!listDirectory(dir, files).isOk()) continue;
    for (const std::string& file : files)
      if (isSpillName(file)) removed += removePath(dir + "/" + file);
    removed += removePath(dir);  // only once empty: a stranger's file keeps it
  }
  return removed;
}

}  // namespace mi::ooc
