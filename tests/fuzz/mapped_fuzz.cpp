// libFuzzer target: the mapped reader (MappedMesh: binary PLY and STL read in place) on
// arbitrary bytes, written to a file since the reader maps a path. Contract (docs/fuzzing.md):
// open fails only with kUnsupported, kParseError or kIoError, its message starting with the
// path; after a successful open every face decodes, and a bad face shows as a kParseError of
// status() naming the path, never as a crash or a read outside the mapping.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "mi/ooc/mapped_mesh.h"

namespace {

const std::string& inputPath() {
  static const std::string path = "/tmp/mimesh-mapped-fuzz-" + std::to_string(::getpid()) + ".bin";
  return path;
}

void require(bool ok, const mi::Status& status) {
  if (ok) return;
  std::fprintf(stderr, "contract broken: %s\n", status.toString().c_str());
  std::abort();
}

bool named(const mi::Status& status) { return status.message().rfind(inputPath() + ": ", 0) == 0; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FILE* f = std::fopen(inputPath().c_str(), "wb");
  if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) std::abort();
  std::unique_ptr<mi::ooc::MappedMesh> mesh;
  const mi::Status opened = mi::ooc::MappedMesh::open(inputPath(), mesh);
  if (!opened.isOk()) {
    using mi::StatusCode;
    const StatusCode c = opened.code();
    require(
        (c == StatusCode::kUnsupported || c == StatusCode::kParseError || c == StatusCode::kIoError) && named(opened),
        opened);
    return 0;
  }
  (void)mesh->knownBounds();
  constexpr size_t kBatch = 64;
  std::vector<mi::Triangle> triangles(kBatch);
  for (size_t first = 0; first < mesh->triangleCount(); first += kBatch) {
    const size_t n = std::min(kBatch, mesh->triangleCount() - first);
    mesh->triangles(first, n, triangles.data());
  }
  if (mesh->isPly()) {
    for (size_t f = 0; f < mesh->triangleCount(); ++f) {
      uint32_t v[3];
      if (mesh->corners(f, v)) (void)mesh->position(v[0]);
    }
  }
  const mi::Status status = mesh->status();
  require(status.isOk() || (status.code() == mi::StatusCode::kParseError && named(status)), status);
  return 0;
}
