// `mimesh check MESH`: topology report with an exit status for scripts: 0 when the mesh is
// closed, manifold and oriented (and, with --self-intersections, free of them), 1 otherwise,
// 2 on bad usage or an unreadable file.
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "mi/mesh_topology.h"
#include "mi/ooc/budgeted_read.h"
#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/ram_budget.h"
#include "mi/ooc/run_planner.h"
#include "mi/parallel.h"
#include "mi/self_intersection.h"
#include "run_report.h"

namespace mi::cli {

namespace {

struct CheckArgs {
  std::string input, json, max_ram;
  std::string self_intersections;  // empty, "position" or "strict"
  int threads = 0;
  bool quiet = false;
};

// Returns a failure only for unreadable input or an unwritable report; a defective mesh is a
// successful check that sets the exit status to 1.
Status runCheck(const CheckArgs& args, bool& sound) {
  const ThreadLimit threads(args.threads);
  uint64_t limit = 0;
  MI_RETURN_IF_ERROR(ooc::ramLimitFromFlag(args.max_ram, limit));
  // The topology pass and the self-intersection search run one after the other.
  const bool self_intersections = !args.self_intersections.empty();
  const ooc::WorkAfterRead analysis = [&](uint64_t vertices, uint64_t triangles) {
    return std::max(analyzeTopologyWorkingBytes(vertices, triangles),
                    self_intersections ? findSelfIntersectionsWorkingBytes(vertices, triangles) : 0);
  };
  IndexedMesh mesh;
  MI_RETURN_IF_ERROR(ooc::readMeshWithinBudget(
      args.input, limit, ooc::estimateProcessBytes(tbb::this_task_arena::max_concurrency()), analysis, mesh));
  const TopologyReport t = analyzeTopology(mesh);
  nlohmann::json report = topologyJson(t);
  report["input"] = args.input;
  uint64_t first_zero_area = 0;
  const uint64_t zero_area = countZeroAreaTriangles(mesh, &first_zero_area);
  report["zero_area_triangles"] = zero_area;
  // A face of repeated vertices or of no area is a defect: it has no normal, and the rest of
  // the report counts the mesh without it.
  sound = t.closed && t.manifold && t.oriented && t.degenerate_triangles == 0 && zero_area == 0;
  if (t.closed && t.oriented) report["volume"] = enclosedVolume(mesh);
  SelfIntersectionReport si;
  const bool strict = args.self_intersections == "strict";
  if (!args.self_intersections.empty()) {
    si = findSelfIntersections(mesh, strict ? VertexSharing::kIndex : VertexSharing::kIndexOrPosition);
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& [i, j] : si.listed) pairs.push_back({i, j});
    report["self_intersections"] = {{"rule", strict ? "strict" : "position"},
                                    {"pairs", si.pairs},
                                    {"triangles", si.triangles},
                                    {"first_pairs", pairs}};
    if (strict) report["self_intersections"]["coincident_vertices"] = si.coincident_vertices;
    sound = sound && si.pairs == 0 && si.coincident_vertices == 0;
  }
  report["sound"] = sound;
  if (!args.json.empty()) MI_RETURN_IF_ERROR(writeJsonFile(args.json, report));
  // With --json -, standard output holds the report alone.
  if (!args.quiet && args.json != "-") {
    std::printf("mimesh check %s: %s\n", args.input.c_str(),
                sound ? "closed, manifold, oriented, no degenerate face" : "DEFECTIVE");
    std::printf(
        "  %llu vertices, %llu triangles (%llu degenerate: a vertex repeated; %llu of zero area: corners "
        "collinear or coincident%s), %llu edges, %llu component(s)\n",
        (unsigned long long)t.vertices, (unsigned long long)t.triangles, (unsigned long long)t.degenerate_triangles,
        (unsigned long long)zero_area,
        zero_area ? (", the first is triangle " + std::to_string(first_zero_area)).c_str() : "",
        (unsigned long long)t.edges, (unsigned long long)t.components);
    std::printf(
        "  boundary edges %llu in %llu loop(s), non-manifold edges %llu, non-manifold vertices %llu, "
        "misoriented edges %llu\n",
        (unsigned long long)t.boundary_edges, (unsigned long long)t.boundary_loops,
        (unsigned long long)t.nonmanifold_edges, (unsigned long long)t.nonmanifold_vertices,
        (unsigned long long)t.misoriented_edges);
    std::printf("  Euler characteristic %lld, genus %s\n", (long long)t.euler,
                t.genus >= 0 ? std::to_string(t.genus).c_str() : "undefined (not closed, manifold and oriented)");
    if (!args.self_intersections.empty())
      std::printf("  self-intersections (%s): %llu pair(s) over %llu triangle(s)%s\n", strict ? "strict" : "position",
                  (unsigned long long)si.pairs, (unsigned long long)si.triangles,
                  strict ? (", " + std::to_string(si.coincident_vertices) + " coincident vertices").c_str() : "");
  }
  return Status::ok();
}

}  // namespace

void addCheckCommand(CLI::App& app, Outcome& outcome) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = app.add_subcommand(
      "check", "Topology of a mesh; exit 0 when closed, manifold and oriented, 1 when not, 2 on error");
  cmd->add_option("mesh", args->input, "Mesh to check (any readable format)")->required();
  cmd->add_option("--json", args->json, "Also write the report to this JSON file");
  cmd->add_flag("--self-intersections{position}", args->self_intersections,
                "Also look for triangles that meet without sharing a vertex (a defect too): by index or "
                "position (default), or =strict: by index only (CGAL's rule), and no two vertices at one position")
      ->check(CLI::IsMember({"position", "strict"}));
  cmd->add_option("--max-ram", args->max_ram,
                  "RAM budget of the whole process, e.g. 256M, 4G (default: half the available memory): a mesh "
                  "whose read and analysis would take more is refused before the analysis, naming a budget that "
                  "would do");
  cmd->add_option("--threads", args->threads, "Worker threads (default: every core)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing on stdout");
  cmd->callback([args, &outcome] {
    bool sound = false;
    outcome.status = runCheck(*args, sound);
    // An unreadable file is a usage error for scripts (2), like a bad option: 1 means defective.
    outcome.usage_failure = true;
    outcome.found_defects = outcome.status.isOk() && !sound;
  });
}

}  // namespace mi::cli
