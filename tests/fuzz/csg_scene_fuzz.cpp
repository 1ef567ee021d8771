// libFuzzer target: the CSG scene parser of `mimesh csg` (tools/mimesh/csg_scene.h) on
// arbitrary bytes, written to a scene file in a private folder (mesh nodes name files beside
// it). Contract (docs/fuzzing.md): load fails with kParseError, kIoError or kInvalidArgument
// whose message starts with the scene's path, never with an exception or a crash (nesting,
// huge or non-finite numbers, wrong types); a scene that loads and is bounded converts on a
// coarse grid into a closed mesh without a crash.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "csg_scene.h"
#include "mi/mesh_sink.h"
#include "mi/pipeline.h"

namespace {

const std::string& scenePath() {
  static const std::string path = [] {
    const std::string dir = "/tmp/mimesh-csg-fuzz-" + std::to_string(::getpid());
    ::mkdir(dir.c_str(), 0700);
    return dir + "/scene.json";
  }();
  return path;
}

void require(bool ok, const mi::Status& status) {
  if (ok) return;
  std::fprintf(stderr, "contract broken: %s\n", status.toString().c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FILE* f = std::fopen(scenePath().c_str(), "wb");
  if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) std::abort();
  using mi::StatusCode;
  mi::cli::CsgScene scene;
  const mi::Status loaded = mi::cli::CsgScene::load(scenePath(), mi::AttributeSelection{}, UINT64_MAX, scene);
  if (!loaded.isOk()) {
    const StatusCode c = loaded.code();
    require((c == StatusCode::kParseError || c == StatusCode::kIoError || c == StatusCode::kInvalidArgument) &&
                loaded.message().rfind(scenePath() + ": ", 0) == 0,
            loaded);
    return 0;
  }
  mi::Aabb bounds;
  if (!scene.bounds(bounds).isOk()) return 0;
  mi::GridSpec grid;
  if (!mi::makeGrid(bounds, mi::GridOptions{.sizing = mi::GridOptions::Sizing::kCells, .value = 4000}, grid).isOk())
    return 0;
  const mi::SlabPlan plan(grid, 2);
  mi::SlabSource* root = nullptr;
  if (!scene.build(grid, plan, nullptr, root).isOk()) return 0;
  mi::MemoryMeshSink sink;
  mi::ReconstructStats stats;
  mi::StageSeconds seconds;
  const mi::Status run = mi::reconstructSlabs(*root, grid, plan, sink, stats, seconds);
  require(run.isOk(), run);
  return 0;
}
