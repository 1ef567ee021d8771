#include "batch_summary.h"

#include <fmt/format.h>

#include <filesystem>

#include "run_report.h"

namespace mi::cli {

namespace {

const char* stateName(const BatchOutcome* outcome) {
  if (!outcome) return "not run";
  switch (outcome->state) {
    case BatchOutcome::State::kRun:
      return "run";
    case BatchOutcome::State::kSkipped:
      return "skipped";
    case BatchOutcome::State::kFailed:
      return "failed";
    case BatchOutcome::State::kCancelled:
      return "not run";
  }
  return "failed";
}

// A CSV field: quoted when it holds a comma, a quote or a line break, quotes doubled.
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string csvValue(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return csvField(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_float()) return fmt::format("{:.3f}", v.get<double>());
  return v.dump();
}

}  // namespace

nlohmann::json batchRow(const BatchItem& item, const BatchOutcome* outcome) {
  nlohmann::json row = {
      {"input", item.input}, {"output", item.output},   {"report", item.report}, {"status", stateName(outcome)},
      {"faces", nullptr},    {"output_faces", nullptr}, {"seconds", nullptr},    {"peak_memory_bytes", nullptr},
      {"closed", nullptr},   {"error", nullptr}};
  if (!outcome || outcome->state == BatchOutcome::State::kCancelled) return row;
  const nlohmann::json& r = outcome->report;
  if (outcome->state == BatchOutcome::State::kFailed) {
    row["error"] = r.value("error", outcome->status.toString());
    return row;
  }
  row["faces"] = r.value("input_triangles", uint64_t(0));
  row["output_faces"] = r.contains("simplify") ? r["simplify"].value("output_triangles", uint64_t(0))
                                               : r.value("output_triangles", uint64_t(0));
  double seconds = 0;
  if (r.contains("seconds"))
    for (const auto& [stage, value] : r["seconds"].items()) seconds += value.get<double>();
  if (r.contains("simplify")) seconds += r["simplify"].value("seconds", 0.0);
  row["seconds"] = seconds;
  row["peak_memory_bytes"] = r.value("peak_rss_bytes", uint64_t(0));
  row["closed"] = r.contains("topology") ? r["topology"]["output"].value("closed", false)
                                         : r.contains("holes") && r["holes"].value("open_edges", uint64_t(1)) == 0;
  return row;
}

Status writeBatchSummary(const std::string& out_dir, const std::string& stem, nlohmann::json header,
                         const std::vector<nlohmann::json>& rows) {
  uint64_t faces = 0, output_faces = 0;
  nlohmann::json counts = {{"run", 0}, {"skipped", 0}, {"failed", 0}, {"not run", 0}};
  static const char* kColumns[] = {
      "input", "output", "status", "faces", "output_faces", "seconds", "peak_memory_bytes", "closed", "error"};
  std::string csv;
  for (const char* c : kColumns) csv += std::string(csv.empty() ? "" : ",") + c;
  csv += "\r\n";  // RFC 4180 line breaks
  for (const nlohmann::json& row : rows) {
    counts[row["status"].get<std::string>()] = counts[row["status"].get<std::string>()].get<int>() + 1;
    if (row["faces"].is_number()) faces += row["faces"].get<uint64_t>();
    if (row["output_faces"].is_number()) output_faces += row["output_faces"].get<uint64_t>();
    for (size_t i = 0; i < std::size(kColumns); ++i) csv += (i ? "," : "") + csvValue(row[kColumns[i]]);
    csv += "\r\n";
  }
  header["meshes"] = rows.size();
  header["counts"] = counts;
  header["faces"] = faces;
  header["output_faces"] = output_faces;
  header["rows"] = rows;
  const std::filesystem::path dir(out_dir);
  MI_RETURN_IF_ERROR(writeJsonFile((dir / (stem + ".json")).string(), header));
  return writeTextFile((dir / (stem + ".csv")).string(), csv);
}

}  // namespace mi::cli
