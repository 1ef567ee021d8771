// Resamples a mesh file into another under a RAM budget, with a progress line:
//   resample_file IN OUT [MAX_RAM_MIB]
#include <cstdio>
#include <cstdlib>

#include "mi/mimesh.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s IN OUT [MAX_RAM_MIB]\n", argv[0]);
    return 2;
  }
  mi::ResampleOptions options;
  options.cells = 200000;
  options.max_ram_bytes = (argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 64) << 20;
  options.progress = [](const mi::Progress& p) {
    if (p.fraction >= 0) std::fprintf(stderr, "\r%-12s %3.0f%%", p.stage, 100 * p.fraction);
  };
  mi::ResampleReport report;
  const mi::Status status = mi::resampleFile(argv[1], argv[2], options, &report);
  std::fprintf(stderr, "\n");
  if (!status) {
    std::fprintf(stderr, "%s\n", status.toString().c_str());
    return 1;
  }
  std::printf("%s: %llu triangles -> %s: %llu triangles on %d x %d x %d cells, %llu bytes spilled\n", argv[1],
              (unsigned long long)report.input_triangles, argv[2], (unsigned long long)report.output_triangles,
              report.cells[0], report.cells[1], report.cells[2], (unsigned long long)report.spilled_bytes);
  return 0;
}
