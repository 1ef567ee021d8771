#!/usr/bin/env python3
"""Makes the README's pictures (docs/figures/*.png) from mimesh's own outputs.

    python3 scripts/render_figures.py [--build build] [--out docs/figures]

Runs the mimesh command line of the build on a raw scan with holes (the zippered Stanford bunny
from $MIMESH_MESHES), on the bundled sample and on the CSG example scene, then draws input and
outputs side by side with matplotlib: an orthographic painter's-algorithm rasterizer, faces lit
by a headlight, back faces drawn in red under the front faces, so that they show through holes.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rotation(yaw, pitch):
    """World -> view: turn by yaw about the up axis (y), then tilt by pitch about x."""
    cy, sy = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
    cp, sp = np.cos(np.radians(pitch)), np.sin(np.radians(pitch))
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    return rx @ ry


def draw(ax, vertices, faces, view, title):
    v = (np.asarray(vertices, dtype=np.float64) - np.mean(vertices, axis=0)) @ view.T
    tri = v[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normals, axis=1)
    keep = length > 0
    tri, normals = tri[keep], normals[keep] / length[keep, None]
    facing = normals[:, 2]  # the viewer looks down -z: front faces have n_z > 0
    # Back faces first, then front faces, each far to near: on a closed surface the front faces
    # cover every back face, so red shows only through real holes.
    order = np.lexsort((tri[:, :, 2].mean(axis=1), facing > 0))
    light = 0.25 + 0.75 * np.abs(facing)
    front = np.array([0.78, 0.80, 0.84])
    back = np.array([0.85, 0.25, 0.22])
    colors = np.where((facing > 0)[:, None], front, back) * light[:, None]
    ax.add_collection(PolyCollection(tri[order, :, :2], facecolors=colors[order], edgecolors="none",
                                     antialiased=False))
    lo, hi = v[:, :2].min(axis=0), v[:, :2].max(axis=0)
    pad = 0.04 * (hi - lo).max()
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(f"{title}\n{len(faces):,} triangles", fontsize=9)


def panel(path, items, view, width=3.0):
    fig, axes = plt.subplots(1, len(items), figsize=(width * len(items), width * 1.05))
    for ax, (mesh, title) in zip(np.atleast_1d(axes), items):
        draw(ax, mesh[0], mesh[1], view, title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    print(f"wrote {path} ({os.path.getsize(path) // 1024} KiB)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "figures"))
    args = parser.parse_args()
    sys.path.insert(0, os.path.join(args.build, "python"))
    import mimesh

    cli = os.path.join(args.build, "tools", "mimesh", "mimesh")
    meshes = os.environ.get("MIMESH_MESHES", os.path.join(ROOT, "..", "shared", "data", "meshes"))
    scan = os.path.join(meshes, "stanford_bunny_zipper.ply")
    if not os.path.exists(scan):
        sys.exit(f"render_figures: {scan} is missing (set MIMESH_MESHES)")
    os.makedirs(args.out, exist_ok=True)

    with tempfile.TemporaryDirectory() as tmp:
        def run(*argv):
            subprocess.run([cli, *argv, "-q"], check=True)

        def out(name):
            return os.path.join(tmp, name)

        # A raw scan with holes in its base, resampled at two grids: closed, holes gone.
        run("resample", scan, "-o", out("coarse.ply"), "--resolution", "40")
        run("resample", scan, "-o", out("fine.ply"), "--resolution", "160")
        from_below = rotation(-30, -35)
        panel(os.path.join(args.out, "scan_resampled.png"),
              [(mimesh.read_mesh(scan), "raw scan (holes in red)"),
               (mimesh.read_mesh(out("fine.ply")), "mimesh, 160 cells across"),
               (mimesh.read_mesh(out("coarse.ply")), "mimesh, 40 cells across")], from_below)

        # A LOD pyramid from one discretization.
        sample = os.path.join(ROOT, "docs", "examples", "bunny.ply")
        run("resample", sample, "-o", out("lod.ply"), "--resolution", "128", "--lods", "4")
        panel(os.path.join(args.out, "lod_pyramid.png"),
              [(mimesh.read_mesh(out("lod.ply" if level == 0 else f"lod_lod{level}.ply")),
                f"level {level}: {128 >> level} cells across") for level in range(4)],
              rotation(20, 10), width=2.4)

        # A CSG scene: primitives, an implicit gyroid and booleans.
        scene = os.path.join(ROOT, "docs", "examples", "csg_bracket.json")
        run("csg", scene, "-o", out("csg.ply"), "--resolution", "200")
        panel(os.path.join(args.out, "csg_bracket.png"),
              [(mimesh.read_mesh(out("csg.ply")), "mimesh csg docs/examples/csg_bracket.json")],
              rotation(30, 25), width=4.5)


if __name__ == "__main__":
    main()
