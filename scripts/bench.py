#!/usr/bin/env python3
"""vpsim benchmark: fixed scenes, simulated samples per host second, median of N runs.

Runs `build/vpsim render SCENE --mode MODE -q --no-png` N times per (scene, mode), reads the
end-of-run line the executable prints ("... samples S, host T s, R samples/s ...") and prints
a table of medians. The executable is single-threaded, so these are one-thread figures.

    python3 scripts/bench.py                        # default scenes, golden mode, 5 runs
    python3 scripts/bench.py --modes golden raycast --runs 5
    python3 scripts/bench.py --scenes aneurism engine --modes golden
    python3 scripts/bench.py --modes cycle cycle:units=all   # what building every unit costs

A mode "cycle:KEY=VALUE[,KEY=VALUE...]" runs --mode cycle with those hardware overrides
(--hw KEY=VALUE, docs/cycle-model.md).
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The benchmark scenes (testbench/regress/<case>/scene.yaml), as the issues name them.
DEFAULT_SCENES = ["aneurism", "engine", "bonsai", "ct_head_headsq"]
LINE = re.compile(r"samples (\d+), host ([0-9.]+) s, ([0-9.e+]+) samples/s")


def run_once(vpsim, scene, mode, out):
    base, _, hw = mode.partition(":")
    cmd = [vpsim, "render", scene, "--mode", base, "-q", "--no-png", "-o", out]
    for kv in filter(None, hw.split(",")):
        cmd += ["--hw", kv]
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"bench: {' '.join(cmd)} failed ({res.returncode}):\n{res.stderr.strip()}")
    m = LINE.search(res.stdout)
    if not m:
        sys.exit(f"bench: no end-of-run line in the output of {' '.join(cmd)}:\n{res.stdout}")
    return int(m.group(1)), float(m.group(2)), float(m.group(3))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=DEFAULT_SCENES,
                    help="regression cases under testbench/regress, or scene file paths")
    ap.add_argument("--modes", nargs="+", default=["golden"], help="golden raycast functional cycle, or cycle:KEY=VALUE,... (hardware overrides)")
    ap.add_argument("--runs", type=int, default=5, help="runs per scene and mode (median reported)")
    ap.add_argument("--vpsim", default=os.path.join(ROOT, "build", "vpsim"))
    args = ap.parse_args()
    if not os.path.exists(args.vpsim):
        sys.exit(f"bench: {args.vpsim} not found; run scripts/setup.sh first")

    print(f"{'scene':<18} {'mode':<16} {'samples':>12} {'median s':>9} {'median samples/s':>17}  runs")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes:
            scene = name if name.endswith(".yaml") else os.path.join("testbench", "regress", name, "scene.yaml")
            for mode in args.modes:
                results = [run_once(args.vpsim, scene, mode, os.path.join(tmp, "bench.exr"))
                           for _ in range(args.runs)]
                rates = [r[2] for r in results]
                secs = [r[1] for r in results]
                print(f"{os.path.basename(os.path.dirname(scene)) or scene:<18} {mode:<16} "
                      f"{results[0][0]:>12} {statistics.median(secs):>9.3f} "
                      f"{statistics.median(rates):>17.4g}  {' '.join(f'{r:.3g}' for r in rates)}",
                      flush=True)


if __name__ == "__main__":
    main()
