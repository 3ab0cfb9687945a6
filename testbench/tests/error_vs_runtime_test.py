#!/usr/bin/env python3
"""scripts/error_vs_runtime.py --quick: the reference is fixed and is what it says, the table
has its columns, and the trends physics requires hold.

Usage: error_vs_runtime_test.py VPSIM_BUILD_DIR SCRIPT
Run with the Python of build/pyvenv (numpy, OpenEXR).
"""

import csv
import glob
import hashlib
import os
import subprocess
import sys
import tempfile

import numpy as np
import OpenEXR

COLUMNS = ["scene", "knob", "value", "z_sampling", "image", "ert_threshold", "preset", "rmse_lsb",
           "max_lsb", "frame_ms", "cycles", "samples", "host_cpu_s", "rmap_sram_bits",
           "interp_mult_bits", "comp_mult_bits", "ref_sha256"]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def main():
    build, script = sys.argv[1], sys.argv[2]
    vpsim = os.path.join(build, "vpsim")
    with tempfile.TemporaryDirectory() as tmp:
        out, cache = os.path.join(tmp, "out"), os.path.join(tmp, "cache")
        subprocess.run([sys.executable, script, "--build", build, "--quick", "--out-dir", out,
                        "--cache", cache], check=True)
        with open(os.path.join(out, "quick_phantom.csv")) as f:
            reader = csv.DictReader(f)
            check(reader.fieldnames == COLUMNS, f"columns {reader.fieldnames}")
            rows = list(reader)
        knobs = [(r["knob"], r["value"]) for r in rows]
        check(knobs == [("z", "0.5"), ("z", "1"), ("z", "2"), ("size", "16"), ("size", "64"),
                        ("widths", "narrow"), ("ert", "0.9")], f"points {knobs}")
        by = {(r["knob"], r["value"]): r for r in rows}

        # The reference: one image for every point, and it is the golden at z_sampling 4 on a
        # 64^2 image box-filtered to 32^2 (recomputed here with this file's own filter).
        check(len({r["ref_sha256"] for r in rows}) == 1, "the reference differs between points")
        cached = glob.glob(os.path.join(cache, "ref-*.npy"))
        check(len(cached) == 1, f"cache holds {cached}")
        ref = np.load(cached[0])
        check(hashlib.sha256(np.ascontiguousarray(ref).tobytes()).hexdigest() == rows[0]["ref_sha256"],
              "the rows' ref_sha256 is not the cached reference's")
        exr = os.path.join(tmp, "golden.exr")
        subprocess.run([vpsim, "render", os.path.join(out, "quick_phantom.yaml"), "--mode", "golden",
                        "-q", "--no-png", "-o", exr, "-p", "camera.image=[64,64]", "-p", "z_sampling=4"],
                       check=True)
        g = np.asarray(OpenEXR.File(exr).channels()["RGBA"].pixels, dtype=np.float64)
        mine = (g[0::2, 0::2] + g[1::2, 0::2] + g[0::2, 1::2] + g[1::2, 1::2]) / 4
        # Two summation orders of four doubles of values <= 1: differ by a few ulp (< 1e-15).
        check(ref.shape == (32, 32, 4) and np.abs(ref - mine).max() < 1e-12,
              "the reference is not the 2x2-box-filtered golden at z_sampling 4, 64^2")

        s = lambda k, v: int(by[(k, v)]["samples"])
        # z_sampling z puts slices at z_v = k/z: those of z are a subset of those of 2z, and the
        # quick scene has no early termination, so every inside sample is processed: strictly more
        # samples at each doubling (the added slices cross the volume).
        check(s("z", "0.5") < s("z", "1") < s("z", "2"), "samples do not grow with z_sampling")
        # Inside samples per slice ~ the footprint's area in pixels, 4x per doubling of the image
        # side; border rows change it by at most the footprint's perimeter, well under half the
        # area here, so each doubling gives more than 2x the samples.
        check(2 * s("size", "16") < s("z", "1") and 2 * s("z", "1") < s("size", "64"),
              "samples do not grow about 4x per doubling of the image side")
        # Early termination only drops samples after a ray's threshold: never more samples.
        check(s("ert", "0.9") <= s("z", "1"), "ERT processed more samples than none")
        for r in rows:
            cycles, frame_ms = int(r["cycles"]), float(r["frame_ms"])
            # 4 pipelines each take at most one sample per cycle (sequencer/configs/vp1000.yaml).
            check(4 * cycles >= int(r["samples"]), f"{r['knob']} {r['value']}: fewer cycles than samples/4")
            # Core clock 250 MHz: 4 ns a cycle (the %.6g of the table: relative 5e-6).
            check(abs(frame_ms - cycles * 4e-6) <= 5e-6 * frame_ms, f"{r['knob']} {r['value']}: frame ms "
                  f"{frame_ms} is not {cycles} cycles at 250 MHz")
            check(float(r["rmse_lsb"]) <= float(r["max_lsb"]), "RMSE above the max")
        # Area proxy of the narrow preset (rmap_size 8, rmap_frac 6, weight_bits 4,
        # interp_extra_frac 0, color_frac 9): 2 maps x 6 faces x 8^2 x (4 + 6) bits = 7680.
        n = by[("widths", "narrow")]
        check((n["rmap_sram_bits"], n["interp_mult_bits"], n["comp_mult_bits"]) == ("7680", "4x17", "10x10"),
              f"narrow area proxy {n['rmap_sram_bits']} {n['interp_mult_bits']} {n['comp_mult_bits']}")
        check(os.path.getsize(os.path.join(out, "summary.md")) > 0, "no summary.md")
    if failures:
        sys.exit(f"{len(failures)} check(s) failed")
    print("error_vs_runtime --quick: all checks passed")


if __name__ == "__main__":
    main()
