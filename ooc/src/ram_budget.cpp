#include "mi/ooc/ram_budget.h"

#include <link.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mi/face_batch.h"

namespace mi::ooc {

namespace {

constexpr uint64_t kMiB = uint64_t(1) << 20;

// Per intercept while a slab is sealed and reconstructed: the records read back (16 B), the
// sorted values of all three families (8 B), the reconstructor's vertex ids (4 B) and its
// triangle corners (about two triangles per intercept, 24 B), and the compressed file (8 B).
constexpr uint64_t kSlabBytesPerIntercept = 60;

}  // namespace

Status parseByteSize(std::string_view text, uint64_t& bytes) {
  auto bad = [&] {
    std::string message(1, '\'');
    message.append(text);
    message.append("' is not a byte size (examples: 256M, 4G, 1.5G, 65536)");
    return invalidArgument(std::move(message));
  };
  size_t i = 0;
  while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.')) ++i;
  if (i == 0) return bad();
  const std::string number(text.substr(0, i));
  char* end = nullptr;
  const double value = std::strtod(number.c_str(), &end);
  if (end != number.c_str() + number.size() || !std::isfinite(value)) return bad();
  const std::string_view suffix = text.substr(i);
  double scale = 1;
  if (!suffix.empty()) {
    const char unit = char(std::toupper(static_cast<unsigned char>(suffix[0])));
    const std::string_view rest = suffix.substr(1);
    const bool plain = rest.empty() || rest == "B" || rest == "b" || rest == "iB" || rest == "ib";
    if (!plain) return bad();
    switch (unit) {
      case 'B':
        if (!rest.empty()) return bad();
        break;
      case 'K':
        scale = 1024.0;
        break;
      case 'M':
        scale = 1024.0 * 1024;
        break;
      case 'G':
        scale = 1024.0 * 1024 * 1024;
        break;
      case 'T':
        scale = 1024.0 * 1024 * 1024 * 1024;
        break;
      default:
        return bad();
    }
  }
  const double b = std::floor(value * scale);
  if (!(b >= 1) || b >= 9.2e18) return bad();
  bytes = uint64_t(b);
  return Status::ok();
}

std::string formatByteSize(uint64_t bytes) {
  static const char* kUnits[] = {"", "K", "M", "G", "T"};
  int u = 0;
  while (u < 4 && bytes >= (uint64_t(1024) << (10 * u))) ++u;
  const uint64_t unit = uint64_t(1) << (10 * u);
  char buf[64];
  if (bytes % unit == 0) std::snprintf(buf, sizeof buf, "%llu%s", (unsigned long long)(bytes / unit), kUnits[u]);
  else std::snprintf(buf, sizeof buf, "%.1f%s", double(bytes) / double(unit), kUnits[u]);
  return buf;
}

uint64_t defaultRamBudgetBytes() {
  uint64_t available = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  uint64_t kib = 0;
  std::string unit;
  while (meminfo >> key >> kib >> unit)
    if (key == "MemAvailable:") {
      available = kib * 1024;
      break;
    }
  if (available == 0) {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0) available = uint64_t(pages) * uint64_t(page);
  }
  return std::max<uint64_t>(available / 2, 64 * kMiB);
}

const char* memoryTagName(MemoryTag tag) {
  switch (tag) {
    case MemoryTag::kProcess:
      return "process";
    case MemoryTag::kInputPages:
      return "input pages";
    case MemoryTag::kDiscretize:
      return "discretizer buffers";
    case MemoryTag::kSpillBuffers:
      return "spill buffers";
    case MemoryTag::kSlab:
      return "slab tables";
    case MemoryTag::kOutput:
      return "output";
    case MemoryTag::kMessages:
      return "message buffers";
  }
  return "?";
}

Reservation::Reservation(Reservation&& other) noexcept
    : budget_(other.budget_), tag_(other.tag_), bytes_(other.bytes_) {
  other.budget_ = nullptr;
  other.bytes_ = 0;
}

Reservation& Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    release();
    budget_ = other.budget_;
    tag_ = other.tag_;
    bytes_ = other.bytes_;
    other.budget_ = nullptr;
    other.bytes_ = 0;
  }
  return *this;
}

