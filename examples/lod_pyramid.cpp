// A level-of-detail pyramid from one discretization: OUT_lod0.ply, OUT_lod1.ply, ... each on a
// grid twice as coarse as the one before.
//   lod_pyramid IN OUT_PREFIX [LEVELS]
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "mi/mimesh.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s IN OUT_PREFIX [LEVELS]\n", argv[0]);
    return 2;
  }
  const int levels = argc > 3 ? std::atoi(argv[3]) : 4;
  mi::Mesh input;
  mi::Status status = mi::readMesh(argv[1], input);
  if (!status) {
    std::fprintf(stderr, "%s\n", status.toString().c_str());
    return 1;
  }
  mi::ResampleOptions options;
  options.resolution = 128;  // level 0; level L has 128 / 2^L cells along the longest axis
  std::vector<mi::Mesh> pyramid;
  status = mi::resampleLods(mi::meshRef(input), levels, options, pyramid);
  for (size_t level = 0; status && level < pyramid.size(); ++level) {
    const std::string path = std::string(argv[2]) + "_lod" + std::to_string(level) + ".ply";
    status = mi::writeMesh(path, mi::meshRef(pyramid[level]));
    std::printf("level %zu: %zu triangles -> %s\n", level, pyramid[level].triangleCount(), path.c_str());
  }
  if (!status) {
    std::fprintf(stderr, "%s\n", status.toString().c_str());
    return 1;
  }
  return 0;
}
