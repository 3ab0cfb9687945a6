#!/usr/bin/env python3
"""The paper's hardware figures from the sweeps of scripts/sweeps/ (docs/exploration.md).

    scripts/sweeps/figures.py [--runs DIR] [--out docs/figures] [--vpsim build/vpsim]

DIR holds the sweep outputs sweep-voxels_per_pixel, sweep-rays and sweep-volume_size (run
scripts/sweep.py on each sweep file from DIR). Writes the PNGs to --out and prints the
measured values docs/exploration.md quotes. The sequential bandwidth comes from
`vpsim mem-bench --pattern seq` at DDR-266 and DDR-333, run here.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.dirname(HERE))
from sweep import reexec_in_venv  # noqa: E402

PIPELINES = 4  # the default chip (sequencer/configs/vp1000.yaml)


def voxel_count(vpsim, scene_file, size_text):
    """Voxels of a scene's volume as `vpsim info --scene` reports them."""
    args = [vpsim, "info", "--scene", scene_file]
    if isinstance(size_text, str) and size_text.startswith("["):
        args += ["-p", f"volume.phantom.size={size_text}"]
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    return int(re.search(r"^dims:.*\((\d+) voxels\)", out, re.M).group(1))


def main():
    reexec_in_venv(("matplotlib", "pandas", "pyarrow"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", default=".")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "figures"))
    ap.add_argument("--vpsim", default=os.path.join(ROOT, "build", "vpsim"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    def save(fig, name):
        fig.savefig(os.path.join(a.out, name), dpi=80, bbox_inches="tight")
        plt.close(fig)
        print(f"wrote {os.path.join(a.out, name)}")

    # 1 + 3: samples per second and memory-boundness against voxels per pixel.
    df = pd.read_parquet(os.path.join(a.runs, "sweep-voxels_per_pixel", "results.parquet"))
    df["vpp"] = df["p.camera.extent"].astype(float) / 64.0
    df["samples_per_s"] = df["stats.chip.samples.processed"] / (df["stats.chip.frame_ps"] * 1e-12)
    # Compute-bound frame: samples / pipelines cycles; the ratio is the memory's slowdown.
    df["slowdown"] = df["stats.chip.cycles"] / (df["stats.chip.samples.processed"] / PIPELINES)
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for (bits, ch, part), g in df.groupby(["p.volume.phantom.bits", "hw.memory.channels",
                                           "hw.memory.part"]):
        g = g.sort_values("vpp")
        lab = f"{bits}-bit, {ch} ch {part.split('-')[0]}-{part.split('-')[1]}"
        ls = "-" if bits == 8 else "--"
        axs[0].plot(g["vpp"], g["samples_per_s"] / 1e9, ls, marker="o", label=lab)
        axs[1].plot(g["vpp"], g["slowdown"], ls, marker="o", label=lab)
    axs[0].axhline(1.0, color="k", lw=0.8)
    axs[0].set_xlabel("voxels per pixel (along x and y)")
    axs[0].set_ylabel("samples per second (1e9)")
    axs[0].set_title("128^3 volume, 128^2 image: samples/s")
    axs[1].axhline(1.0, color="k", lw=0.8)
    axs[1].set_xlabel("voxels per pixel (along x and y)")
    axs[1].set_ylabel("frame cycles / (samples / 4)")
    axs[1].set_title("memory-bound slowdown (1 = pipelines busy)")
    axs[1].legend(fontsize=7)
    save(fig, "voxels_per_pixel.png")
    print("\nvoxels per pixel: samples/s (1e9) and slowdown")
    tab = df.pivot_table(index="vpp", columns=["p.volume.phantom.bits", "hw.memory.channels",
                                                "hw.memory.part"],
                         values=["samples_per_s", "slowdown"])
    with pd.option_context("display.width", 250, "display.max_columns", 40):
        print((tab["samples_per_s"] / 1e9).round(3).to_string())
        print(tab["slowdown"].round(3).to_string())

    # 2: sequential bandwidth at DDR-266 and DDR-333 (mem-bench).
    print("\nsequential bandwidth (vpsim mem-bench --pattern seq):")
    bw = {}
    with tempfile.TemporaryDirectory() as tmp:
        for part in ("DDR-266-75E", "DDR-333-6T"):
            js = os.path.join(tmp, "s.json")
            out = subprocess.run([a.vpsim, "mem-bench", "--pattern", "seq", "--repeats", "1",
                                  "-p", f"memory.part={part}", "--stats", js],
                                 capture_output=True, text=True, check=True).stdout
            m = re.search(r"bandwidth\s+([\d.]+) GB/s = ([\d.]+)% of peak ([\d.]+) GB/s", out)
            bw[part] = (float(m.group(1)), float(m.group(3)))
            print(f"  {part}: {m.group(1)} GB/s = {m.group(2)} % of {m.group(3)} GB/s")
    fig, ax = plt.subplots(figsize=(5, 3))
    parts = list(bw)
    ax.bar([0, 1], [bw[p][1] for p in parts], color="lightgray", label="peak")
    ax.bar([0, 1], [bw[p][0] for p in parts], width=0.5, label="measured")
    for i, (paper, p) in enumerate(zip((4.2, 5.3), parts)):
        ax.plot([i - 0.4, i + 0.4], [paper, paper], "r-", lw=2, label="paper" if i == 0 else None)
        ax.text(i, bw[p][0] / 2, f"{bw[p][0]:.2f}", ha="center")
    ax.set_xticks([0, 1], parts)
    ax.set_ylabel("GB/s")
    ax.legend(fontsize=8)
    ax.set_title("sequential read bandwidth, 8 channels")
    save(fig, "sequential_bandwidth.png")

    # 4: frame cycles against image size, termination threshold and volume size, next to a
    # VP500-like object-order cost: every voxel once, one per pipeline per cycle.
    rays = pd.read_parquet(os.path.join(a.runs, "sweep-rays", "results.parquet"))
    rays["pixels"] = rays["stats.chip.pixel_writer.pixels"]
    vox = {s: voxel_count(a.vpsim, f, None) for s, f in
           rays.groupby("scene")["scene_file"].first().items()}
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    print("\nrays: frame cycles (threshold 0.9 against pixels; 128^2 against threshold)")
    for i, (scene, g) in enumerate(rays.groupby("scene")):
        c = f"C{i}"
        t = g[g["p.early_ray_termination.threshold"] == 0.9].sort_values("pixels")
        axs[0].plot(t["pixels"], t["stats.chip.cycles"], "o-", color=c, label=f"{scene} (VP1000)")
        axs[0].axhline(vox[scene] / PIPELINES, color=c, ls=":", label=f"{scene} object order")
        print(f"  {scene}: pixels {list(t['pixels'])} -> cycles {list(t['stats.chip.cycles'])}; "
              f"object order {vox[scene] // PIPELINES}")
        big = g[g["pixels"] == g["pixels"].max()].sort_values("p.early_ray_termination.threshold")
        axs[1].plot(big["p.early_ray_termination.threshold"], big["stats.chip.cycles"], "o-",
                    color=c, label=scene)
        axs[1].axhline(vox[scene] / PIPELINES, color=c, ls=":")
        print(f"    threshold {list(big['p.early_ray_termination.threshold'])} -> cycles "
              f"{list(big['stats.chip.cycles'])}")
    axs[0].set_xlabel("image pixels")
    axs[0].set_ylabel("frame cycles")
    axs[0].set_title("against image size (ERT threshold 0.9)")
    axs[0].legend(fontsize=7)
    axs[1].set_xlabel("early-ray-termination threshold")
    axs[1].set_ylabel("frame cycles")
    axs[1].set_title(f"against termination ({int(rays['pixels'].max())} pixels); dotted: "
                     "object order")
    save(fig, "rays.png")

    vs = pd.read_parquet(os.path.join(a.runs, "sweep-volume_size", "results.parquet"))
    vs["voxels"] = [voxel_count(a.vpsim, f, s) for f, s in
                    zip(vs["scene_file"], vs["p.volume.phantom.size"])]
    fig, ax = plt.subplots(figsize=(6, 4))
    print("\nvolume size: frame cycles at 128^2 pixels")
    for i, (scene, g) in enumerate(vs.groupby("scene")):
        g = g.sort_values("voxels")
        ax.plot(g["voxels"], g["stats.chip.cycles"], "o-", color=f"C{i}", label=f"{scene} (VP1000)")
        print(f"  {scene}: voxels {list(g['voxels'])} -> cycles {list(g['stats.chip.cycles'])}")
    xs = sorted(vs["voxels"].unique())
    ax.plot(xs, [x / PIPELINES for x in xs], "k:", label="object order (voxels / 4)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("voxels")
    ax.set_ylabel("frame cycles")
    ax.legend(fontsize=8)
    ax.set_title("against volume size (128^2 image)")
    save(fig, "volume_size.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
