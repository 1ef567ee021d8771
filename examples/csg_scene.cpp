// A CSG scene from code: a bracket (a plate with a boss, a through-hole and a fillet-like torus
// cut), meshed into one closed, manifold mesh whose vertices lie on the primitives.
//   csg_scene OUT
#include <cstdio>

#include "mi/mimesh.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT\n", argv[0]);
    return 2;
  }
  using mi::Solid;
  const Solid plate = Solid::box({-2, -1, 0}, {2, 1, 0.4});
  const Solid boss = Solid::cylinder(0.7, 1.2).translated({1, 0, 0.6});
  const Solid hole = Solid::cylinder(0.35, 3).translated({1, 0, 0.5});
  const Solid slot = Solid::box({-1.6, -0.2, -1}, {-0.4, 0.2, 1});
  const Solid groove = Solid::torus(0.7, 0.12).translated({1, 0, 1.2});
  // A gyroid lattice through the left half of the plate, bounded by intersecting it with a box.
  const Solid lattice = Solid::implicit("sin(6*x)*cos(6*y) + sin(6*y)*cos(6*z) + sin(6*z)*cos(6*x) + 0.6") &
                        Solid::box({-2, -1, 0}, {-0.2, 1, 0.4});
  const Solid bracket = ((plate | boss) - hole - slot - groove) - lattice;

  mi::ResampleOptions options;
  options.resolution = 160;
  mi::Mesh out;
  mi::ResampleReport report;
  mi::Status status = mi::meshSolid(bracket, options, out, &report);
  if (status) status = mi::writeMesh(argv[1], mi::meshRef(out));
  if (!status) {
    std::fprintf(stderr, "%s\n", status.toString().c_str());
    return 1;
  }
  std::printf("bracket: %zu vertices, %zu triangles on %d x %d x %d cells -> %s\n", out.vertexCount(),
              out.triangleCount(), report.cells[0], report.cells[1], report.cells[2], argv[1]);
  return 0;
}
