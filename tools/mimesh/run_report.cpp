#include "run_report.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "mi/intercept.h"
#include "mi/version.h"

namespace mi::cli {

uint64_t peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return uint64_t(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

nlohmann::json resampleJson(const std::string& input, const std::string& output, double read_seconds,
                            double write_seconds, const ResampleStats& stats) {
  const GridSpec& g = stats.grid;
  const ReconstructStats& r = stats.reconstruct;
  return {
      {"input", input},
      {"output", output},
      {"input_triangles", stats.input_triangles},
      {"inside", insideRuleName(stats.inside)},
      {"grid",
       {{"cells", {g.cells(0), g.cells(1), g.cells(2)}},
        {"cell_count", g.cellCount()},
        {"cell_size", g.cell_size},
        {"origin", {g.origin.x, g.origin.y, g.origin.z}},
        {"slabs", stats.slabs}}},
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
}

void addBudgetFigures(const ooc::BudgetStats& stats, nlohmann::json& report) {
  const ooc::SpillStoreStats& spill = stats.spill;
  const double record_bytes = double(spill.records_spilled) * sizeof(LineRecord);
  const bool spilled = spill.encoded_bytes > 0 && spill.records_spilled > 0;
  report["budget"] = {{"max_ram_bytes", stats.budget_bytes},
                      {"reserved_peak_bytes", stats.reserved_peak_bytes},
                      {"spill_buffer_bytes", stats.spill_buffer_bytes},
                      {"estimated_intercepts", stats.estimated_records},
                      {"mapped_input", stats.mapped}};
  report["spill"] = {{"intercepts_spilled", spill.records_spilled},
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
  report["warnings"] = stats.reader_warnings;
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

std::string resampleSummary(const nlohmann::json& j) {
  std::ostringstream s;
  const auto& g = j["grid"];
  const auto& t = j["seconds"];
  char line[512];
  std::snprintf(line, sizeof line, "mimesh resample %s -> %s\n", j["input"].get<std::string>().c_str(),
                j["output"].get<std::string>().c_str());
  s << line;
  std::snprintf(line, sizeof line, "  input triangles      %llu\n", (unsigned long long)j["input_triangles"]);
  s << line;
  std::snprintf(line, sizeof line, "  grid                 %d x %d x %d cells (%llu), cell size %.6g, %d slab(s)\n",
                g["cells"][0].get<int>(), g["cells"][1].get<int>(), g["cells"][2].get<int>(),
                (unsigned long long)g["cell_count"], g["cell_size"].get<double>(), g["slabs"].get<int>());
  s << line;
  std::snprintf(line, sizeof line, "  intercepts           %llu found, %llu after removal, inside rule %s\n",
                (unsigned long long)j["intercepts"]["found"], (unsigned long long)j["intercepts"]["kept"],
                j["inside"].get<std::string>().c_str());
  s << line;
  std::snprintf(line, sizeof line, "  cells                %llu active, %llu non-canonical\n",
                (unsigned long long)j["cells"]["active"], (unsigned long long)j["cells"]["noncanonical"]);
  s << line;
  std::snprintf(line, sizeof line, "  holes                %llu closed (%llu triangles), %llu boundary edges left open\n",
                (unsigned long long)j["holes"]["loops"], (unsigned long long)j["holes"]["triangles"],
                (unsigned long long)j["holes"]["open_edges"]);
  s << line;
  std::snprintf(line, sizeof line, "  output               %llu vertices, %llu triangles\n",
                (unsigned long long)j["output_vertices"], (unsigned long long)j["output_triangles"]);
  s << line;
  std::snprintf(line, sizeof line,
                "  seconds              read %.3f, scan %.3f, discretize %.3f, seal %.3f, reconstruct %.3f, write %.3f\n",
                t["read"].get<double>(), t["scan"].get<double>(), t["discretize"].get<double>(),
                t["seal"].get<double>(), t["reconstruct"].get<double>(), t["write"].get<double>());
  s << line;
  constexpr double kMiB = 1024.0 * 1024.0;
  if (j.contains("spill")) {
    const auto& sp = j["spill"];
    if (sp["files"].get<uint64_t>() > 0)
      std::snprintf(line, sizeof line,
                    "  spill                %llu intercepts in %llu file(s), %.1f MiB (%.2fx, %.2f bytes/intercept), "
                    "%llu kept in RAM\n",
                    (unsigned long long)sp["intercepts_spilled"], (unsigned long long)sp["files"],
                    double(sp["bytes"].get<uint64_t>()) / kMiB, sp["compression_ratio"].get<double>(),
                    sp["bytes_per_intercept"].get<double>(), (unsigned long long)sp["intercepts_in_ram"]);
    else
      std::snprintf(line, sizeof line, "  spill                none (%llu intercepts in RAM, %.1f MiB of buffer)\n",
                    (unsigned long long)sp["intercepts_in_ram"],
                    double(j["budget"]["spill_buffer_bytes"].get<uint64_t>()) / kMiB);
    s << line;
    const auto& d = j["dereference"];
    if (d["vertex_array_bytes"].get<uint64_t>() > 0) {
      std::snprintf(line, sizeof line,
                    "  dereference          vertex array %.1f MiB, window %llu vertices, %llu outlier faces "
                    "(%llu vertex, %llu face blocks), %.1f MiB written, %.3f s\n",
                    double(d["vertex_array_bytes"].get<uint64_t>()) / kMiB,
                    (unsigned long long)d["window_vertices"].get<uint64_t>(),
                    (unsigned long long)d["outlier_faces"].get<uint64_t>(),
                    (unsigned long long)d["vertex_blocks"].get<uint64_t>(),
                    (unsigned long long)d["face_blocks"].get<uint64_t>(), double(d["bytes"].get<uint64_t>()) / kMiB,
                    d["seconds"].get<double>());
      s << line;
    }
    std::snprintf(line, sizeof line, "  disk written         %.1f MiB\n", double(j["disk_bytes_written"].get<uint64_t>()) / kMiB);
    s << line;
  }
  if (j.contains("topology")) {
    for (const char* which : {"input", "output"}) {
      const auto& t = j["topology"][which];
      const long long genus = t["genus"].get<long long>();
      std::snprintf(line, sizeof line, "  %-20s %llu component(s), genus %s, %s\n", which,
                    (unsigned long long)t["components"].get<uint64_t>(),
                    genus >= 0 ? std::to_string(genus).c_str() : "undefined",
                    t["closed"].get<bool>() && t["manifold"].get<bool>() && t["oriented"].get<bool>()
                        ? "closed, manifold, oriented"
                        : "defective");
      s << line;
    }
  }
  std::snprintf(line, sizeof line, "  peak memory          %.1f MiB\n",
                double(j["peak_rss_bytes"].get<uint64_t>()) / kMiB);
  s << line;
  return s.str();
}

Status writeJsonFile(const std::string& path, const nlohmann::json& report) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    // Every report names the version that wrote it (mi/version.h, from project(VERSION)).
    nlohmann::json stamped = report;
    stamped["mimesh_version"] = MIMESH_VERSION;
    out << stamped.dump(2) << '\n';
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return ioError(path + ": cannot write the JSON report");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return ioError(path + ": cannot write the JSON report: " + ec.message());
  }
  return Status::ok();
}

}  // namespace mi::cli
