// `mimesh resample`: its options, and the run of one mesh that `mimesh batch` repeats per mesh
// (batch_item.h), so a mesh of a batch goes through the very code of a single run.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_options.h"
#include "mi/progress.h"
#include "mi/status.h"

namespace mi::cli {

/// The options of one resampling run. A field that changes the output bytes or the report
/// must also go into outputOptionsJson(), which decides whether a batch may skip a mesh.
struct ResampleArgs {
  std::string input, output, json, format;
  GridFlags grid;
  std::vector<double> shift;
  std::vector<double> anchor;
  int threads = 0;
  int slabs = 0;
  std::string max_ram, tmp_dir;
  bool quiet = false, progress = false;
  int lods = 1, lod_level = -1;  // pyramid_run.h
  uint64_t target_faces = 0;     // simplify.h; 0 = no second stage
  double target_ratio = 0;       // the second stage aims at this fraction of MI's triangles; 0 = none
  double target_error = 0;       // ... or stops at this error, in bounding-box diagonals; 0 = none
  bool simplifies() const { return target_faces > 0 || target_ratio > 0 || target_error > 0; }
  std::string inside = "nonzero";  // line_rule.h
  bool topology = false;
  std::string attributes = "all";  // vertex_attributes.h
};

/// Adds the options of a run that `resample` and `batch` share: grid sizing and placement,
/// format, attributes, threads, slabs, --max-ram, --tmp-dir, --inside, --topology, --target-faces. Not
/// the input, -o, --json, -q, --progress, --lods and --lod-level, which each command adds.
void addResampleOptions(CLI::App& cmd, ResampleArgs& args);

/// The options that decide the output bytes and the report, canonical (the grid as resolved
/// from the flags, the format by name, the version of mimesh): two runs whose objects are
/// equal write the same files. Threads, slabs, --max-ram and --tmp-dir are left out: the
/// output does not depend on them. kInvalidArgument as the run itself would fail.
Status outputOptionsJson(const ResampleArgs& args, nlohmann::json& out);

/// What a caller other than the command gives a run.
struct ResampleHooks {
  /// Where the run publishes its stages; null: the run draws its own progress line.
  RunProgress* progress = nullptr;
  /// Members added to the JSON report before it is written (batch: its resume record).
  const nlohmann::json* report_extra = nullptr;
  /// Receives the report once the outputs are in place.
  nlohmann::json* report = nullptr;
  /// Run in this process alone even under mpirun (a mesh of a batch whose meshes are shared out
  /// across the ranks): this process reads, writes and reports as without MPI.
  bool alone = false;
};

/// Resamples args.input into args.output (and args.json), each written to a temporary file
/// renamed when complete; prints the summary unless args.quiet. Fails as the pipeline and the
/// writers do (kCancelled after the interrupt token of interrupt.h is requested), leaving no
/// output.
Status runResample(const ResampleArgs& args, const ResampleHooks& hooks = {});

}  // namespace mi::cli
