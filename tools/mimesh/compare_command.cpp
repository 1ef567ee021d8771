// `mimesh compare A B`: Metro-style distances between two meshes (mesh_compare.h).
#include <tbb/task_arena.h>

#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "mi/mesh_compare.h"
#include "mi/ooc/budgeted_read.h"
#include "mi/ooc/file_io.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/run_planner.h"
#include "mi/parallel.h"
#include "run_report.h"

namespace mi::cli {

namespace {

struct CompareArgs {
  std::string a, b, json, max_ram;
  uint64_t samples = 1'000'000;
  double cell_size = 0;
  int threads = 0;
  bool quiet = false;
};

nlohmann::json statsJson(const DistanceStats& s, const MeshComparison& c) {
  nlohmann::json j = {
      {"mean", s.mean},
      {"rms", s.rms},
      {"max", s.max},
      {"face_samples", s.face_samples},
      {"feature_samples", s.feature_samples},
      {"bbox_fraction",
       {{"mean", s.mean / c.bbox_diagonal}, {"rms", s.rms / c.bbox_diagonal}, {"max", s.max / c.bbox_diagonal}}}};
  if (c.cell_diagonal)
    j["cell_diagonals"] = {
        {"mean", s.mean / *c.cell_diagonal}, {"rms", s.rms / *c.cell_diagonal}, {"max", s.max / *c.cell_diagonal}};
  return j;
}

Status runCompare(const CompareArgs& args) {
  const ThreadLimit threads(args.threads);
  CompareOptions options;
  options.samples = args.samples;
  options.cell_size = args.cell_size;
  uint64_t limit = 0;
  MI_RETURN_IF_ERROR(ooc::ramLimitFromFlag(args.max_ram, limit));
  const uint64_t process = ooc::estimateProcessBytes(tbb::this_task_arena::max_concurrency());
  // The first mesh's refusal does not know the second yet: it counts it as the first's like per
  // byte of file, so that the budget it names holds both and their comparison.
  const uint64_t first_bytes = ooc::fileBytes(args.a);
  const double second_per_first = first_bytes > 0 ? double(ooc::fileBytes(args.b)) / double(first_bytes) : 1;
  IndexedMesh a, b;
  MI_RETURN_IF_ERROR(ooc::readMeshWithinBudget(
      args.a, limit, process,
      [&](uint64_t vertices, uint64_t triangles) {
        const double both = 1 + second_per_first;
        return uint64_t(double(ooc::meshBytes(vertices, triangles)) * second_per_first) +
               compareMeshesWorkingBytes(uint64_t(double(vertices) * both), uint64_t(double(triangles) * both),
                                         options);
      },
      a));
  MI_RETURN_IF_ERROR(ooc::readMeshWithinBudget(
      args.b, limit, process + ooc::heldMeshBytes(a),
      [&](uint64_t vertices, uint64_t triangles) {
        return compareMeshesWorkingBytes(a.positions.size() + vertices, a.triangles.size() + triangles, options);
      },
      b));
  MeshComparison c;
  MI_RETURN_IF_ERROR(compareMeshes(a, b, options, c));

  nlohmann::json report = {{"a", args.a},
                           {"b", args.b},
                           {"a_triangles", a.triangles.size()},
                           {"b_triangles", b.triangles.size()},
                           {"a_area", c.area_a},
                           {"b_area", c.area_b},
                           {"bbox_diagonal", c.bbox_diagonal},
                           {"a_to_b", statsJson(c.a_to_b, c)},
                           {"b_to_a", statsJson(c.b_to_a, c)},
                           {"symmetric", statsJson(c.symmetric, c)}};
  if (c.cell_diagonal) {
    report["cell_size"] = args.cell_size;
    report["cell_diagonal"] = *c.cell_diagonal;
  }
  if (!args.json.empty()) MI_RETURN_IF_ERROR(writeJsonFile(args.json, report));
  // With --json -, standard output holds the report alone.
  if (!args.quiet && args.json != "-") {
    std::printf("mimesh compare %s (%zu triangles) <-> %s (%zu triangles)\n", args.a.c_str(), a.triangles.size(),
                args.b.c_str(), b.triangles.size());
    std::printf("  bbox diagonal %.6g%s\n", c.bbox_diagonal,
                c.cell_diagonal ? (", cell diagonal " + std::to_string(*c.cell_diagonal)).c_str() : "");
    const char* names[3] = {"A -> B", "B -> A", "symmetric"};
    const DistanceStats* all[3] = {&c.a_to_b, &c.b_to_a, &c.symmetric};
    for (int i = 0; i < 3; ++i) {
      const DistanceStats& s = *all[i];
      std::printf("  %-10s mean %.6g  rms %.6g  max %.6g  (max %.3g of bbox diagonal", names[i], s.mean, s.rms, s.max,
                  s.max / c.bbox_diagonal);
      if (c.cell_diagonal)
        std::printf(", mean %.3g max %.3g cell diagonals", s.mean / *c.cell_diagonal, s.max / *c.cell_diagonal);
      std::printf(")\n");
    }
  }
  return Status::ok();
}

}  // namespace

void addCompareCommand(CLI::App& app, Outcome& outcome) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand("compare", "Metro-style distances between two meshes (mean, RMS, max, both ways)");
  cmd->add_option("a", args->a, "First mesh (the reference for relative figures: any readable format)")->required();
  cmd->add_option("b", args->b, "Second mesh")->required();
  // 24 bytes a sample and surface: the bound keeps the samples of both surfaces within 5 GB.
  cmd->add_option("--samples", args->samples,
                  "Area-weighted samples per surface, plus vertices and edges (default 1000000)")
      ->check(CLI::Range(uint64_t(1), uint64_t(100'000'000)));
  cmd->add_option("--cell-size", args->cell_size, "Also give errors in diagonals of cells of this size")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-ram", args->max_ram,
                  "RAM budget of the whole process, e.g. 256M, 4G (default: half the available memory): meshes "
                  "whose reads and comparison would take more are refused before the comparison, naming a budget "
                  "that would do");
  cmd->add_option("--threads", args->threads, "Worker threads (default: every core)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--json", args->json, "Also write the figures to this JSON file");
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing on stdout");
  cmd->callback([args, &outcome] { outcome.status = runCompare(*args); });
}

}  // namespace mi::cli
