#!/usr/bin/env python3
"""Table 1's figure: interpolation multiplies per component per sample against z sampling.

Runs `vpsim-table1 SCENE --sweep` (docs/exploration.md, "Table 1") and plots its shear-image
order sweep (the chip's own counters: one line per image size against z sampling) with the
shear-warp and full image order figures it counts on the same scene, and the paper's 3, 4
and 7 as references.

    build/pyvenv/bin/python scripts/table1_plot.py [--scene testbench/regress/neghip/scene.yaml]
                                                   [-o docs/figures/table1.png]
"""
import argparse
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NUMBER = re.compile(r"^([0-9.]+)")


def rows(lines, header_start):
    """The body rows (lists of cells) of the markdown table whose header starts so."""
    out, inside = [], False
    for line in lines:
        if line.startswith(header_start):
            inside, out = True, []
            continue
        if inside:
            if not line.startswith("|"):
                if out:
                    return out
                continue
            if line.startswith("|---"):
                continue
            out.append([c.strip() for c in line.strip().strip("|").split("|")])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=os.path.join(ROOT, "testbench/regress/neghip/scene.yaml"))
    ap.add_argument("--table1", default=os.path.join(ROOT, "build", "vpsim-table1"))
    ap.add_argument("-o", "--out", default=os.path.join(ROOT, "docs", "figures", "table1.png"))
    a = ap.parse_args()
    r = subprocess.run([a.table1, a.scene, "--sweep"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"table1_plot: {a.table1} failed: {r.stderr.strip()}")
    lines = r.stdout.splitlines()
    sweep = rows(lines, "| image | z_sampling")
    header = next(line for line in lines if line.startswith("| image | z_sampling"))
    zs = [float(c.split()[-1]) for c in header.strip().strip("|").split("|")[1:]]
    main_rows = rows(lines, "| scene | method")
    fixed = {}
    for cells in main_rows:
        for key in ("shear-warp", "full image order"):
            if cells[1].startswith(key):
                fixed[key] = float(NUMBER.match(cells[3]).group(1))
    if not sweep or len(fixed) != 2:
        sys.exit("table1_plot: vpsim-table1's output has no sweep table or no shear-warp and "
                 "full image order rows")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for cells in sweep:
        pts = [(z, float(NUMBER.match(c).group(1))) for z, c in zip(zs, cells[1:])
               if NUMBER.match(c)]
        if pts:
            ax.plot(*zip(*pts), marker="o", label=f"shear-image order (chip), {cells[0]}")
    ax.axhline(fixed["shear-warp"], color="tab:gray", ls="--",
               label=f"shear-warp (counted) {fixed['shear-warp']:g}")
    ax.axhline(fixed["full image order"], color="black", ls="--",
               label=f"full image order (counted) {fixed['full image order']:g}")
    ax.axhline(4, color="tab:red", ls=":", label="paper: shear-image order 4")
    ax.set_xlabel("z sampling (samples per voxel slice)")
    ax.set_ylabel("multiplies per component per sample")
    ax.set_ylim(0, 8)
    ax.set_title(f"Table 1, counted: {os.path.basename(os.path.dirname(a.scene))}")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
