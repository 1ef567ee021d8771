#include "run_result.h"

#include <fmt/format.h>

namespace mi::cli {

Status checkRunFiles(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
  for (size_t o = 0; o < outputs.size(); ++o) {
    for (const std::string& input : inputs) MI_RETURN_IF_ERROR(ooc::refuseSameFile(outputs[o], input, "input"));
    for (size_t p = 0; p < o; ++p) MI_RETURN_IF_ERROR(ooc::refuseSameFile(outputs[o], outputs[p], "output"));
  }
  return Status::ok();
}

Status commitResult(const std::vector<ooc::MeshFileWriter*>& meshes, ooc::OutputFile* report) {
  if (report) MI_RETURN_IF_ERROR(report->commit());
  for (size_t i = 0; i < meshes.size(); ++i) {
    const Status committed = meshes[i]->commit();
    if (committed.isOk()) continue;
    for (size_t j = 0; j < i; ++j) meshes[j]->removeCommitted();
    if (report) report->removeCommitted();
    return committed;
  }
  return Status::ok();
}

Status refuseEmptyOutput(const std::string& input, const GridSpec& grid, uint64_t triangles, int level) {
  if (triangles > 0) return Status::ok();
  return {
      StatusCode::kUnsupported,
      fmt::format("{}: the {} is empty on a grid of {} x {} x {} cells (cell size {:g}), too coarse for this "
                  "surface: use a finer grid (--cells, --resolution, --cell-size){}",
                  input, level >= 0 ? fmt::format("output of level {}", level) : std::string("output"), grid.cells(0),
                  grid.cells(1), grid.cells(2), grid.cell_size, level > 0 ? " or fewer --lods" : "")};
}

std::optional<uint64_t> outputBytes(const ooc::MeshFileWriter& writer) {
  if (writer.inPlace()) return std::nullopt;
  return writer.fileBytes();
}

}  // namespace mi::cli
