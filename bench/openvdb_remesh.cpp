// openvdb_remesh: the OpenVDB baseline of docs/benchmarks.md ("mimesh against OpenVDB").
//
//   openvdb_remesh IN OUT --voxel-size H [--origin X,Y,Z] [--half-width W] [--threads T]
//
// Reads IN with mimesh's reader, builds a narrow-band level set with
// openvdb::tools::meshToLevelSet at voxel size H, extracts the zero isosurface with
// openvdb::tools::volumeToMesh (adaptivity 0, quads split into two triangles), writes OUT as
// binary PLY with mimesh's writer and prints the wall time of each stage and the peak RSS as
// one JSON object on stdout. H is meant to be mimesh's cell size for the same input and
// --cells (the "grid.cell_size" of `mimesh resample --json`), and --origin its grid origin,
// so that OpenVDB's voxel centres fall on mimesh's grid nodes and both sample the same lattice.
// Besides the whole process's peak RSS ("peak_rss_bytes"; not /usr/bin/time's figure, see
// resetHighWaterMark), the JSON gives the peak reached while reading (mimesh's
// reader holds the file and a double-precision mesh) and the peak of the two OpenVDB stages
// alone, with the float input resident as OpenVDB needs it.
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mi/ooc/mesh_reader.h"
#include "mi/ooc/mesh_writer.h"
#include "mi/parallel.h"

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

uint64_t peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return uint64_t(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

// The peak RSS of the OpenVDB stages alone: Linux resets the high-water mark when "5" is
// written to clear_refs. That resets getrusage's ru_maxrss too (and what /usr/bin/time reports
// for this process), so the whole-process peak is the larger of the figures before and after.
bool resetHighWaterMark() {
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (!f) return false;
  const bool ok = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && ok;
}

uint64_t highWaterMarkBytes() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return 0;
  char line[256];
  unsigned long long kib = 0;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmHWM: %llu kB", &kib) == 1) break;
  std::fclose(f);
  return uint64_t(kib) * 1024;
}

struct Args {
  std::string input, output;
  double voxel_size = 0;
  std::vector<double> origin;
  float half_width = 3.0f;  // OpenVDB's default narrow band, in voxels
  int threads = 0;
};

// The whole run; returns the exit status. OpenVDB reports failures by exception, which stay
// inside this program (it is a bench tool, not part of the mimesh libraries).
int run(const Args& a) {
  const mi::ThreadLimit threads(a.threads);
  openvdb::initialize();

  auto start = Clock::now();
  mi::IndexedMesh mesh;
  if (const mi::Status s = mi::ooc::readMesh(a.input, mesh); !s.isOk()) {
    std::fprintf(stderr, "openvdb_remesh: %s\n", s.toString().c_str());
    return 1;
  }
  // OpenVDB takes float points; the double mesh is dropped before the level set is built so
  // the peak RSS holds one copy of the input, as OpenVDB's own readers would.
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  points.reserve(mesh.positions.size());
  triangles.reserve(mesh.triangles.size());
  for (const mi::Vec3d& p : mesh.positions) points.emplace_back(float(p.x), float(p.y), float(p.z));
  for (const mi::TriangleIndices& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  const size_t input_triangles = mesh.triangles.size();
  mesh = mi::IndexedMesh();
  const double read_seconds = secondsSince(start);
  const uint64_t read_peak_rss = peakRssBytes();
  const bool stages_peak_known = resetHighWaterMark();

  start = Clock::now();
  openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(a.voxel_size);
  if (!a.origin.empty()) transform->postTranslate(openvdb::Vec3d(a.origin[0], a.origin[1], a.origin[2]));
  openvdb::FloatGrid::Ptr grid =
      openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*transform, points, triangles, a.half_width);
  const double level_set_seconds = secondsSince(start);
  points = {};
  triangles = {};

  start = Clock::now();
  std::vector<openvdb::Vec3s> out_points;
  std::vector<openvdb::Vec3I> out_triangles;
  std::vector<openvdb::Vec4I> out_quads;
  openvdb::tools::volumeToMesh(*grid, out_points, out_triangles, out_quads, /*isovalue=*/0.0, /*adaptivity=*/0.0);
  const double to_mesh_seconds = secondsSince(start);
  const uint64_t active_voxels = grid->activeVoxelCount();
  const uint64_t stages_peak_rss = stages_peak_known ? highWaterMarkBytes() : 0;
  grid.reset();

  start = Clock::now();
  std::unique_ptr<mi::ooc::MeshFileWriter> writer;
  mi::Status s = mi::ooc::MeshFileWriter::open(a.output, mi::ooc::OutputFormat::kPlyBinary, writer);
  for (size_t i = 0; s.isOk() && i < out_points.size(); ++i)
    s = writer->addVertex({out_points[i].x(), out_points[i].y(), out_points[i].z()});
  for (size_t i = 0; s.isOk() && i < out_triangles.size(); ++i)
    s = writer->addTriangle(out_triangles[i][0], out_triangles[i][1], out_triangles[i][2]);
  for (size_t i = 0; s.isOk() && i < out_quads.size(); ++i) {
    const openvdb::Vec4I& q = out_quads[i];
    s = writer->addTriangle(q[0], q[1], q[2]);
    if (s.isOk()) s = writer->addTriangle(q[0], q[2], q[3]);
  }
  if (s.isOk()) s = writer->finish();
  if (!s.isOk()) {
    std::fprintf(stderr, "openvdb_remesh: %s\n", s.toString().c_str());
    return 1;
  }
  const double write_seconds = secondsSince(start);

  const nlohmann::json report = {
      {"input", a.input},
      {"output", a.output},
      {"input_triangles", input_triangles},
      {"voxel_size", a.voxel_size},
      {"half_width", a.half_width},
      {"active_voxels", active_voxels},
      {"output_vertices", out_points.size()},
      {"output_triangles", out_triangles.size() + 2 * out_quads.size()},
      {"output_quads", out_quads.size()},
      {"seconds",
       {{"read", read_seconds},
        {"mesh_to_level_set", level_set_seconds},
        {"volume_to_mesh", to_mesh_seconds},
        {"write", write_seconds}}},
      {"peak_rss_bytes", std::max(read_peak_rss, peakRssBytes())},
      {"peak_rss_after_read_bytes", read_peak_rss},
      {"peak_rss_openvdb_stages_bytes", stages_peak_rss},
  };
  std::printf("%s\n", report.dump(2).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app("OpenVDB meshToLevelSet + volumeToMesh, timed (the baseline of docs/benchmarks.md)");
  app.add_option("input", a.input, "Input mesh (any format mimesh reads)")->required();
  app.add_option("output", a.output, "Output binary PLY")->required();
  app.add_option("--voxel-size", a.voxel_size, "Voxel size (world units): mimesh's cell size")
      ->required()
      ->check(CLI::PositiveNumber);
  app.add_option("--origin", a.origin, "World position of voxel (0,0,0): mimesh's grid origin")
      ->expected(3)
      ->delimiter(',');
  app.add_option("--half-width", a.half_width, "Narrow-band half width in voxels (default 3)")
      ->check(CLI::PositiveNumber);
  app.add_option("--threads", a.threads, "Worker threads (default: every core)")->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    return run(a);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "openvdb_remesh: %s: %s\n", a.input.c_str(), e.what());
    return 1;
  }
}
