#!/usr/bin/env python3
"""Error against run time: the chip's image error against one fixed reference, per knob.

For each scene, one reference image, the same for every point: the golden shear-image
renderer (double precision, the classification table as an exact piecewise-linear function)
at 4x the sampling in z (z_sampling 4) and 2x in x and y (an image of 2S x 2S pixels),
box-filtered 2x2 down to S x S. It is cached per scene (keyed by the scene file, the
reference settings and the vpsim binary) and its SHA-256 is written in every row.

Each point is one cycle-tier render (`vpsim render --mode cycle --stats`) with one knob
moved from the base point (S x S pixels, S = the scene's own camera.image unless --size is
given (aneurism and engine 512, ct_head_headsq 128: the chip refuses a pixel step over 2
voxels, so 256^2 is too coarse for the 256-voxel volumes), z_sampling 1, DatapathConfig defaults, the scene's
own early ray termination):

  z        z_sampling 0.5, 1, 2, 4 (samples per voxel step along the permuted z axis)
  size     image S/2, S, 2S per side (same view); S/2 is upsampled to S by pixel
           replication (each pixel covers exactly 2x2 pixels of the S image), 2S is box-
           filtered 2x2 down to S, like the reference. The chip refuses an image whose pixel
           step exceeds 2 voxels (CantSubsample): such a point is listed as refused
  widths   datapath presets narrow, small, default, wide (-d; they cost area, not time)
  ert      early ray termination off, threshold 0.99, 0.95, 0.9, 0.8

The error is the RMSE and max |d| over R, G, B, A in 8-bit LSB (255 x the float
difference). The run time is the simulated frame time (stats `chip.frame_ps`: core cycles
at the core clock) in ms; the host CPU seconds of the render (median of --runs) are a
second axis. Area proxy of the width presets, computed from the configuration (not from a
counter): reflectance-map SRAM bits 2 x 6 x rmap_size^2 x (4 + rmap_frac) (docs/datapath.md
row 22), interpolation multiplier weight_bits x (17 + interp_extra_frac) (rows 8-10),
compositing multiplier (1 + color_frac)^2 (row 24).

Outputs per scene in --out-dir: NAME.csv (the table), NAME.png (Pareto plot), and
summary.md (every scene's table and which knob buys the most quality per ms).

Usage:
  scripts/error_vs_runtime.py [--build BUILD] [--scene S.yaml ...] [--size S]
                              [--out-dir DIR] [--cache DIR] [--runs N] [--quick]

--quick: a 16^3 phantom at 32^2 pixels and a reduced knob set (the ctest; its scene is written
as DIR/quick_phantom.yaml); needs no data.
Needs numpy and the OpenEXR Python bindings (build/pyvenv, scripts/setup.sh); matplotlib
for the plot.
"""

import argparse
import csv
import hashlib
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

import numpy as np

try:
    import OpenEXR
except ImportError:
    sys.exit("error_vs_runtime: the OpenEXR Python module is missing: run with build/pyvenv/bin/python "
             "(scripts/setup.sh installs it there)")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_SCENES = ["testbench/regress/aneurism/scene.yaml", "testbench/regress/engine/scene.yaml",
                  "testbench/regress/ct_head_headsq/scene.yaml"]

# DatapathConfig defaults (pipelines/datapath.h, docs/datapath.md) of the keys the presets move.
DP_DEFAULTS = {"position_frac": 20, "weight_bits": 12, "interp_extra_frac": 4, "color_frac": 16,
               "rmap_size": 32, "rmap_frac": 12, "rmap_coord_frac": 8}
