#!/usr/bin/env python3
"""Plot error against output size from the JSON reports of scripts/quality_report.sh.

usage: plot_quality.py REPORT_DIR OUT.png
Prints the same figures as a Markdown table on stdout (for docs/quality.md).
"""
import glob
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(report_dir):
    rows = []
    for path in sorted(glob.glob(os.path.join(report_dir, "*.compare.json"))):
        stem = path[: -len(".compare.json")]
        name, res = os.path.basename(stem).rsplit("_r", 1)
        with open(path) as f:
            compare = json.load(f)
        with open(stem + ".resample.json") as f:
            resample = json.load(f)
        with open(stem + ".check.json") as f:
            check = json.load(f)
        sym = compare["symmetric"]["cell_diagonals"]
        rows.append({
            "mesh": name,
            "resolution": int(res),
            "input_triangles": resample["input_triangles"],
            "output_triangles": resample["output_triangles"],
            "mean": sym["mean"],
            "rms": sym["rms"],
            "max": sym["max"],
            "in_to_out_max": compare["a_to_b"]["cell_diagonals"]["max"],
            "out_to_in_max": compare["b_to_a"]["cell_diagonals"]["max"],
            "mean_bbox": compare["symmetric"]["bbox_fraction"]["mean"],
            "sound": check["sound"],
            "seconds": sum(resample["seconds"].values()),
        })
    return rows


def main():
    report_dir, png = sys.argv[1], sys.argv[2]
    rows = load(report_dir)
    fig, ax = plt.subplots(figsize=(8, 5))
    for mesh in sorted({r["mesh"] for r in rows}):
        pts = sorted((r for r in rows if r["mesh"] == mesh), key=lambda r: r["output_triangles"])
        x = [r["output_triangles"] for r in pts]
        line, = ax.plot(x, [r["max"] for r in pts], "o-", label=f"{mesh} max")
        ax.plot(x, [r["mean"] for r in pts], "s--", color=line.get_color(), label=f"{mesh} mean")
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("output triangles")
    ax.set_ylabel("symmetric distance to the input (cell diagonals)")
    ax.set_title("mimesh resample --resolution 64..512: error vs output size")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print("| mesh | input tris | resolution | output tris | mean (cell diag) | RMS | max | max in->out | max out->in | mean / bbox diag | closed+manifold+oriented |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|:-:|")
    for r in sorted(rows, key=lambda r: (r["mesh"], r["resolution"])):
        print(f"| {r['mesh']} | {r['input_triangles']} | {r['resolution']} | {r['output_triangles']} | {r['mean']:.4f} | "
              f"{r['rms']:.4f} | {r['max']:.3f} | {r['in_to_out_max']:.3f} | {r['out_to_in_max']:.3f} | "
              f"{r['mean_bbox']:.2e} | {'yes' if r['sound'] else 'NO'} |")


if __name__ == "__main__":
    main()
