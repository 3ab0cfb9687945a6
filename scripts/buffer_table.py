#!/usr/bin/env python3
"""High-water marks of the chip's on-chip memories on the regression scenes.

Renders every scene under testbench/regress (whose data is present) in --mode cycle with the
default hardware (or -c/--hw as given), reads each run's stats.json and prints, per scene and
as the maximum over the scenes, the occupancy high-water mark of every on-chip memory against
its size, the section size the planner chose, and the read queue's high-water mark. The table
in docs/cycle-model.md ("On-chip memories") is this script's output.

    python3 scripts/buffer_table.py [--hw KEY=VALUE ...] [--scenes NAME ...]
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# (stats key, label, capacity key or None, unit)
BUFFERS = [
    ("chip.sram.voxel_slice.high_water", "voxel slice buffer", "words"),
    ("chip.sram.zslice.high_water", "z-slice buffer", "voxels"),
    ("chip.sram.accumulators.high_water", "ray accumulators", "rays"),
    ("chip.voxel_stepper.queue_high_water", "read request queue", "bursts"),
]


def value(stats, key):
    node = stats
    for part in key.split("."):
        node = node[part]
    return node["value"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vpsim", default=os.path.join(ROOT, "build", "vpsim"))
    ap.add_argument("--hw", nargs="*", default=[], help="hardware overrides KEY=VALUE")
    ap.add_argument("--scenes", nargs="*", help="regression case names (default: all)")
    args = ap.parse_args()
    regress = os.path.join(ROOT, "testbench", "regress")
    names = args.scenes or sorted(os.listdir(regress))
    rows, missing = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            scene = os.path.join(regress, name, "scene.yaml")
            stats_path = os.path.join(tmp, name + ".json")
            cmd = [args.vpsim, "render", scene, "--mode", "cycle", "--no-png", "-o",
                   os.path.join(tmp, name + ".exr"), "--stats", stats_path]
            for kv in args.hw:
                cmd += ["--hw", kv]
            res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            if res.returncode != 0:
                if "FileNotFound" in res.stderr or "not found" in res.stderr:
                    missing.append(name)
                    continue
                sys.exit(f"buffer_table: {' '.join(cmd)} failed:\n{res.stderr}")
            stats = json.load(open(stats_path))
            m = re.search(r"sections of (\d+)x(\d+) rays", res.stdout)
            section = f"{m.group(1)}x{m.group(2)}" if m else "?"
            rows.append((name, section, [value(stats, k) for k, _, _ in BUFFERS]))
    header = ["scene", "section"] + [f"{label} ({unit})" for _, label, unit in BUFFERS]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for name, section, vals in rows:
        print(f"| {name} | {section} | " + " | ".join(str(v) for v in vals) + " |")
    if rows:
        peaks = [max(r[2][i] for r in rows) for i in range(len(BUFFERS))]
        print("| **maximum** | | " + " | ".join(f"**{p}**" for p in peaks) + " |")
    if missing:
        print(f"\n(data missing for: {', '.join(missing)})")


if __name__ == "__main__":
    main()
