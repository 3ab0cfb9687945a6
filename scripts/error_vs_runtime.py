#!/usr/bin/env python3
"""Error against run time: sweep datapath widths and the Z sampling factor for one scene.

For every (width preset, z_sampling) pair it runs

    vpsim render SCENE --mode functional --reference golden -p z_sampling=Z -d ... -q

and records the functional image's error against the golden (RMSE and max |d| in LSB of
the 8-bit output), the functional host time and the number of samples. It prints a table
(also written as OUT.md and OUT.csv) and plots RMSE and max LSB against host time (OUT.png,
one curve per width preset, one point per z_sampling).

Usage:
  scripts/error_vs_runtime.py [--build BUILD_DIR] [--scene SCENE.yaml] [--out PREFIX]
                              [--z 0.5,1,2,4] [--repeat N]

Defaults: build/, testbench/regress/neghip/scene.yaml, error_vs_runtime (in the current
folder), z in {0.5, 1, 2, 4}, the fastest of 3 runs for the time. Needs matplotlib for the
plot (scripts/setup.sh installs it); without it the table is still written.
"""

import argparse
import csv
import os
import re
import subprocess
import sys
import tempfile

# Width presets: name -> DatapathConfig parameters (docs/datapath.md).
PRESETS = [
    ("narrow", {"position_frac": 12, "weight_bits": 4, "interp_extra_frac": 0,
                "color_frac": 9, "rmap_size": 8, "rmap_frac": 6, "rmap_coord_frac": 4}),
    ("small", {"position_frac": 16, "weight_bits": 8, "interp_extra_frac": 2,
               "color_frac": 12, "rmap_size": 16, "rmap_frac": 10, "rmap_coord_frac": 6}),
    ("default", {}),
    ("wide", {"position_frac": 28, "weight_bits": 20, "interp_extra_frac": 10,
              "color_frac": 24, "rmap_size": 64, "rmap_frac": 16, "rmap_coord_frac": 10}),
]

ERROR_RE = re.compile(r"error vs golden: MAE ([0-9.]+) LSB, RMSE ([0-9.]+) LSB, PSNR ([0-9.inf]+) dB, "
                      r"max \|d\| ([0-9.]+) LSB")
END_RE = re.compile(r"samples (\d+), host ([0-9.]+) s")


def run_one(vpsim, scene, z, params, tmp):
    cmd = [vpsim, "render", scene, "--mode", "functional", "--reference", "golden", "-q",
           "--no-png", "-o", os.path.join(tmp, "sweep.exr"),
           "--error-image", os.path.join(tmp, "sweep-error.png"), "-p", f"z_sampling={z}"]
    for k, v in params.items():
        cmd += ["-d", f"{k}={v}"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    e = ERROR_RE.search(out)
    t = END_RE.search(out.strip().splitlines()[-1])
    if not e or not t:
        raise RuntimeError(f"unexpected vpsim output:\n{out}")
    return {"rmse": float(e.group(2)), "psnr": e.group(3), "max_lsb": float(e.group(4)),
            "samples": int(t.group(1)), "seconds": float(t.group(2))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap.add_argument("--build", default=os.path.join(root, "build"))
    ap.add_argument("--scene", default=os.path.join(root, "testbench/regress/neghip/scene.yaml"))
    ap.add_argument("--out", default="error_vs_runtime")
    ap.add_argument("--z", default="0.5,1,2,4")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    vpsim = os.path.join(a.build, "vpsim")
    if not os.access(vpsim, os.X_OK):
        sys.exit(f"no {vpsim}: build the vpsim target first")
    zs = [float(z) for z in a.z.split(",")]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, params in PRESETS:
            for z in zs:
                best = None
                for _ in range(max(1, a.repeat)):
                    r = run_one(vpsim, a.scene, z, params, tmp)
                    if best is None or r["seconds"] < best["seconds"]:
                        best = r
                best.update({"preset": name, "z_sampling": z})
                rows.append(best)
                print(f"{name:8s} z={z:<4g} RMSE {best['rmse']:8.4f} LSB  max {best['max_lsb']:8.3f} LSB"
                      f"  {best['samples']:>10d} samples  {best['seconds']:.4f} s", flush=True)

    keys = ["preset", "z_sampling", "rmse", "max_lsb", "psnr", "samples", "seconds"]
    with open(a.out + ".csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})
    with open(a.out + ".md", "w") as f:
        f.write(f"Scene: `{os.path.relpath(a.scene, root)}`\n\n")
        f.write("| preset | z_sampling | RMSE (LSB) | max (LSB) | PSNR (dB) | samples | host s |\n")
        f.write("|---|---|---|---|---|---|---|\n")
        for r in rows:
            f.write(f"| {r['preset']} | {r['z_sampling']:g} | {r['rmse']:.4f} | {r['max_lsb']:.3f} | "
                    f"{r['psnr']} | {r['samples']} | {r['seconds']:.4f} |\n")
        f.write("\nPresets: " + "; ".join(
            f"{n}: " + (", ".join(f"{k}={v}" for k, v in p.items()) or "DatapathConfig defaults")
            for n, p in PRESETS) + "\n")
    print(f"wrote {a.out}.csv and {a.out}.md")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not found: no plot (scripts/setup.sh installs it)")
        return
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, _ in PRESETS:
        pts = [r for r in rows if r["preset"] == name]
        for ax, key in zip(axes, ("rmse", "max_lsb")):
            ax.plot([p["seconds"] for p in pts], [max(p[key], 1e-4) for p in pts], "o-", label=name)
            for p in pts:
                ax.annotate(f"z={p['z_sampling']:g}", (p["seconds"], max(p[key], 1e-4)),
                            textcoords="offset points", xytext=(4, 3), fontsize=7)
    for ax, title in zip(axes, ("RMSE vs golden (8-bit LSB)", "max |d| vs golden (8-bit LSB)")):
        ax.set_xlabel("functional host time (s)")
        ax.set_yscale("log")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(title="datapath widths")
    fig.suptitle(f"Error against run time: {os.path.relpath(a.scene, root)}")
    fig.tight_layout()
    fig.savefig(a.out + ".png", dpi=110)
    print(f"wrote {a.out}.png")


if __name__ == "__main__":
    main()
