// Shared body of the reader fuzz targets: parse the bytes with one format's parser and check
// the contract every reader promises (docs/fuzzing.md): a failure is a parse error (or an
// unsupported variant) whose message starts with the file name; a success indexes only
// existing vertices.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "mi/status.h"
#include "mi/types.h"
#include "reader_detail.h"

namespace mi::fuzz {

template <class Parse>
int checkReader(const uint8_t* data, size_t size, Parse&& parse) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  IndexedMesh mesh;
  ooc::ReadReport report;
  const Status status = parse("fuzz.input", bytes, mesh, report);
  if (!status.isOk()) {
    const bool located = status.message().rfind("fuzz.input: ", 0) == 0;
    const bool expected = status.code() == StatusCode::kParseError || status.code() == StatusCode::kUnsupported;
    if (!expected || !located) {
      std::fprintf(stderr, "contract broken: %s\n", status.toString().c_str());
      std::abort();
    }
    return 0;
  }
  for (const TriangleIndices& t : mesh.triangles)
    for (uint32_t v : t)
      if (v >= mesh.positions.size()) std::abort();
  return 0;
}

}  // namespace mi::fuzz
