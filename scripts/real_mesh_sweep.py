#!/usr/bin/env python3
"""Resamples every mesh of a folder at one cell count and prints a markdown table: input
topology, output topology (mimesh check), non-canonical cells / hole loops / open edges, and
the largest distances both ways in cell diagonals (mimesh compare). For docs/defects.md:

  scripts/real_mesh_sweep.py build/tools/mimesh/mimesh ../shared/data/meshes 1000000 > sweep.md
"""
import json
import pathlib
import subprocess
import sys
import tempfile


def run_json(args, out_json):
    result = subprocess.run(args + ["--json", out_json], capture_output=True, text=True)
    if result.returncode not in (0, 1):  # check exits 1 on a defective mesh
        raise RuntimeError(f"{' '.join(args)}: {result.stderr.strip()}")
    return json.loads(pathlib.Path(out_json).read_text())


def topology(check):
    state = "closed" if check["closed"] and check["manifold"] and check["oriented"] else "DEFECTIVE"
    return (f"{state} c={check['components']} g={check['genus']} bd={check['boundary_edges']} "
            f"nm={check['nonmanifold_edges']}/{check['nonmanifold_vertices']}")


def main():
    mimesh, folder, cells = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3]
    print("| mesh | input | output | non-canonical cells / loops / open edges | out->in / in->out (cell diag.) |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        out, js = f"{tmp}/out.ply", f"{tmp}/run.json"
        for path in sorted(folder.glob("*.ply")):
            run = run_json([mimesh, "resample", str(path), "-o", out, "--cells", cells, "-q"], js)
            source = run_json([mimesh, "check", str(path)], js)
            result = run_json([mimesh, "check", out], js)
            holes = f"{run['cells']['noncanonical']} / {run['holes']['loops']} / {run['holes']['open_edges']}"
            if run["output_triangles"] == 0:
                print(f"| {path.stem} | {topology(source)} | empty | {holes} | — |")
                continue
            cmp = run_json([mimesh, "compare", str(path), out, "--samples", "200000",
                            "--cell-size", str(run["grid"]["cell_size"]), "-q"], js)
            distance = (f"{cmp['b_to_a']['cell_diagonals']['max']:.2f} / "
                        f"{cmp['a_to_b']['cell_diagonals']['max']:.2f}")
            print(f"| {path.stem} | {topology(source)} | {topology(result)} | {holes} | {distance} |", flush=True)


if __name__ == "__main__":
    main()
