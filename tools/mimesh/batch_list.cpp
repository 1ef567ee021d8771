#include "batch_list.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace mi::cli {

namespace {

namespace fs = std::filesystem;

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The length of `name` without its mesh extensions (".ply", ".obj", ".stl", ".off", each
// optionally followed by ".gz" or ".zst"), or 0 when it has none.
size_t meshStemLength(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  for (const char* compression : {".gz", ".zst"})
    if (endsWith(lower, compression)) lower.resize(lower.size() - std::char_traits<char>::length(compression));
  for (const char* format : {".ply", ".obj", ".stl", ".off"})
    if (endsWith(lower, format) && lower.size() > 4) return lower.size() - 4;
  return 0;
}

// Where a file lies for comparisons: its absolute path through existing symlinks.
std::string identity(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::absolute(path).lexically_normal().string() : p.string();
}

struct Found {
  std::string input;
  fs::path relative;  // under the root, extensions kept
  std::string where;  // "line N" of a list, empty for a directory
};

Status listDirectory(const std::string& dir, const std::string& out_dir, std::vector<Found>& out) {
  std::error_code ec;
  const fs::path out_path = fs::absolute(out_dir).lexically_normal();
  fs::recursive_directory_iterator it(dir, ec), end;
  if (ec) return ioError(dir + ": cannot read the directory: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) return ioError(dir + ": cannot read the directory: " + ec.message());
    std::error_code kind;
    if (it->is_directory(kind)) {
      // The batch's own outputs are not inputs of its next run.
      if (fs::equivalent(it->path(), out_path, kind)) it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file(kind) || meshStemLength(it->path().filename().string()) == 0) continue;
    out.push_back({it->path().string(), it->path().lexically_relative(dir), ""});
  }
  if (ec) return ioError(dir + ": cannot read the directory: " + ec.message());
  return Status::ok();
}

Status listFile(const std::string& list, std::vector<Found>& out) {
  if (meshStemLength(fs::path(list).filename().string()) > 0)
    return invalidArgument(list + " is a mesh: batch takes a list file (one mesh path per line) or a directory");
  std::ifstream in(list, std::ios::binary);
  if (!in) return ioError(list + ": cannot open the list");
  std::vector<std::pair<fs::path, std::string>> entries;  // absolute, as listed
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    entries.push_back({fs::absolute(line).lexically_normal(), line});
    out.push_back({line, {}, "line " + std::to_string(number)});
  }
  if (in.bad()) return ioError(list + ": cannot read the list");
  if (entries.empty()) return Status::ok();
  // The deepest directory that holds every entry.
  fs::path root = entries[0].first.parent_path();
  for (const auto& [path, listed] : entries) {
    fs::path common;
    for (auto a = root.begin(), b = path.begin(); a != root.end() && b != path.end() && *a == *b; ++a, ++b)
      common /= *a;
    root = common;
  }
  for (size_t i = 0; i < entries.size(); ++i) out[i].relative = entries[i].first.lexically_relative(root);
  return Status::ok();
}

}  // namespace

Status listBatch(const std::string& source, const std::string& out_dir, const std::string& extension,
                 std::vector<BatchItem>& out) {
  out.clear();
  std::error_code ec;
  std::vector<Found> found;
  if (fs::is_directory(source, ec)) {
    MI_RETURN_IF_ERROR(listDirectory(source, out_dir, found));
  } else if (fs::is_regular_file(source, ec)) {
    MI_RETURN_IF_ERROR(listFile(source, found));
  } else {
    return invalidArgument(source + ": no such list file or directory");
  }
  if (found.empty()) return invalidArgument(source + ": no mesh to resample (*.ply, *.obj, *.stl, *.off, .gz, .zst)");

  std::map<std::string, size_t> by_output;  // identity of an output -> index in found
  std::set<std::string> inputs;
  for (const Found& f : found) inputs.insert(identity(f.input));
  auto named = [&](const Found& f) {
    return f.where.empty() ? f.input : source + ": " + f.where + " (" + f.input + ")";
  };
  for (size_t i = 0; i < found.size(); ++i) {
    const Found& f = found[i];
    const std::string name = f.relative.filename().string();
    const size_t stem = meshStemLength(name);
    const fs::path relative = f.relative.parent_path() / (stem > 0 ? name.substr(0, stem) : name);
    BatchItem item;
    item.input = f.input;
    item.relative = relative.string();
    item.output = (fs::path(out_dir) / relative).string() + extension;
    item.report = item.output + ".json";
    item.input_bytes = fs::is_regular_file(f.input, ec) ? uint64_t(fs::file_size(f.input, ec)) : 0;
    if (ec) item.input_bytes = 0;
    for (const std::string& written : {item.output, item.report}) {
      const std::string id = identity(written);
      if (inputs.count(id))
        return invalidArgument(named(f) + " would write " + written + ", which is an input of the batch");
      const auto [at, inserted] = by_output.emplace(id, i);
      if (!inserted)
        return invalidArgument(named(found[at->second]) + " and " + named(f) + " would both write " + written);
    }
    out.push_back(std::move(item));
  }
  std::sort(out.begin(), out.end(), [](const BatchItem& a, const BatchItem& b) {
    return a.input_bytes != b.input_bytes ? a.input_bytes > b.input_bytes : a.relative < b.relative;
  });
  return Status::ok();
}

std::vector<BatchItem> shardOf(const std::vector<BatchItem>& items, int index, int count) {
  std::vector<BatchItem> out;
  for (size_t i = size_t(index); i < items.size(); i += size_t(count)) out.push_back(items[i]);
  return out;
}

Status parseShard(const std::string& text, int& index, int& count) {
  const size_t slash = text.find('/');
  const char* end = text.data() + text.size();
  const bool parsed = slash != std::string::npos &&
                      std::from_chars(text.data(), text.data() + slash, index).ptr == text.data() + slash &&
                      std::from_chars(text.data() + slash + 1, end, count).ptr == end && slash > 0 &&
                      slash + 1 < text.size();
  if (!parsed || count < 1 || index < 0 || index >= count)
    return invalidArgument("--shard must be I/N with 0 <= I < N (the job's index in an array of N), not '" + text +
                           "'");
  return Status::ok();
}

}  // namespace mi::cli
