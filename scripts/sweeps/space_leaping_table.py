#!/usr/bin/env python3
"""The space-leaping sweep's table and figure (docs/performance.md, "Space leaping").

    scripts/sweeps/space_leaping_table.py DIR [--figure docs/figures/space_leaping.png]

DIR is the output of `scripts/sweep.py scripts/sweeps/space_leaping.yaml -o DIR`. Prints the
Markdown table (frame cycles and voxel bytes read against the bitmap's block size, savings
against the same scene with leaping off) and, with --figure, writes the plot.
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
from sweep import reexec_in_venv  # noqa: E402

SCENES = ["aneurism", "engine", "bonsai", "ct_head_headsq"]
BLOCKS = ["4", "8", "16", "32"]


def n(v):
    return f"{int(v):,}".replace(",", " ")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--figure")
    a = ap.parse_args()
    reexec_in_venv(("pandas",) + (("matplotlib",) if a.figure else ()))
    import pandas as pd
    df = pd.read_csv(os.path.join(a.dir, "results.csv")).copy()
    df["block"] = df["hw.space_leaping.block"].astype(str)
    cyc, byt = "stats.chip.cycles", "stats.chip.voxel_stepper.bytes"
    print("| scene | block | bitmap bits (set) | frame cycles | cycles saved | voxel bytes read "
          "| bytes saved | samples left out | bitmap lookups |")
    print("|---|---|---|---|---|---|---|---|---|")
    curves = {}
    for sc in SCENES:
        d = df[df.scene == sc]
        if d.empty:
            continue
        off = d[d.block == "off"].iloc[0]
        print(f"| {sc} | off | — | {n(off[cyc])} | — | {n(off[byt])} | — | — | — |")
        for b in BLOCKS:
            r = d[d.block == b].iloc[0]
            dc, db = 1 - r[cyc] / off[cyc], 1 - r[byt] / off[byt]
            left = r["stats.chip.leap.samples_skipped"]
            share = left / r["stats.chip.samples.processed"]
            print(f"| {sc} | {b} | {n(r['stats.chip.leap.bitmap_bits'])} "
                  f"({n(r['stats.chip.leap.bitmap_set'])}) | {n(r[cyc])} | {100 * dc:.1f} % | "
                  f"{n(r[byt])} | {100 * db:.1f} % | {n(left)} ({100 * share:.1f} %) | "
                  f"{n(r['stats.chip.leap.lookups'])} |")
            curves.setdefault(sc, []).append((r["stats.chip.leap.bitmap_bits"], dc, db))
    if a.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for sc, pts in curves.items():
            bits = [p[0] for p in pts]
            ax[0].plot(bits, [100 * p[1] for p in pts], "o-", label=sc)
            ax[1].plot(bits, [100 * p[2] for p in pts], "o-", label=sc)
        for x, what in zip(ax, ("frame cycles saved (%)", "voxel bytes saved (%)")):
            x.set_xscale("log", base=2)
            x.set_xlabel("bitmap bits (blocks of 32, 16, 8, 4 cells: left to right)")
            x.set_ylabel(what)
            x.grid(True, alpha=0.3)
        ax[0].legend()
        fig.suptitle("Space leaping against bitmap size (cycle tier, default chip)")
        fig.tight_layout()
        fig.savefig(a.figure, dpi=100)
        print(f"wrote {a.figure}", file=sys.stderr)


if __name__ == "__main__":
    main()