PRESETS = [
    ("narrow", {"position_frac": 12, "weight_bits": 4, "interp_extra_frac": 0,
                "color_frac": 9, "rmap_size": 8, "rmap_frac": 6, "rmap_coord_frac": 4}),
    ("small", {"position_frac": 16, "weight_bits": 8, "interp_extra_frac": 2,
               "color_frac": 12, "rmap_size": 16, "rmap_frac": 10, "rmap_coord_frac": 6}),
    ("default", {}),
    # rmap_size stays 32: the chip's reflectance-map SRAMs hold 6 x 32^2 words (a larger map
    # is BufferTooSmall in the cycle tier).
    ("wide", {"position_frac": 28, "weight_bits": 20, "interp_extra_frac": 10,
              "color_frac": 24, "rmap_size": 32, "rmap_frac": 16, "rmap_coord_frac": 10}),
]
REF_Z, REF_XY = 4.0, 2
SUMMARY_HEAD = (f"Base: S x S pixels, z_sampling 1, DatapathConfig defaults; reference: golden at "
                f"z_sampling {REF_Z:g} and {REF_XY}S x {REF_XY}S pixels, box-filtered 2x2 to S x S.\n")
COLUMNS = ["scene", "knob", "value", "z_sampling", "image", "ert_threshold", "preset", "rmse_lsb",
           "max_lsb", "frame_ms", "cycles", "samples", "host_cpu_s", "rmap_sram_bits",
           "interp_mult_bits", "comp_mult_bits", "ref_sha256"]
END_RE = re.compile(r"vpsim: cycles (\d+), samples (\d+), host [0-9.]+ s \(([0-9.]+) s CPU\)")

QUICK_SCENE = """name: quick_phantom
description: error_vs_runtime --quick (16^3 Shepp-Logan phantom)
volume:
  phantom: {kind: shepp-logan, size: [16, 16, 16], bits: 8}
camera:
  image: [32, 32]
  azimuth: 35
  elevation: -25
  zoom: 1.1
classification:
  table:
    points: [[0, 0, 0, 0, 0], [0.1, 0, 0, 0, 0], [0.4, 0.9, 0.5, 0.3, 0.2], [1, 1, 1, 1, 0.9]]
shading:
  enabled: true
  lights: [{direction: [-0.4, 0.5, 1.0], intensity: 1.0}]
blend: {mode: front_to_back}
"""


def read_rgba(path):
    ch = OpenEXR.File(path).channels()
    if "RGBA" in ch:
        return np.asarray(ch["RGBA"].pixels, dtype=np.float64)
    return np.stack([np.asarray(ch[c].pixels, dtype=np.float64) for c in "RGBA"], axis=-1)


def scene_size(scene):
    """S from the scene's `image: [W, H]` (square, even), or an error asking for --size."""
    m = re.search(r"^\s*image:\s*\[\s*(\d+)\s*,\s*(\d+)\s*\]", open(scene).read(), re.M)
    if not m or m.group(1) != m.group(2) or int(m.group(1)) % 2:
        sys.exit(f"error_vs_runtime: {scene}: no square, even `image: [S, S]` line: give --size")
    return int(m.group(1))