void Reservation::release() {
  if (budget_) budget_->give(bytes_);
  budget_ = nullptr;
  bytes_ = 0;
}

uint64_t RamBudget::reservedBytes() const {
  std::lock_guard lock(mutex_);
  return reserved_;
}

uint64_t RamBudget::peakReservedBytes() const {
  std::lock_guard lock(mutex_);
  return peak_;
}

uint64_t RamBudget::availableBytes() const {
  std::lock_guard lock(mutex_);
  return limit_ - std::min(limit_, reserved_);
}

Status RamBudget::reserve(MemoryTag tag, uint64_t bytes, Reservation& out) {
  MI_ASSERT(out.budget_ == nullptr);
  std::lock_guard lock(mutex_);
  if (bytes > limit_ - std::min(limit_, reserved_))
    return {StatusCode::kBudgetExceeded, std::string(memoryTagName(tag)) + " need " + formatByteSize(bytes) +
                                             " but only " + formatByteSize(limit_ - std::min(limit_, reserved_)) +
                                             " of the " + formatByteSize(limit_) + " RAM budget are left"};
  reserved_ += bytes;
  peak_ = std::max(peak_, reserved_);
  out.budget_ = this;
  out.tag_ = tag;
  out.bytes_ = bytes;
  return Status::ok();
}

void RamBudget::give(uint64_t bytes) {
  std::lock_guard lock(mutex_);
  reserved_ -= std::min(reserved_, bytes);
}

namespace {

// The objects loaded with the executable, which dl_iterate_phdr lists first: the libraries an
// MPI rank opens later (its transports' plugins) are not among them.
const size_t kStartupObjects = [] {
  size_t n = 0;
  dl_iterate_phdr([](dl_phdr_info*, size_t, void* count) { return ++*static_cast<size_t*>(count), 0; }, &n);
  return n;
}();

struct Range {
  uint64_t lo, hi;
};

// The address ranges of the objects loaded with the executable (its own and its libraries').
std::vector<Range> startupObjectRanges() {
  struct Walk {
    std::vector<Range> ranges;
    size_t seen = 0;
  } walk;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) {
        Walk& w = *static_cast<Walk*>(data);
        if (w.seen++ >= kStartupObjects) return 1;
        for (int i = 0; i < info->dlpi_phnum; ++i) {
          const auto& ph = info->dlpi_phdr[i];
          if (ph.p_type == PT_LOAD)
            w.ranges.push_back(
                {uint64_t(info->dlpi_addr + ph.p_vaddr), uint64_t(info->dlpi_addr + ph.p_vaddr + ph.p_memsz)});
        }
        return 0;
      },
      &walk);
  return walk.ranges;
}

}  // namespace

