#include "batch_item.h"

#include <malloc.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "interrupt.h"
#include "run_report.h"

namespace mi::cli {

namespace {

namespace fs = std::filesystem;

bool isRegularFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

}  // namespace

nlohmann::json batchRecord(const BatchItem& item, const nlohmann::json& options) {
  struct stat st {};
  const bool found = ::stat(item.input.c_str(), &st) == 0;
  return {{"options", options},
          {"input_bytes", found ? uint64_t(st.st_size) : 0},
          {"input_mtime_ns", found ? int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec : 0}};
}

std::optional<nlohmann::json> doneReport(const BatchItem& item, const nlohmann::json& options) {
  if (!isRegularFile(item.output) || !isRegularFile(item.report)) return std::nullopt;
  std::ifstream in(item.report, std::ios::binary);
  // A report that does not parse (written by something else) is not a record: run again.
  nlohmann::json report = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!report.is_object() || report.contains("error") || !report.contains("batch") ||
      report["batch"] != batchRecord(item, options))
    return std::nullopt;
  return report;
}

BatchOutcome runBatchItem(const BatchItem& item, const ResampleArgs& args, const nlohmann::json& options,
                          RunProgress* progress) {
  const auto start = std::chrono::steady_clock::now();
  BatchOutcome outcome;
  if (std::optional<nlohmann::json> done = doneReport(item, options)) {
    outcome.state = BatchOutcome::State::kSkipped;
    outcome.report = std::move(*done);
    return outcome;
  }
  ResampleArgs a = args;
  a.input = item.input;
  a.output = item.output;
  a.json = item.report;
  a.quiet = true;
  a.progress = false;
  const nlohmann::json extra = {{"batch", batchRecord(item, options)}};
  std::error_code ec;
  fs::create_directories(fs::path(item.output).parent_path(), ec);
  if (ec) {
    outcome.status =
        ioError(fs::path(item.output).parent_path().string() + ": cannot create the directory: " + ec.message());
  } else {
#ifdef __GLIBC__
    // The heap the previous mesh freed goes back to the system, so that this mesh's peak is
    // its own and a long batch does not keep its largest mesh's heap.
    malloc_trim(0);
#endif
    resetPeakRss();
    // alone: under mpirun each rank runs its own meshes (batch_command.cpp).
    outcome.status = runResample(a, {progress, &extra, &outcome.report, /*alone=*/true});
  }
  outcome.seconds = secondsSince(start);
  if (outcome.status.isOk()) {
    outcome.state = BatchOutcome::State::kRun;
    return outcome;
  }
  // Interrupted: whatever the stage returned (kCancelled, or an I/O error from EINTR).
  if (outcome.status.code() == StatusCode::kCancelled || interruptToken().requested()) {
    outcome.state = BatchOutcome::State::kCancelled;
    return outcome;
  }
  outcome.state = BatchOutcome::State::kFailed;
  outcome.report = {{"input", item.input}, {"output", item.output}, {"error", outcome.status.toString()}};
  outcome.report.update(extra);
  // The failure stays recorded in the summary even when its report cannot be written.
  const Status written = writeJsonFile(item.report, outcome.report);
  if (!written.isOk()) outcome.report["report_error"] = written.toString();
  return outcome;
}

}  // namespace mi::cli
