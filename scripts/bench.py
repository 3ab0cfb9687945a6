#!/usr/bin/env python3
"""vpsim benchmark: fixed scenes, simulated samples per host CPU second, median of N runs.

Runs `build/vpsim render SCENE --mode MODE -q --no-png` N times per (scene, mode), reads the
end-of-run line the executable prints ("... samples S, host T s (C s CPU), R samples/s per
CPU second ...") and prints a table of medians. Golden, raycast and functional run with
--threads 1 (or --threads N), so these are one-thread figures; the rate is per CPU second of the render (setup and volume load
excluded) because the machine may be shared.

    python3 scripts/bench.py                        # default scenes, golden mode, 5 runs
    python3 scripts/bench.py --modes golden functional cycle --runs 5
    python3 scripts/bench.py --scenes aneurism engine --modes golden
    python3 scripts/bench.py --modes cycle cycle:units=all   # what building every unit costs
    python3 scripts/bench.py --modes cycle --against OTHER/vpsim   # two builds side by side

A mode "cycle:KEY=VALUE[,KEY=VALUE...]" runs --mode cycle with those hardware overrides
(--hw KEY=VALUE, docs/cycle-model.md). With --against, every run of this build is followed
by the same run of the other one (interleaved, so both see the same machine load); the
other build's end-of-run line may be the older form without the CPU time, in which case
its whole-process CPU time (setup and load included, from the operating system) is used
for both builds and the table says so.
"""
import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The benchmark scenes (testbench/regress/<case>/scene.yaml), as the issues name them.
DEFAULT_SCENES = ["aneurism", "engine", "bonsai", "ct_head_headsq"]
LINE_CPU = re.compile(r"samples (\d+), host ([0-9.]+) s \(([0-9.]+) s CPU\)")
LINE_OLD = re.compile(r"samples (\d+), host ([0-9.]+) s, ")


def has_threads_option(vpsim):
    """Whether this vpsim has --threads (older builds are single-threaded without it)."""
    res = subprocess.run([vpsim, "render", "--help"], capture_output=True, text=True)
    return "--threads" in res.stdout


def run_once(vpsim, scene, mode, out, threads=None):
    """(samples, frame CPU seconds or None, whole-process CPU seconds)."""
    base, _, hw = mode.partition(":")
    cmd = [vpsim, "render", scene, "--mode", base, "-q", "--no-png", "-o", out]
    if threads is not None and base != "cycle":
        cmd += ["--threads", str(threads)]
    for kv in filter(None, hw.split(",")):
        cmd += ["--hw", kv]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    process_cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if res.returncode != 0:
        sys.exit(f"bench: {' '.join(cmd)} failed ({res.returncode}):\n{res.stderr.strip()}")
    m = LINE_CPU.search(res.stdout)
    if m:
        return int(m.group(1)), float(m.group(3)), process_cpu
    m = LINE_OLD.search(res.stdout)
    if not m:
        sys.exit(f"bench: no end-of-run line in the output of {' '.join(cmd)}:\n{res.stdout}")
    return int(m.group(1)), None, process_cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenes", nargs="+", default=DEFAULT_SCENES,
                    help="regression cases under testbench/regress, or scene file paths")
    ap.add_argument("--modes", nargs="+", default=["golden"], help="golden raycast functional cycle, or cycle:KEY=VALUE,... (hardware overrides)")
    ap.add_argument("--runs", type=int, default=5, help="runs per scene and mode (median reported)")
    ap.add_argument("--vpsim", default=os.path.join(ROOT, "build", "vpsim"))
    ap.add_argument("--against", help="another vpsim executable, run interleaved with this one")
    ap.add_argument("--threads", type=int, default=1,
                    help="--threads for golden, raycast and functional (default 1; builds without the option run one)")
    args = ap.parse_args()
    for exe in [args.vpsim] + ([args.against] if args.against else []):
        if not os.path.exists(exe):
            sys.exit(f"bench: {exe} not found; run scripts/setup.sh first")

    builds = [("this", args.vpsim)] + ([("against", args.against)] if args.against else [])
    threads = {b: args.threads if has_threads_option(exe) else None for b, exe in builds}
    print(f"{'scene':<18} {'mode':<16} {'build':<8} {'samples':>12} {'median CPU s':>13} "
          f"{'median samples/CPU s':>21}  runs (samples per CPU second)")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenes:
            scene = name if name.endswith(".yaml") else os.path.join("testbench", "regress", name, "scene.yaml")
            for mode in args.modes:
                results = {b: [] for b, _ in builds}
                for _ in range(args.runs):
                    for b, exe in builds:
                        results[b].append(run_once(exe, scene, mode, os.path.join(tmp, f"{b}.exr"), threads[b]))
                # Frame CPU time when every build prints it, else whole-process CPU for all.
                frame = all(r[1] is not None for rs in results.values() for r in rs)
                for b, _ in builds:
                    rs = results[b]
                    cpu = [r[1] if frame else r[2] for r in rs]
                    rates = [r[0] / c if c > 0 else 0.0 for r, c in zip(rs, cpu)]
                    what = "" if frame else " (whole-process CPU)"
                    print(f"{os.path.basename(os.path.dirname(scene)) or scene:<18} {mode:<16} {b:<8} "
                          f"{rs[0][0]:>12} {statistics.median(cpu):>13.3f} "
                          f"{statistics.median(rates):>21.4g}  {' '.join(f'{r:.3g}' for r in rates)}{what}",
                          flush=True)


if __name__ == "__main__":
    main()