uint64_t estimateProcessBytes(int threads) {
  // Per mapping of /proc/self/smaps, its resident pages; but the code and read-only data of the
  // executable and of the libraries loaded with it at their whole size. How many of those file
  // pages are resident depends on the page cache, not on the run (the kernel maps the cached
  // pages around each fault): they measured 5.8 to 6.2 MiB at plan time from run to run and copy
  // to copy of one binary, and MaxRam.LodPyramidStaysUnderTheBudget, whose 40M was that close to
  // a refusal, was refused in some runs. Their whole size bounds them whatever is cached, so the
  // plan is the same for the same binary, input and options. The libraries opened later (an MPI
  // rank's plugins, large and little used) count as resident. The main thread's stack is charged
  // kStackBytes: its resident pages vary with where the kernel puts its top.
  constexpr uint64_t kStackBytes = 256 * 1024;
  const std::vector<Range> objects = startupObjectRanges();
  const uint64_t page = uint64_t(sysconf(_SC_PAGESIZE));
  uint64_t bytes = 0;
  bool measured = false, in_object = false, stack = false;
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  while (std::getline(smaps, line)) {
    const size_t colon = line.find(':');
    if (colon == std::string::npos || colon > line.find(' ')) {
      // A mapping's header: "start-end perms offset dev inode [path]".
      std::istringstream header(line);
      std::string range, perms, offset, dev, inode, path;
      header >> range >> perms >> offset >> dev >> inode;
      std::getline(header >> std::ws, path);
      const uint64_t lo = std::strtoull(range.c_str(), nullptr, 16);  // up to the '-'
      // An object's code and read-only data, not the gaps between its segments (no access,
      // never resident) nor its writable data: the pages written there are the process's own,
      // and its anonymous tail may have merged with the next anonymous mapping.
      in_object =
          perms.size() > 1 && perms[0] == 'r' && perms[1] != 'w' &&
          std::any_of(objects.begin(), objects.end(), [&](Range r) { return lo >= r.lo / page * page && lo < r.hi; });
      stack = path == "[stack]";
      continue;
    }
    const std::string key = line.substr(0, colon);
    if (stack || key != (in_object ? "Size" : "Rss")) continue;
    bytes += std::strtoull(line.c_str() + colon + 1, nullptr, 10) * 1024;
    measured = true;
  }
  if (measured) {
    bytes += kStackBytes;
  } else {
    // Resident pages, with room for the libraries' lazily touched pages.
    std::ifstream statm("/proc/self/statm");
    uint64_t size_pages = 0, resident_pages = 0;
    if (statm >> size_pages >> resident_pages) bytes = resident_pages * page;
    bytes += 2 * kMiB;
  }
  // Allocator arenas and stacks grow with the workers (under 1/2 MiB each measured here).
  return std::max<uint64_t>(bytes, 4 * kMiB) + uint64_t(std::max(threads, 1)) * kMiB / 2;
}

uint64_t estimateDiscretizeBytes(const GridSpec& grid, int threads, uint32_t attribute_bytes) {
  // Per thread: a batch of kFaceBatch triangles (72 B each as doubles, plus three corners'
  // attributes), about 2^17 buffered records (16 B and their attributes, the flush limit of
  // mesh_slab_source.cpp plus one batch's hits) and a Z-line sum. Once the discretizer is
  // done, the reconstructor's per-thread occupancy planes (5 bits per Z line, reconstruct.cpp)
  // take part of that room.
  const uint64_t z_lines = uint64_t(grid.nodes[0]) * uint64_t(grid.nodes[1]);
  const uint64_t batch = kFaceBatch * (72 + 3 * uint64_t(attribute_bytes));
  const uint64_t records = (uint64_t(1) << 17) * (16 + uint64_t(attribute_bytes)) * 5 / 4;
  return uint64_t(std::max(threads, 1)) * (batch + records + z_lines * 4);
}

uint64_t estimateSlabBytes(const GridSpec& grid, int32_t layers, uint64_t intercepts, uint32_t attribute_bytes,
                           uint32_t bytes_per_line) {
  const uint64_t nx = uint64_t(grid.nodes[0]), ny = uint64_t(grid.nodes[1]);
  const uint64_t planes = uint64_t(layers) + 1;
  const uint64_t lines = planes * (nx + ny) + nx * ny;
  // Attributes: once with the records read back, once in the tables being built.
  // A slab holds every Z line of the grid: at high resolutions the lines are most of a thin
  // slab's bytes, and their charge decides how thin the planned slabs are.
  return intercepts * (kSlabBytesPerIntercept + 2 * uint64_t(attribute_bytes)) + lines * bytes_per_line;
}

uint64_t estimateKeptSurfaceBytes(uint64_t plane_intercepts) {
  // Three vertex ids and three double positions per triangle (SlabReconstructor::DeferredTriangle).
  constexpr uint64_t kTriangleBytes = 3 * 4 + 3 * 24, kTrianglesPerIntercept = 2;
  return plane_intercepts * kTrianglesPerIntercept * kTriangleBytes;
}

uint64_t estimateOutputBytes(const GridSpec& grid) {
  // Shared-plane vertex ids stay below one id per plane line pair; the writer buffers 2 x 1 MiB.
  const uint64_t nx = uint64_t(grid.nodes[0]), ny = uint64_t(grid.nodes[1]);
  return (nx + ny) * 4 * 4 + 2 * kMiB;
}

}  // namespace mi::ooc
