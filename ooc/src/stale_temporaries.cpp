#include "mi/ooc/stale_temporaries.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <filesystem>
#include <optional>
#include <string_view>
#include <system_error>

namespace mi::ooc {

namespace {

namespace fs = std::filesystem;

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

bool removeFile(const fs::path& p) {
  std::error_code ec;
  return fs::remove(p, ec);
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
  fs::path dir = fs::path(output_path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  uint64_t removed = 0;
  const std::string own_temporary = fs::path(output_path).filename().string() + std::string(kOutputMarker);
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    // This very output's temporary (a report has no parts to identify it by).
    if (name.size() > own_temporary.size() && name.rfind(own_temporary, 0) == 0 && stalePid(name)) {
      removed += removeFile(it->path());
      continue;
    }
    for (std::string_view part : {kVertexPartSuffix, kTrianglePartSuffix}) {
      if (!endsWith(name, part)) continue;
      const std::string stem = name.substr(0, name.size() - part.size());
      if (!stalePid(stem)) continue;
      // The part, and the assembled file when the run died while assembling it.
      removed += removeFile(it->path());
      removed += removeFile(dir / stem);
    }
  }
  return removed;
}

uint64_t removeStaleSpillDirectories(const std::string& tmp_dir) {
  std::error_code ec;
  uint64_t removed = 0;
  for (fs::directory_iterator it(tmp_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(kSpillPrefix, 0) != 0) continue;
    const std::string_view rest = std::string_view(name).substr(kSpillPrefix.size());
    const size_t dash = rest.find('-');
    if (dash == std::string_view::npos || !parseNumber(rest.substr(dash + 1))) continue;
    const auto pid = parsePid(rest.substr(0, dash));
    std::error_code type_ec;
    if (!pid || *pid == long(::getpid()) || !fs::is_directory(it->symlink_status(type_ec)) || !processIsGone(*pid))
      continue;
    std::error_code inner_ec;
    for (fs::directory_iterator f(it->path(), inner_ec); !inner_ec && f != end; f.increment(inner_ec))
      if (isSpillName(f->path().filename().string())) removed += removeFile(f->path());
    removed += removeFile(it->path());  // only once empty: a stranger's file keeps it
  }
  return removed;
}

}  // namespace mi::ooc
