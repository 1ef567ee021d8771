#include "resample_command.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "cli_options.h"
#include "commands.h"
#include "interrupt.h"
#include "mi/lod.h"
#include "mi/mesh_topology.h"
#include "mi/ooc/budget_resample.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/ooc/ram_budget.h"
#include "mi/parallel.h"
#include "mi/pipeline.h"
#include "mi/simplify.h"
#include "mi/version.h"
#include "progress_line.h"
#include "pyramid_run.h"
#include "run_report.h"
#include "run_result.h"
#if MI_WITH_MPI
#include "mi/dist/mpi_session.h"
#include "mi/dist/mpi_slab_ranks.h"
#endif

namespace mi::cli {

namespace {

Status readTopology(const std::string& path, TopologyReport& out) {
  IndexedMesh mesh;
  MI_RETURN_IF_ERROR(ooc::readMesh(path, mesh));
  out = analyzeTopology(mesh);
  return Status::ok();
}

Status gridOptions(const ResampleArgs& a, GridOptions& o) {
  GridOptions from_input;
  from_input.sizing = GridOptions::Sizing::kFromInput;
  MI_RETURN_IF_ERROR(gridOptionsFromFlags(a.grid, from_input, o));
  if (!a.shift.empty()) o.shift = {a.shift[0], a.shift[1], a.shift[2]};
  if (!a.anchor.empty()) o.anchor = Vec3d{a.anchor[0], a.anchor[1], a.anchor[2]};
  return Status::ok();
}

// A face target (--target-faces, --target-ratio) promises the count within 5%: a simplification
// that stops above it fails and says why, instead of giving a larger mesh with exit 0.
Status refuseMissedTarget(const std::string& input, const SimplifyGoal& goal, const SimplifyReport& r) {
  if (goal.triangles == 0 || r.met_target) return Status::ok();
  const std::string grid = "; a coarser grid (--cells, --resolution, --cell-size) gives fewer triangles from MI itself";
  if (r.kept_input)
    return {StatusCode::kUnsupported, input + ": no simplification of MI's " + std::to_string(r.input_triangles) +
                                          " triangles towards " + std::to_string(goal.triangles) +
                                          " kept the output closed and manifold, of its genus and components (" +
                                          std::to_string(r.attempts) + " attempts)" + grid};
  return {StatusCode::kUnsupported, input + ": the simplification stopped at " + std::to_string(r.output_triangles) +
                                        " triangles, more than 5% above the target " + std::to_string(goal.triangles) +
                                        ": no further collapse keeps the output closed and manifold (" +
                                        std::to_string(r.locked_vertices) + " vertices locked around defects, " +
                                        std::to_string(r.attempts) + " attempts)" + grid};
}

#if MI_WITH_MPI
nlohmann::json ranksJson(const std::vector<dist::RankFigures>& figures) {
  nlohmann::json ranks = nlohmann::json::array();
  for (const dist::RankFigures& f : figures)
    ranks.push_back({{"rank", f.rank},
                     {"faces", f.faces},
                     {"slabs", {f.first_slab, f.end_slab}},
                     {"records_sent", f.records_sent},
                     {"record_bytes_sent", f.record_bytes_sent},
                     {"slab_bytes_sent", f.slab_bytes_sent},
                     {"messages", f.messages},
                     {"records_spilled", f.records_spilled},
                     {"peak_rss_bytes", f.peak_rss_bytes},
                     {"seconds",
                      {{"discretize", f.discretize_seconds},
                       {"exchange", f.exchange_seconds},
                       {"seal_send", f.seal_send_seconds}}}});
  return ranks;
}
#endif

}  // namespace

Status runResample(const ResampleArgs& a, const ResampleHooks& hooks) {
  GridOptions grid_options;
  MI_RETURN_IF_ERROR(gridOptions(a, grid_options));
  ooc::OutputFormat format;
  MI_RETURN_IF_ERROR(outputFormatFromFlag(a.format, a.output, format));
  std::vector<std::string> outputs = {a.output, a.json};
  if (a.lods > 1 && a.lod_level < 0) {
    if (a.output == "-")
      return invalidArgument("--lods writes OUT_lod1, OUT_lod2, ... beside OUT: give a file, not -o -");
    for (int l = 1; l < a.lods; ++l) outputs.push_back(lodOutputPath(a.output, l));
  }
  MI_RETURN_IF_ERROR(checkRunFiles(outputs, {a.input}));
  const ThreadLimit threads(a.threads);
  InsideRule inside;
  if (!parseInsideRule(a.inside, inside))
    return invalidArgument("--inside must be nonzero or evenodd, not '" + a.inside + "'");
  AttributeSelection attributes;
  MI_RETURN_IF_ERROR(AttributeSelection::parse(a.attributes, attributes));
#if MI_WITH_MPI
  // These keep the whole output in one process, or write levels beside it.
  const bool across_ranks = dist::MpiSession::active() && !hooks.alone;
  if (across_ranks && (a.lods > 1 || a.lod_level >= 0 || a.simplifies() || a.topology))
    return invalidArgument(
        "--lods, --lod-level, --target-* and --topology do not run across MPI ranks "
        "(run them without mpirun)");
#endif
  ooc::BudgetOptions budget;
#if MI_WITH_MPI
  std::unique_ptr<dist::MpiSlabRanks> ranks;
  if (across_ranks) {
    ranks = std::make_unique<dist::MpiSlabRanks>(&interruptToken());
    budget.ranks = ranks.get();
  }
#endif
  const bool writes = isReportingRank(hooks.alone);
  if (!a.max_ram.empty()) MI_RETURN_IF_ERROR(ooc::parseByteSize(a.max_ram, budget.max_ram_bytes));
  budget.tmp_dir = a.tmp_dir;
  budget.slabs = a.slabs;
  budget.inside = inside;
  budget.attributes = attributes;
  budget.output_kept_for_simplify = a.simplifies();
  budget.cancel = &interruptToken();

  // No temporary file is made before the input is known to be readable (a FIFO is refused).
  Status run = ooc::checkRegularInput(a.input);
  if (a.lods > 1 || a.lod_level >= 0) {
    MI_RETURN_IF_ERROR(run);
    if (a.simplifies())
      return invalidArgument(
          "--target-faces, --target-ratio and --target-error cannot be combined with --lods or --lod-level");
    // The pyramid seals its levels with the default rule only (lod.h).
    if (inside != InsideRule::kNonZero)
      return invalidArgument("--inside evenodd cannot be combined with --lods or --lod-level");
    return runPyramid(
        {a.input, a.output, a.json, grid_options, format, budget, a.lods, a.lod_level, a.quiet, a.progress});
  }
  ProgressLine line(ProgressLine::modeFor(a.quiet || hooks.progress || !writes, a.progress && writes));
  RunProgress& progress = hooks.progress ? *hooks.progress : line.progress();
  if (a.simplifies()) progress.planLast({RunStage::kSimplify});
  progress.planLast({RunStage::kWrite});
  budget.progress = &progress;
  std::unique_ptr<ooc::MeshFileWriter> writer;
  if (run.isOk() && writes) run = ooc::MeshFileWriter::open(a.output, format, writer, budget.cancel);
  // Opened before the run, so that a report that cannot be written fails before the work.
  std::unique_ptr<ooc::OutputFile> report_file;
  if (run.isOk() && writes && !a.json.empty()) run = ooc::OutputFile::open(a.json, report_file, budget.cancel);
  if (run.isOk() && writer && writer->inPlace() && a.topology)
    run = invalidArgument("--topology reads the output back: write it to a regular file, not " + a.output);
  // With --target-faces the output stays in RAM for the simplifier, then goes to the writer;
  // the ranks other than 0 give no output, nor a run whose input or output was refused.
  MemoryMeshSink in_ram;
  MeshSink& sink = a.simplifies() || !writer ? static_cast<MeshSink&>(in_ram) : *writer;
  ooc::BudgetStats budget_stats;
  if (run.isOk()) run = ooc::resampleFileWithinBudget(a.input, grid_options, budget, sink, budget_stats);
  // Every rank learns whether all succeeded before rank 0 makes the output appear.
  if (budget.ranks) run = budget.ranks->finish(run);
  MI_RETURN_IF_ERROR(run);
  if (!writes) return Status::ok();
  const ResampleStats& stats = budget_stats.resample;
  MI_RETURN_IF_ERROR(refuseEmptyOutput(a.input, stats.grid, stats.reconstruct.triangles));
  const double read_seconds = budget_stats.read_seconds;
  SimplifyReport simplified;
  SimplifyGoal goal;
  double simplify_seconds = 0;
  if (a.simplifies()) {
    progress.begin(RunStage::kSimplify, 0);
    const auto simplify_start = std::chrono::steady_clock::now();
    goal.triangles =
        a.target_faces > 0 ? a.target_faces
        : a.target_ratio > 0
            ? std::max<uint64_t>(1, uint64_t(std::ceil(a.target_ratio * double(in_ram.mesh.triangles.size()))))
            : 0;
    goal.max_error = a.target_error;
    IndexedMesh out;
    MI_RETURN_IF_ERROR(simplifyMesh(in_ram.mesh, goal, out, simplified, budget.cancel));
    simplify_seconds = secondsSince(simplify_start);
    MI_RETURN_IF_ERROR(refuseMissedTarget(a.input, goal, simplified));
    const VertexAttributes& attributes = out.attributes;
    if (!attributes.empty()) MI_RETURN_IF_ERROR(writer->setAttributeLayout(attributes.layout));
    MI_RETURN_IF_ERROR(writer->addVertices(out.positions, attributes.empty() ? nullptr : attributes.values.data(),
                                           attributes.layout.stride()));
    for (const TriangleIndices& t : out.triangles) MI_RETURN_IF_ERROR(writer->addTriangle(t[0], t[1], t[2]));
  }
  const auto start = std::chrono::steady_clock::now();
  progress.begin(RunStage::kWrite, 0);
  MI_RETURN_IF_ERROR(writer->prepare());
  const double write_seconds = secondsSince(start);
  line.finish();

  nlohmann::json report = resampleJson(a.input, a.output, read_seconds, write_seconds, stats, outputBytes(*writer));
  addBudgetFigures(budget_stats, report);
#if MI_WITH_MPI
  if (ranks) report["ranks"] = ranksJson(ranks->figures());
#endif
  if (a.simplifies())
    report["simplify"] = {{"target_triangles", goal.triangles},
                          {"target_error", goal.max_error},
                          {"locked_vertices", simplified.locked_vertices},
                          {"output_triangles", simplified.output_triangles},
                          {"attempts", simplified.attempts},
                          {"accepted_target", simplified.target_triangles},
                          {"kept_input", simplified.kept_input},
                          {"relative_error", simplified.relative_error},
                          {"seconds", simplify_seconds}};
  if (a.topology) {
    // Both meshes are read back whole: this is a report step after the run, outside --max-ram.
    TopologyReport input_topology, output_topology;
    MI_RETURN_IF_ERROR(readTopology(a.input, input_topology));
    MI_RETURN_IF_ERROR(readTopology(writer->contentPath(), output_topology));
    report["topology"] = {{"input", topologyJson(input_topology)}, {"output", topologyJson(output_topology)}};
  }
  if (hooks.report_extra) report.update(*hooks.report_extra);
  if (report_file) MI_RETURN_IF_ERROR(writeJson(*report_file, report));
  MI_RETURN_IF_ERROR(commitResult({writer.get()}, report_file.get()));
  if (!a.quiet) std::fputs(resampleSummary(report).c_str(), stderr);
  if (!a.quiet && a.simplifies())
    std::fprintf(stderr, "  simplified           %llu triangles (target %llu, %d attempt(s)%s)\n",
                 (unsigned long long)simplified.output_triangles, (unsigned long long)goal.triangles,
                 simplified.attempts, simplified.kept_input ? ", kept MI's output" : "");
  if (hooks.report) *hooks.report = std::move(report);
  return Status::ok();
}

// Under mpirun every rank runs the command; only rank 0 writes the output and reports, unless
// each rank runs its own mesh (`alone`).
bool isReportingRank(bool alone) {
#if MI_WITH_MPI
  return alone || dist::MpiSession::worldRank() == 0;
#else
  return true;
#endif
}

void addResampleOptions(CLI::App& cmd, ResampleArgs& args) {
  addGridFlags(cmd, args.grid);
  cmd.add_option("--grid-shift", args.shift, "Move the grid origin by -SX,-SY,-SZ cells, each in [0,1)")
      ->expected(3)
      ->delimiter(',')
      ->check(unitFraction());
  cmd.add_option("--grid-anchor", args.anchor, "Make grid nodes pass through the world point X,Y,Z")
      ->expected(3)
      ->delimiter(',')
      ->check(finiteNumber());
  addFormatFlag(cmd, args.format);
  addAttributesFlag(cmd, args.attributes);
  cmd.add_option("--threads", args.threads, "Worker threads (default: every core)")->check(CLI::NonNegativeNumber);
  cmd.add_option("--slabs", args.slabs, "Slabs the grid is cut into along Z (default: planned from --max-ram)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--max-ram", args.max_ram,
                 "RAM budget of the whole process, e.g. 256M, 4G (default: half the available memory)");
  cmd.add_option("--tmp-dir", args.tmp_dir, "Directory for spill files (default: $TMPDIR or /tmp)");
  cmd.add_option("--inside", args.inside,
                 "Inside rule along grid lines: nonzero (default: overlapping sheets merge) or evenodd (ignores "
                 "face orientation, for inputs whose orientation cannot be trusted)");
  cmd.add_flag("--topology", args.topology,
               "Also report components, genus and defects of the input and the output (reads both whole "
               "into RAM after the run, outside --max-ram)");
  auto* faces = cmd.add_option("--target-faces", args.target_faces,
                               "Simplify the output to T triangles (within 5%, or fail saying why), keeping it closed "
                               "and manifold (output held in RAM)")
                    ->check(CLI::PositiveNumber);
  auto* ratio = cmd.add_option("--target-ratio", args.target_ratio,
                               "Simplify the output to R times MI's triangle count (0 < R <= 1), as --target-faces")
                    ->check(positiveFiniteNumber())
                    ->check(CLI::Range(0.0, 1.0));
  faces->excludes(ratio);
  cmd.add_option("--target-error", args.target_error,
                 "Simplify until the error would pass E bounding-box diagonals (e.g. 1e-3), alone or with a "
                 "face target (the first reached stops)")
      ->check(positiveFiniteNumber());
}

Status outputOptionsJson(const ResampleArgs& a, nlohmann::json& out) {
  GridOptions grid;
  MI_RETURN_IF_ERROR(gridOptions(a, grid));
  ooc::OutputFormat format;
  MI_RETURN_IF_ERROR(outputFormatFromFlag(a.format, a.output, format));
  InsideRule inside;
  if (!parseInsideRule(a.inside, inside))
    return invalidArgument("--inside must be nonzero or evenodd, not '" + a.inside + "'");
  AttributeSelection attributes;
  MI_RETURN_IF_ERROR(AttributeSelection::parse(a.attributes, attributes));
  // The kept properties come in the input's order whatever the order named.
  std::sort(attributes.names.begin(), attributes.names.end());
  // Named as the flags name them, in the order of the enums (grid.h, mesh_writer.h).
  constexpr const char* kSizing[] = {"cells", "cell-size", "resolution", "output-triangles", "from-input"};
  constexpr const char* kFormat[] = {"ply", "ply-ascii", "obj", "stl"};
  out = {
      {"grid_sizing", kSizing[int(grid.sizing)]},
      {"grid_value", grid.sizing == GridOptions::Sizing::kFromInput ? 0.0 : grid.value},
      {"grid_shift", {grid.shift.x, grid.shift.y, grid.shift.z}},
      {"grid_anchor", grid.anchor ? nlohmann::json{grid.anchor->x, grid.anchor->y, grid.anchor->z} : nlohmann::json()},
      {"format", kFormat[int(format)]},
      {"inside", insideRuleName(inside)},
      {"attributes", attributes.mode == AttributeSelection::Mode::kAll    ? nlohmann::json("all")
                     : attributes.mode == AttributeSelection::Mode::kNone ? nlohmann::json("none")
                                                                          : nlohmann::json(attributes.names)},
      {"target_faces", a.target_faces},
      {"topology", a.topology},
      {"mimesh_version", MIMESH_VERSION}};
  // Only when given, so that the records of earlier batches stay equal.
  if (a.target_ratio > 0) out["target_ratio"] = a.target_ratio;
  if (a.target_error > 0) out["target_error"] = a.target_error;
  return Status::ok();
}

void addResampleCommand(CLI::App& app, Outcome& outcome) {
  auto args = std::make_shared<ResampleArgs>();
  CLI::App* cmd = app.add_subcommand("resample", "Resample a triangle mesh into a watertight, manifold mesh");
  cmd->add_option("input", args->input, "Input mesh (PLY, OBJ, STL, OFF; .gz/.zst accepted)")->required();
  cmd->add_option("-o,--output", args->output, "Output mesh (.ply binary, .obj, .stl)")->required();
  addResampleOptions(*cmd, *args);
  cmd->add_option("--json", args->json, "Also write the run's figures to this JSON file");
  cmd->add_flag("-q,--quiet", args->quiet, "No summary and no progress line on stderr");
  cmd->add_flag("--progress", args->progress,
                "Progress on stderr even when it is not a terminal (a line per second; on a terminal the line "
                "is always drawn unless -q)");
  cmd->add_option("--lods", args->lods,
                  "Write K levels from one discretization: OUT, then OUT_lod1, OUT_lod2, ... (suffix before the "
                  "extension), level L on a grid 2^L times coarser per axis (within --max-ram)")
      ->check(CLI::Range(1, 8));
  cmd->add_option("--lod-level", args->lod_level,
                  "Write only level L of that pyramid, from its own discretization (to check a --lods run)")
      ->check(CLI::Range(0, 7));
  cmd->footer(
      "Grid: without --cells, --resolution or --cell-size the grid is chosen from the input so that the\n"
      "output has about a quarter of the input's triangles (at least 2,000, or the input's count when it\n"
      "has fewer; at most 1,000,000), from the surface area of a fixed sample of its triangles.\n"
      "\n"
      "Examples:\n"
      "  mimesh resample scan.ply -o scan_mi.ply --max-ram 256M\n"
      "      shrink a scan to about a quarter of its triangles (at most 1M) within 256 MiB of RAM\n"
      "  mimesh resample scan.ply -o scan_500k.ply --cells 500000 --target-faces 100000 --json run.json\n"
      "      resample on a 500k-cell grid, simplify to 100k triangles, and keep the figures");
  cmd->callback([args, &outcome] {
    installInterruptHandlers();
    outcome.status = runResample(*args);
  });
}

}  // namespace mi::cli
