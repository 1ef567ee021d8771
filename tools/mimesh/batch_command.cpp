// `mimesh batch LIST|DIR -o OUTDIR [resample options]`: every mesh of a list or a directory
// tree resampled in this process, one after the other, each through runBatchItem (the code
// of `mimesh resample`), outputs mirrored under OUTDIR, then a summary. Exit status: 0 when
// every mesh is done, 1 when one failed (the others still run), 130 / 143 after SIGINT /
// SIGTERM (the mesh under way leaves nothing; the summary says what was not run). Across the
// ranks of an MPI job (BatchRanks, ooc/batch_ranks.h) each rank runs the next unclaimed mesh of
// the same order whenever it is free, and rank 0 writes the summary of the whole batch.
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
#include "mi/ooc/batch_ranks.h"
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

// What the batch did with its meshes (this rank's share of them, under ranks).
struct BatchCounts {
  size_t run = 0, skipped = 0, failed = 0, not_run = 0;
};

// The single-process batch over `items`, or, with `ranks`, this rank's share of it.
// `any_failed`: a mesh failed (recorded in its report and the summary; the batch went on).
Status runBatch(BatchArgs& b, ooc::BatchRanks* ranks, bool& any_failed) {
  const bool is_main = !ranks || ranks->rank() == 0;
  // Each rank prints the lines of its meshes; the header and the summary line are rank 0's.
  const bool talks = !b.quiet && is_main;
  int shard = 0, shards = 1;
  if (!b.shard.empty()) MI_RETURN_IF_ERROR(parseShard(b.shard, shard, shards));
  ResampleArgs& args = b.resample;
  if (args.format.empty()) args.format = "ply";
  nlohmann::json options;
  MI_RETURN_IF_ERROR(outputOptionsJson(args, options));
  std::vector<BatchItem> all;
  Status listed = listBatch(b.source, b.out_dir, extensionOf(args.format), all);
  std::error_code ec;
  if (listed.isOk()) std::filesystem::create_directories(b.out_dir, ec);
  if (ec) listed = ioError(b.out_dir + ": cannot create the output directory: " + ec.message());
  // Every rank lists the same files in the same order; no rank claims a mesh before all have.
  if (ranks) listed = ranks->agree(listed);
  MI_RETURN_IF_ERROR(listed);
  const std::vector<BatchItem> items = shardOf(all, shard, shards);

  const auto start = std::chrono::steady_clock::now();
  uint64_t bytes_to_run = 0;
  size_t done_before = 0;
  for (const BatchItem& item : items) {
    if (doneReport(item, options)) ++done_before;
    else bytes_to_run += item.input_bytes;
  }
  if (talks)
    std::fprintf(stderr, "mimesh batch: %zu mesh(es)%s, %zu done by an earlier run (skipped), %zu to run\n",
                 items.size(),
                 shards > 1 ? fmt::format(" in shard {}/{} of {}", shard, shards, all.size()).c_str() : "", done_before,
                 items.size() - done_before);

  const ProgressLine::Mode mode = ProgressLine::modeFor(b.quiet || !is_main, b.progress && is_main);
  BatchPosition position;
  position.total = int(items.size());
  position.start = start;
  position.bytes_after = bytes_to_run;
  // Rows by position in `items`: all of them here, or this rank's share under ranks.
  std::vector<std::pair<size_t, std::string>> texts;
  std::vector<nlohmann::json> rows;
  BatchCounts counts;
  bool interrupted = false;
  const auto runItem = [&](size_t at) {
    const BatchItem& item = items[at];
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
    const nlohmann::json row = batchRow(item, &outcome);
    const int shown = ranks ? int(at) + 1 : position.done;  // the mesh's place in the batch order
    switch (outcome.state) {
      case BatchOutcome::State::kSkipped:
        ++counts.skipped;
        break;
      case BatchOutcome::State::kCancelled:
        interrupted = true;
        ++counts.not_run;
        break;
      case BatchOutcome::State::kFailed:
        ++counts.failed;
        if (!b.quiet)
          std::fprintf(stderr, "mimesh batch %d/%d %s: %s\n", shown, position.total, item.input.c_str(),
                       outcome.status.toString().c_str());
        break;
      case BatchOutcome::State::kRun:
        ++counts.run;
        position.seconds_run += outcome.seconds;
        position.bytes_run += item.input_bytes;
        position.faces_run += row["faces"].get<uint64_t>();
        if (!b.quiet)
          std::fprintf(stderr, "mimesh batch %d/%d %s: %llu -> %llu triangles, %.2f s%s\n", shown, position.total,
                       item.input.c_str(), (unsigned long long)row["faces"].get<uint64_t>(),
                       (unsigned long long)row["output_faces"].get<uint64_t>(), outcome.seconds,
                       row["closed"].get<bool>() ? "" : ", NOT closed");
        break;
    }
    if (ranks) texts.emplace_back(at, row.dump());
    else rows.push_back(row);
  };
  if (!ranks) {
    for (size_t at = 0; at < items.size(); ++at) {
      if (interrupted) {
        rows.push_back(batchRow(items[at], nullptr));
        ++counts.not_run;
      } else {
        runItem(at);
      }
    }
  } else {
    for (;;) {
      size_t at = 0;
      const Status claimed = ranks->claim(at);
      if (claimed.code() == StatusCode::kCancelled) return claimed;
      MI_RETURN_IF_ERROR(claimed);
      if (at >= items.size()) break;
      runItem(at);
      // An interrupted rank leaves at once (main() abandons MPI): its peers, signalled alike,
      // do the same, and no summary is written; a re-run skips what was done and writes it.
      if (interrupted) return {StatusCode::kCancelled, "interrupted"};
    }
    MI_RETURN_IF_ERROR(ranks->gatherRows(texts));
    if (is_main) {
      counts = {};
      for (const auto& [at, text] : texts) {
        rows.push_back(nlohmann::json::parse(text));
        const std::string state = rows.back()["status"].get<std::string>();
        if (state == "run") ++counts.run;
        else if (state == "skipped") ++counts.skipped;
        else if (state == "failed") ++counts.failed;
        else ++counts.not_run;
      }
      if (rows.size() != items.size())
        return ioError(
            fmt::format("{}: the ranks returned {} rows for {} meshes", b.source, rows.size(), items.size()));
    }
  }

  nlohmann::json header = {{"source", b.source},
                           {"out_dir", b.out_dir},
                           {"shard", b.shard.empty() ? nlohmann::json() : nlohmann::json(b.shard)},
                           {"options", options},
                           {"interrupted", interrupted},
                           {"seconds", secondsSince(start)}};
  const std::string stem = shards > 1 ? fmt::format("summary-shard-{}-of-{}", shard, shards) : "summary";
  Status written = is_main ? writeBatchSummary(b.out_dir, stem, header, rows) : Status::ok();
  // Every rank exits as rank 0 does: 1 when its summary was not written or a mesh failed.
  if (ranks) {
    written = ranks->agree(written);
    const Status all_ok =
        ranks->agree(counts.failed > 0 ? Status(StatusCode::kIoError, "a mesh failed") : Status::ok());
    if (!all_ok.isOk() && all_ok.code() != StatusCode::kCancelled) counts.failed = std::max<size_t>(counts.failed, 1);
  }
  MI_RETURN_IF_ERROR(written);
  if (talks)
    std::fprintf(stderr,
                 "mimesh batch: %zu mesh(es): %zu run, %zu skipped (done earlier), %zu failed, %zu not run%s; "
                 "%.1f s; summary in %s\n",
                 rows.size(), counts.run, counts.skipped, counts.failed, counts.not_run,
                 interrupted ? " (interrupted)" : "", secondsSince(start),
                 (std::filesystem::path(b.out_dir) / (stem + ".json")).c_str());
  any_failed = counts.failed > 0;
  return Status::ok();
}

}  // namespace

void addBatchCommand(CLI::App& app, Outcome& outcome, BatchRanksMaker make_ranks) {
  auto args = std::make_shared<BatchArgs>();
  CLI::App* cmd = app.add_subcommand("batch", "Resample every mesh of a list file or a directory tree, resumably");
  cmd->add_option(
         "source", args->source,
         "A list file (one mesh path per line) or a directory (its *.ply, *.obj, *.stl, *.off, also .gz, .zst)")
      ->required();
  cmd->add_option("-o,--output", args->out_dir,
                  "Output directory: each mesh's output and its JSON report mirror the input's place, with "
                  "summary.json and summary.csv")
      ->required();
  addResampleOptions(*cmd, args->resample);
  cmd->get_option("--format")->description("Output format: ply (binary, the default), ply-ascii, obj, stl");
  cmd->add_option(
      "--shard", args->shard,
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
  cmd->callback([args, &outcome, make_ranks] {
    installInterruptHandlers();
    std::unique_ptr<ooc::BatchRanks> ranks = make_ranks ? make_ranks() : nullptr;
    outcome.status = runBatch(*args, ranks.get(), outcome.found_defects);
  });
}

}  // namespace mi::cli