def box_down(img, k):
    h, w, c = img.shape
    if h % k or w % k:
        raise ValueError(f"image {w}x{h} is not a multiple of {k}")
    return img.reshape(h // k, k, w // k, k, c).mean(axis=(1, 3))


def to_size(img, size):
    """Bring an image to size x size: box filter when larger, pixel replication when smaller."""
    n = img.shape[0]
    if n == size:
        return img
    if n > size:
        return box_down(img, n // size)
    k = size // n
    return np.repeat(np.repeat(img, k, axis=0), k, axis=1)


def sha_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}{p.stderr}")
    return p.stdout


def reference(vpsim, scene, size, cache, tmp):
    key = hashlib.sha256()
    key.update(open(scene, "rb").read())
    key.update(f"size={size} z={REF_Z} xy={REF_XY}".encode())
    key.update(sha_file(vpsim).encode())
    path = os.path.join(cache, f"ref-{key.hexdigest()[:24]}.npy")
    if os.path.exists(path):
        ref = np.load(path)
    else:
        exr = os.path.join(tmp, "ref.exr")
        n = size * REF_XY
        run([vpsim, "render", scene, "--mode", "golden", "-q", "--no-png", "-o", exr,
             "-p", f"camera.image=[{n},{n}]", "-p", f"z_sampling={REF_Z:g}"])
        ref = box_down(read_rgba(exr), REF_XY)
        os.makedirs(cache, exist_ok=True)
        np.save(path, ref)
    return ref, hashlib.sha256(np.ascontiguousarray(ref).tobytes()).hexdigest()


def area(params):
    p = dict(DP_DEFAULTS, **params)
    return {"rmap_sram_bits": 2 * 6 * p["rmap_size"] ** 2 * (4 + p["rmap_frac"]),
            "interp_mult_bits": f"{p['weight_bits']}x{17 + p['interp_extra_frac']}",
            "comp_mult_bits": f"{1 + p['color_frac']}x{1 + p['color_frac']}"}


def points(size, quick):
    """(knob, value, z, image, ert threshold or None = the scene's, preset name, preset params)."""
    pts = []
    zs = [0.5, 1, 2] if quick else [0.5, 1, 2, 4]
    for z in zs:
        pts.append(("z", f"{z:g}", z, size, None, "default", {}))
    for n in ([size // 2, size * 2]):
        pts.append(("size", str(n), 1.0, n, None, "default", {}))
    for name, params in (PRESETS[:1] if quick else PRESETS):
        if name != "default":
            pts.append(("widths", name, 1.0, size, None, name, params))
    for t in ([0.9] if quick else [0.99, 0.95, 0.9, 0.8]):
        pts.append(("ert", f"{t:g}", 1.0, size, t, "default", {}))
    return pts


def render_point(vpsim, scene, pt, size, ref, runs, tmp):
    knob, value, z, n, ert, preset, params = pt
    exr, stats = os.path.join(tmp, "pt.exr"), os.path.join(tmp, "pt.json")
    cmd = [vpsim, "render", scene, "--mode", "cycle", "-q", "--no-png", "-o", exr, "--stats", stats,
           "-p", f"camera.image=[{n},{n}]", "-p", f"z_sampling={z:g}"]
    if ert is not None:
        cmd += ["-p", "early_ray_termination.enabled=true", "-p", f"early_ray_termination.threshold={ert:g}"]
    for k, v in params.items():
        cmd += ["-d", f"{k}={v}"]
    cpu, first = [], None
    for _ in range(max(1, runs)):
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0 and "[CantSubsample]" in p.stderr:
            return None   # the chip's subsampling limit (docs/view-setup.md)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}{p.stderr}")
        m = END_RE.search(p.stdout)
        if not m:
            raise RuntimeError(f"no end-of-run line from {' '.join(cmd)}")
        cpu.append(float(m.group(3)))
        first = first or m
    st = json.load(open(stats))
    d = (to_size(read_rgba(exr), size) - ref) * 255.0
    row = {"knob": knob, "value": value, "z_sampling": z, "image": n,
           "ert_threshold": "scene" if ert is None else ert, "preset": preset,
           "rmse_lsb": float(np.sqrt(np.mean(d * d))), "max_lsb": float(np.abs(d).max()),
           "frame_ms": st["chip"]["frame_ps"]["value"] * 1e-9,
           "cycles": int(st["chip"]["cycles"]["value"]), "samples": int(first.group(2)),
           "host_cpu_s": statistics.median(cpu)}
    row.update(area(params))
    return row


def pareto(rows):
    """Indices of the rows no other row beats in both frame time and RMSE."""
    order = sorted(range(len(rows)), key=lambda i: (rows[i]["frame_ms"], rows[i]["rmse_lsb"]))
    front, best = [], float("inf")
    for i in order:
        if rows[i]["rmse_lsb"] < best:
            front.append(i)
            best = rows[i]["rmse_lsb"]
    return front


def quality_per_ms(rows):
    """Per knob that costs time: along its points (the base included) sorted by frame time,
    the segment that buys the most RMSE per added frame ms: (rate LSB/ms, from, to, dRMSE, dms)."""
    base = next(r for r in rows if r["knob"] == "z" and r["z_sampling"] == 1.0)
    out = {}
    for knob in ("z", "size", "ert"):
        pts = [r for r in rows if r["knob"] == knob and r is not base] + [base]
        pts.sort(key=lambda r: r["frame_ms"])
        best = None
        for lo, hi in zip(pts, pts[1:]):
            dt = hi["frame_ms"] - lo["frame_ms"]
            if dt <= 0:
                continue
            de = lo["rmse_lsb"] - hi["rmse_lsb"]
            label = lambda r: "base" if r is base else r["value"]
            if best is None or de / dt > best[0]:
                best = (de / dt, label(lo), label(hi), de, dt)
        if best:
            out[knob] = best
    return out


def summarize(rows, name, size, refused):
    """The scene's section of summary.md: its table, refusals and best step per knob."""
    out = [f"\n### {name} (S = {size})\n\n| knob | value | RMSE (LSB) | max (LSB) | frame ms | "
           f"host CPU s | samples | rmap SRAM bits | interp mult | comp mult |\n"
           "|---|---|---|---|---|---|---|---|---|---|\n"]
    for r in rows:
        out.append(f"| {r['knob']} | {r['value']} | {r['rmse_lsb']:.3f} | {r['max_lsb']:.2f} | "
                   f"{r['frame_ms']:.3f} | {r['host_cpu_s']:.2f} | {r['samples']} | "
                   f"{r['rmap_sram_bits']} | {r['interp_mult_bits']} | {r['comp_mult_bits']} |\n")
    if refused:
        out.append(f"\nRefused by the chip (pixel step over 2 voxels, CantSubsample): "
                   f"{', '.join(refused)}.\n")
    q = quality_per_ms(rows)
    out.append("\nMost RMSE bought per added frame ms, per knob that costs time (its best step "
               "between neighbouring points, base = z 1): "
               + "; ".join(f"{k} {v[1]} -> {v[2]}: {v[0]:.4g} LSB/ms ({v[3]:+.3f} LSB for "
                           f"{v[4]:+.3f} ms)" for k, v in q.items()) + ".\n")
    return "".join(out)


def replot(out_dir):
    """Redraw every DIR/<scene>.png and DIR/summary.md from the CSV tables already there."""
    import glob
    parts = []
    for path in sorted(glob.glob(os.path.join(out_dir, "*.csv"))):
        with open(path) as f:
            rows = list(csv.DictReader(f))
        for r in rows:
            for k in ("z_sampling", "rmse_lsb", "max_lsb", "frame_ms", "host_cpu_s"):
                r[k] = float(r[k])
            for k in ("image", "cycles", "samples"):
                r[k] = int(r[k])
        name = rows[0]["scene"]
        size = next(r["image"] for r in rows if r["knob"] == "z" and r["z_sampling"] == 1.0)
        plot(rows, name, os.path.join(out_dir, name + ".png"))
        parts.append(summarize(rows, name, size, []))
    return parts


def plot(rows, name, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not found: no plot (scripts/setup.sh installs it)")
        return
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    marks = {"z": "o", "size": "s", "widths": "^", "ert": "D"}
    front = pareto(rows)
    for ax, (xkey, ykey, xl, yl) in zip(axes, [
            ("frame_ms", "rmse_lsb", "simulated frame time (ms, cycle tier)", "RMSE (8-bit LSB)"),
            ("frame_ms", "max_lsb", "simulated frame time (ms, cycle tier)", "max |d| (8-bit LSB)"),
            ("host_cpu_s", "rmse_lsb", "host CPU seconds of the cycle tier", "RMSE (8-bit LSB)")]):
        for knob, mk in marks.items():
            pts = [r for r in rows if r["knob"] == knob]
            if knob == "widths":
                pts = pts + [r for r in rows if r["knob"] == "z" and r["z_sampling"] == 1.0]
            ax.scatter([r[xkey] for r in pts], [r[ykey] for r in pts], marker=mk, label=knob, s=36)
            for r in pts:
                ax.annotate(r["value"] if r["knob"] == knob else "default", (r[xkey], r[ykey]),
                            textcoords="offset points", xytext=(4, 3), fontsize=7)
        if xkey == "frame_ms" and ykey == "rmse_lsb":
            f = [rows[i] for i in front]
            ax.plot([r[xkey] for r in f], [r[ykey] for r in f], "k--", lw=0.8, label="Pareto (frame ms)")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{name}: error against a fixed reference (golden, z x{REF_Z:g}, x,y x{REF_XY}) "
                 f"vs. run time")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--scene", action="append", help="scene YAML (repeatable; default: aneurism, "
                    "engine, ct_head_headsq)")
    ap.add_argument("--size", type=int, help="output image side S (even, >= 4; default: the scene's)")
    ap.add_argument("--out-dir", default="error_vs_runtime")
    ap.add_argument("--cache", help="reference cache (default BUILD/error_vs_runtime_cache)")
    ap.add_argument("--runs", type=int, default=1, help="host CPU seconds: median of N runs")
    ap.add_argument("--quick", action="store_true", help="16^3 phantom, 32^2, few knobs (the test)")
    ap.add_argument("--replot", action="store_true", help="only redraw the plots and summary.md "
                    "from the CSV tables in --out-dir (refusals are not in the tables)")
    a = ap.parse_args()
    if a.replot:
        parts = replot(a.out_dir)
        with open(os.path.join(a.out_dir, "summary.md"), "w") as f:
            f.write(SUMMARY_HEAD + "".join(parts))
        print(f"redrew {len(parts)} plot(s) and {a.out_dir}/summary.md")
        return
    vpsim = os.path.join(a.build, "vpsim")
    if not os.access(vpsim, os.X_OK):
        sys.exit(f"error_vs_runtime: no {vpsim}: build the vpsim target first")
    if a.size is not None and (a.size < 4 or a.size % 2):
        sys.exit(f"error_vs_runtime: --size {a.size}: must be even and at least 4")
    if a.runs < 1:
        sys.exit(f"error_vs_runtime: --runs {a.runs}: must be at least 1")
    cache = a.cache or os.path.join(a.build, "error_vs_runtime_cache")
    os.makedirs(a.out_dir, exist_ok=True)
    summary = [SUMMARY_HEAD]
    with tempfile.TemporaryDirectory() as tmp:
        scenes = a.scene or [os.path.join(ROOT, s) for s in DEFAULT_SCENES]
        if a.quick and not a.scene:
            scenes = [os.path.join(a.out_dir, "quick_phantom.yaml")]
            with open(scenes[0], "w") as f:
                f.write(QUICK_SCENE)
        for scene in scenes:
            if not os.path.isfile(scene):
                sys.exit(f"error_vs_runtime: no scene file {scene}")
            name = os.path.basename(os.path.dirname(scene)) if not a.quick else "quick_phantom"
            size = a.size or scene_size(scene)
            ref, ref_hash = reference(vpsim, scene, size, cache, tmp)
            rows, refused = [], []
            for pt in points(size, a.quick):
                r = render_point(vpsim, scene, pt, size, ref, a.runs, tmp)
                if r is None:
                    refused.append(f"{pt[0]} {pt[1]}")
                    print(f"{name:14s} {pt[0]:6s} {pt[1]:>7s}  refused by the chip (CantSubsample)")
                    continue
                r.update({"scene": name, "ref_sha256": ref_hash})
                rows.append(r)
                print(f"{name:14s} {r['knob']:6s} {r['value']:>7s}  RMSE {r['rmse_lsb']:7.3f}  max "
                      f"{r['max_lsb']:7.2f} LSB  frame {r['frame_ms']:8.3f} ms  host {r['host_cpu_s']:6.2f} s CPU",
                      flush=True)
            with open(os.path.join(a.out_dir, name + ".csv"), "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=COLUMNS)
                w.writeheader()
                for r in rows:
                    w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})
            plot(rows, name, os.path.join(a.out_dir, name + ".png"))
            summary.append(summarize(rows, name, size, refused))
    with open(os.path.join(a.out_dir, "summary.md"), "w") as f:
        f.write("".join(summary))
    print(f"wrote {a.out_dir}/summary.md and one .csv/.png per scene")


if __name__ == "__main__":
    main()
