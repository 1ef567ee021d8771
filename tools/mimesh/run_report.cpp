#include "run_report.h"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mi/intercept.h"
#include "mi/version.h"

namespace mi::cli {

uint64_t peakRssBytes() {
  // VmHWM, which resetPeakRss() restarts; getrusage's figure also keeps the peak that threads
  // ended since then had seen.
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return uint64_t(std::strtoull(line.c_str() + 6, nullptr, 10)) * 1024;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return uint64_t(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

void resetPeakRss() {
  std::ofstream("/proc/self/clear_refs") << "5";  // Linux >= 4.0: VmHWM = the current RSS
}

nlohmann::json resampleJson(const std::string& input, const std::string& output, double read_seconds,
                            double write_seconds, const ResampleStats& stats, std::optional<uint64_t> output_bytes) {
  const GridSpec& g = stats.grid;
  const ReconstructStats& r = stats.reconstruct;
  nlohmann::json report = {
      {"input", input},
      {"output", output},
      {"input_triangles", stats.input_triangles},
      {"inside", insideRuleName(stats.inside)},
      {"grid",
       {{"cells", {g.cells(0), g.cells(1), g.cells(2)}},
        {"cell_count", g.cellCount()},
        {"cell_size", g.cell_size},
        {"origin", {g.origin.x, g.origin.y, g.origin.z}},
        {"slabs", stats.slabs},
        {"aimed_output_triangles", stats.aimed_output_triangles}}},
      {"intercepts", {{"found", stats.intercepts_found}, {"kept", stats.intercepts_kept}}},
      {"cells", {{"active", r.active_cells}, {"noncanonical", r.noncanonical_cells}}},
      {"holes", {{"loops", r.holes.loops}, {"triangles", r.holes.triangles}, {"open_edges", r.holes.open_edges}}},
      {"output_vertices", r.vertices},
      {"output_triangles", r.triangles},
      {"seconds",
       {{"read", read_seconds},
        {"scan", stats.seconds.scan},
        {"discretize", stats.seconds.discretize},
        {"seal", stats.seconds.seal},
        {"reconstruct", stats.seconds.reconstruct},
        {"write", write_seconds}}},
      {"peak_rss_bytes", peakRssBytes()},
  };
  std::error_code ec;
  if (std::filesystem::is_regular_file(input, ec))
    report["input_bytes"] = uint64_t(std::filesystem::file_size(input, ec));
  if (output_bytes) report["output_bytes"] = *output_bytes;
  report["warnings"] = nlohmann::json::array();
  if (r.triangles > stats.input_triangles && stats.input_triangles > 0)
    report["warnings"].push_back("the output has more triangles than the input (" + std::to_string(r.triangles) +
                                 " > " + std::to_string(stats.input_triangles) +
                                 "): a coarser grid (--cells, --resolution, --cell-size) shrinks it");
  return report;
}

void addBudgetFigures(const ooc::BudgetStats& stats, nlohmann::json& report) {
  const ooc::SpillStoreStats& spill = stats.spill;
  // Records in RAM carry the run's attribute bytes besides the 16-byte record.
  const double record_bytes = double(spill.records_spilled) * double(sizeof(LineRecord) + stats.attributes.stride());
  const bool spilled = spill.encoded_bytes > 0 && spill.records_spilled > 0;
  report["budget"] = {{"max_ram_bytes", stats.budget_bytes},
                      {"reserved_peak_bytes", stats.reserved_peak_bytes},
                      {"spill_buffer_bytes", stats.spill_buffer_bytes},
                      {"estimated_intercepts", stats.estimated_records},
                      {"mapped_input", stats.mapped}};
  report["spill"] = {
      {"intercepts_spilled", spill.records_spilled},
      {"intercepts_in_ram", spill.records_in_ram},
      {"files", stats.spill_files},
      {"frames", spill.frames},
      {"bytes", spill.encoded_bytes},
      {"peak_disk_bytes", stats.spill_peak_disk_bytes},
      {"compression_ratio", spilled ? record_bytes / double(spill.encoded_bytes) : 0.0},
      {"bytes_per_intercept", spilled ? double(spill.encoded_bytes) / double(spill.records_spilled) : 0.0}};
  const ooc::DereferenceStats& d = stats.dereference;
  report["dereference"] = {{"vertex_array_bytes", stats.dereferenced_vertex_bytes},
                           {"window_vertices", d.window_vertices},
                           {"outlier_faces", d.outlier_faces},
                           {"vertex_blocks", d.vertex_blocks},
                           {"face_blocks", d.face_blocks},
                           {"bytes", d.bytes_written},
                           {"seconds", d.seconds}};
  report["disk_bytes_written"] = spill.encoded_bytes + d.bytes_written;
  for (const std::string& w : stats.reader_warnings) report["warnings"].push_back(w);
  nlohmann::json attributes = nlohmann::json::array();
  for (const AttributeProperty& p : stats.attributes.properties())
    attributes.push_back({{"name", p.name}, {"type", attributeTypeName(p.type)}});
  report["attributes"] = {{"properties", attributes}, {"bytes_per_vertex", stats.attributes.stride()}};
}

nlohmann::json topologyJson(const TopologyReport& t) {
  return {{"vertices", t.vertices},
          {"triangles", t.triangles},
          {"degenerate_triangles", t.degenerate_triangles},
          {"edges", t.edges},
          {"boundary_edges", t.boundary_edges},
          {"boundary_loops", t.boundary_loops},
          {"nonmanifold_edges", t.nonmanifold_edges},
          {"nonmanifold_vertices", t.nonmanifold_vertices},
          {"misoriented_edges", t.misoriented_edges},
          {"components", t.components},
          {"euler", t.euler},
          {"genus", t.genus},
          {"closed", t.closed},
          {"manifold", t.manifold},
          {"oriented", t.oriented}};
}

namespace {

constexpr double kMiB = 1024.0 * 1024.0;

// "12,345,678": counts a person compares at a glance (no locale: the C locale has no grouping).
std::string count(uint64_t n) {
  std::string digits = std::to_string(n), out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

std::string bytes(uint64_t n) {
  if (n >= (uint64_t(1) << 30)) return fmt::format("{:.2f} GiB", double(n) / (kMiB * 1024));
  if (n >= (uint64_t(1) << 20)) return fmt::format("{:.1f} MiB", double(n) / kMiB);
  if (n >= 1024) return fmt::format("{:.1f} KiB", double(n) / 1024);
  return fmt::format("{} bytes", n);
}

uint64_t u64(const nlohmann::json& j, const char* key) { return j.contains(key) ? j[key].get<uint64_t>() : 0; }

}  // namespace

std::string resampleSummary(const nlohmann::json& j) {
  std::string s = fmt::format("mimesh {} -> {}\n", j["input"].get<std::string>(), j["output"].get<std::string>());
  const uint64_t in_tris = u64(j, "input_triangles"), mi_tris = u64(j, "output_triangles");
  const bool simplified = j.contains("simplify");
  const uint64_t out_tris = simplified ? u64(j["simplify"], "output_triangles") : mi_tris;
  s += fmt::format("  triangles   {} -> {}", count(in_tris), count(out_tris));
  if (in_tris > 0) s += fmt::format(" ({:.1f}% of the input)", 100.0 * double(out_tris) / double(in_tris));
  if (simplified) s += fmt::format(", simplified from MI's {}", count(mi_tris));
  if (j.contains("input_bytes") && j.contains("output_bytes"))
    s += fmt::format("; file {} -> {}", bytes(u64(j, "input_bytes")), bytes(u64(j, "output_bytes")));
  s += "\n";

  const auto& g = j["grid"];
  s += fmt::format("  grid        {} x {} x {} cells ({}), cell size {:.6g}, {} slab(s)", g["cells"][0].get<int>(),
                   g["cells"][1].get<int>(), g["cells"][2].get<int>(), count(g["cell_count"].get<uint64_t>()),
                   g["cell_size"].get<double>(), g["slabs"].get<int>());
  if (u64(g, "aimed_output_triangles") > 0)
    s += fmt::format("; sized from the input for about {} triangles", count(u64(g, "aimed_output_triangles")));
  s += "\n";
  s += fmt::format("  intercepts  {} found, {} kept after removing discordant pairs (inside rule {})\n",
                   count(u64(j["intercepts"], "found")), count(u64(j["intercepts"], "kept")),
                   j["inside"].get<std::string>());
  s += fmt::format(
      "  repair      {} non-canonical cells, {} holes closed with {} triangles, {} boundary edges left open\n",
      count(u64(j["cells"], "noncanonical")), count(u64(j["holes"], "loops")), count(u64(j["holes"], "triangles")),
      count(u64(j["holes"], "open_edges")));

  std::string memory = fmt::format("peak {}", bytes(u64(j, "peak_rss_bytes")));
  if (j.contains("budget")) {
    memory += fmt::format(" of a {} budget", bytes(u64(j["budget"], "max_ram_bytes")));
    const auto& sp = j["spill"];
    if (u64(sp, "files") > 0)
      memory +=
          fmt::format("; spilled {} intercepts to {} file(s), {} on disk at most", count(u64(sp, "intercepts_spilled")),
                      count(u64(sp, "files")), bytes(u64(sp, "peak_disk_bytes")));
    else memory += "; every intercept stayed in RAM, nothing spilled";
    const auto& d = j["dereference"];
    if (u64(d, "vertex_array_bytes") > 0)
      memory += fmt::format(
          "; vertex array of {} read through a window of {} vertices, {} outlier faces joined "
          "out of core",
          bytes(u64(d, "vertex_array_bytes")), count(u64(d, "window_vertices")), count(u64(d, "outlier_faces")));
    memory += fmt::format("; {} written to disk", bytes(u64(j, "disk_bytes_written")));
  }
  s += "  memory      " + memory + "\n";

  const auto& t = j["seconds"];
  double total = 0;
  std::string stages;
  for (const char* stage : {"read", "scan", "discretize", "seal", "reconstruct", "write"}) {
    const double v = t.contains(stage) ? t[stage].get<double>() : 0.0;
    total += v;
    stages += fmt::format("{}{} {:.2f}", stages.empty() ? "" : ", ", stage, v);
  }
  s += fmt::format("  time        {:.2f} s: {}\n", total, stages);

  if (j.contains("topology")) {
    for (const char* which : {"input", "output"}) {
      const auto& tp = j["topology"][which];
      const long long genus = tp["genus"].get<long long>();
      s += fmt::format("  {:<11} {} component(s), genus {}, {}\n", which, count(tp["components"].get<uint64_t>()),
                       genus >= 0 ? std::to_string(genus) : "undefined",
                       tp["closed"].get<bool>() && tp["manifold"].get<bool>() && tp["oriented"].get<bool>()
                           ? "closed, manifold, oriented"
                           : "defective");
    }
  }
  if (j.contains("warnings"))
    for (const auto& w : j["warnings"]) s += "  warning     " + w.get<std::string>() + "\n";
  return s;
}

Status writeTextFile(const std::string& path, const std::string& text) { return ooc::writeOutputFile(path, text); }

namespace {

// Every report names the version that wrote it (mi/version.h, from project(VERSION)).
std::string jsonText(const nlohmann::json& report) {
  nlohmann::json stamped = report;
  stamped["mimesh_version"] = MIMESH_VERSION;
  return stamped.dump(2) + "\n";
}

}  // namespace

Status writeJsonFile(const std::string& path, const nlohmann::json& report) {
  return writeTextFile(path, jsonText(report));
}

Status writeJson(ooc::OutputFile& out, const nlohmann::json& report) {
  MI_RETURN_IF_ERROR(out.append(jsonText(report)));
  return out.close();
}

}  // namespace mi::cli
