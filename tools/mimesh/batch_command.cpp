// `mimesh batch LIST|DIR -o OUTDIR [resample options]`: every mesh of a list or a directory
// tree resampled in this process, one after the other, each through runBatchItem (the code
// of `mimesh resample`), outputs mirrored under OUTDIR, then a summary. Exit status: 0 when
// every mesh is done, 1 when one failed (the others still run), 130 / 143 after SIGINT /
// SIGTERM (the mesh under way leaves nothing; the summary says what was not run).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "batch_item.h"
#include "batch_list.h"
#include "batch_summary.h"
#include "commands.h"
#include "interrupt.h"
#include "progress_line.h"
#include "resample_command.h"

namespace mi::cli {

namespace {

struct BatchArgs {
  std::string source, out_dir, shard;
  ResampleArgs resample;
  bool quiet = false, progress = false;
};

std::string extensionOf(const std::string& format) {
  if (format == "obj") return ".obj";
  if (format == "stl") return ".stl";
  return ".ply";
}

Status runBatch(BatchArgs& b) {
  int shard = 0, shards = 1;
  if (!b.shard.empty()) MI_RETURN_IF_ERROR(parseShard(b.shard, shard, shards));
  ResampleArgs& args = b.resample;
  if (args.format.empty()) args.format = "ply";
  nlohmann::json options;
  MI_RETURN_IF_ERROR(outputOptionsJson(args, options));
  std::vector<BatchItem> all;
  MI_RETURN_IF_ERROR(listBatch(b.source, b.out_dir, extensionOf(args.format), all));
  const std::vector<BatchItem> items = shardOf(all, shard, shards);
  std::error_code ec;
  std::filesystem::create_directories(b.out_dir, ec);
  if (ec) return ioError(b.out_dir + ": cannot create the output directory: " + ec.message());

  const auto start = std::chrono::steady_clock::now();
  uint64_t bytes_to_run = 0;
  size_t done_before = 0;
  for (const BatchItem& item : items) {
    if (doneReport(item, options)) ++done_before;
    else bytes_to_run += item.input_bytes;
  }
  if (!b.quiet)
    std::fprintf(stderr, "mimesh batch: %zu mesh(es)%s, %zu done by an earlier run (skipped), %zu to run\n", items.size(),
                 shards > 1 ? fmt::format(" in shard {}/{} of {}", shard, shards, all.size()).c_str() : "", done_before,
                 items.size() - done_before);

  const ProgressLine::Mode mode = ProgressLine::modeFor(b.quiet, b.progress);
  BatchPosition position;
  position.total = int(items.size());
  position.start = start;
  position.bytes_after = bytes_to_run;
  std::vector<nlohmann::json> rows;
  size_t run = 0, skipped = 0, failed = 0, not_run = 0;
  bool interrupted = false;
  for (const BatchItem& item : items) {
    if (interrupted) {
      rows.push_back(batchRow(item, nullptr));
      ++not_run;
      continue;
    }
    position.name = item.input;
    const bool will_run = !doneReport(item, options);
    if (will_run) {
      position.bytes_current = item.input_bytes;
      // min: a mesh found done at the start may have to run after all (its report removed since).
      position.bytes_after -= std::min(position.bytes_after, item.input_bytes);
    }
    BatchOutcome outcome;
    {
      ProgressLine line(will_run ? mode : ProgressLine::Mode::kOff, position);
      outcome = runBatchItem(item, args, options, &line.progress());
    }
    ++position.done;
    rows.push_back(batchRow(item, &outcome));
    const nlohmann::json& row = rows.back();
    switch (outcome.state) {
      case BatchOutcome::State::kSkipped: ++skipped; break;
      case BatchOutcome::State::kCancelled:
        interrupted = true;
        ++not_run;
        break;
      case BatchOutcome::State::kFailed:
        ++failed;
        if (!b.quiet) std::fprintf(stderr, "mimesh batch %d/%d %s: %s\n", position.done, position.total,
                                   item.input.c_str(), outcome.status.toString().c_str());
        break;
      case BatchOutcome::State::kRun:
        ++run;
        position.seconds_run += outcome.seconds;
        position.bytes_run += item.input_bytes;
        position.faces_run += row["faces"].get<uint64_t>();
        if (!b.quiet)
          std::fprintf(stderr, "mimesh batch %d/%d %s: %llu -> %llu triangles, %.2f s%s\n", position.done,
                       position.total, item.input.c_str(), (unsigned long long)row["faces"].get<uint64_t>(),
                       (unsigned long long)row["output_faces"].get<uint64_t>(), outcome.seconds,
                       row["closed"].get<bool>() ? "" : ", NOT closed");
        break;
    }
  }

  nlohmann::json header = {{"source", b.source},
                           {"out_dir", b.out_dir},
                           {"shard", b.shard.empty() ? nlohmann::json() : nlohmann::json(b.shard)},
                           {"options", options},
                           {"interrupted", interrupted},
                           {"seconds", secondsSince(start)}};
  const std::string stem = shards > 1 ? fmt::format("summary-shard-{}-of-{}", shard, shards) : "summary";
  MI_RETURN_IF_ERROR(writeBatchSummary(b.out_dir, stem, header, rows));
  if (!b.quiet)
    std::fprintf(stderr, "mimesh batch: %zu mesh(es): %zu run, %zu skipped (done earlier), %zu failed, %zu not run%s; "
                 "%.1f s; summary in %s\n",
                 rows.size(), run, skipped, failed, not_run, interrupted ? " (interrupted)" : "", secondsSince(start),
                 (std::filesystem::path(b.out_dir) / (stem + ".json")).c_str());
  if (failed > 0) setExitCode(1);
  return Status::ok();
}

}  // namespace

void addBatchCommand(CLI::App& app) {
  auto args = std::make_shared<BatchArgs>();
  CLI::App* cmd = app.add_subcommand("batch", "Resample every mesh of a list file or a directory tree, resumably");
  cmd->add_option("source", args->source,
                  "A list file (one mesh path per line) or a directory (its *.ply, *.obj, *.stl, *.off, also .gz, .zst)")
      ->required();
  cmd->add_option("-o,--output", args->out_dir,
                  "Output directory: each mesh's output and its JSON report mirror the input's place, with "
                  "summary.json and summary.csv")
      ->required();
  addResampleOptions(*cmd, args->resample);
  cmd->get_option("--format")->description("Output format: ply (binary, the default), ply-ascii, obj, stl");
  cmd->add_option("--shard", args->shard,
                  "Run only shard I of N (0-based) of the list, largest meshes first: one per job of a scheduler's array");
  cmd->add_flag("-q,--quiet", args->quiet, "No line per mesh, no summary and no progress line on stderr");
  cmd->add_flag("--progress", args->progress, "Progress on stderr even when it is not a terminal (a line per second)");
  cmd->footer(
      "A mesh whose output and report exist from a run with the same options (and the same input file) is\n"
      "skipped, so a batch that was stopped finishes the rest when run again. A mesh that fails is recorded\n"
      "in its report and the summary, and the batch goes on; the exit status is 1 when any failed.\n"
      "\n"
      "Examples:\n"
      "  mimesh batch archive/ -o resampled/ --max-ram 8G\n"
      "      every mesh under archive/, each within 8 GiB, outputs as resampled/<same path>.ply\n"
      "  mimesh batch list.txt -o out/ --cells 1e6 --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT\n"
      "      one job of an array splits the list with the others");
  cmd->callback([args] {
    installInterruptHandlers();
    const Status status = runBatch(*args);
    if (!status.isOk()) reportFailure(status);
  });
}

}  // namespace mi::cli
