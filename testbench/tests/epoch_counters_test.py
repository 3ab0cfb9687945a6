#!/usr/bin/env python3
"""Epoch counters of stats.json (--hw stats.epoch_cycles, docs/cycle-model.md):
- they change no other counter: every counter and formula is the same with epochs of 1000
  cycles, the default 10000, and none (0);
- each series sums to its frame counter (samples, bytes read and written per channel);
- the count is ceil(frame cycles / length), the last epoch is the remainder;
- no epoch exceeds what the hardware can do in it: pipelines x length samples, and a
  channel's peak (16-bit DDR: 4 bytes per memory clock) over the epoch plus one burst that
  may straddle its end.
Usage: epoch_counters_test.py VPSIM"""
import json
import math
import os
import subprocess
import sys
import tempfile

VPSIM = sys.argv[1]
failures = []


def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)


def leaves(node, prefix=""):
    if isinstance(node, dict) and "unit" in node and "description" in node:
        yield prefix, node
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from leaves(v, f"{prefix}.{k}" if prefix else k)


with tempfile.TemporaryDirectory() as tmp:
    scene = os.path.join(tmp, "s.yaml")
    with open(scene, "w") as f:
        f.write("volume: {phantom: {kind: shepp-logan, size: [32, 32, 32]}}\n"
                "camera: {image: [48, 48], azimuth: 25, elevation: 15}\n"
                "classification: {table: {size: 256, points: [[0, 0, 0, 0, 0], "
                "[1, 1, 1, 1, 0.3]]}}\n")
    runs = {}
    for length in (1000, 10000, 0):
        stats = os.path.join(tmp, f"stats{length}.json")
        args = [VPSIM, "render", scene, "-m", "cycle", "-q", "--no-png", "-o",
                os.path.join(tmp, "o.exr"), "--stats", stats]
        if length != 10000:
            args += ["--hw", f"stats.epoch_cycles={length}"]
        r = subprocess.run(args, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"FAIL: {' '.join(args)}: {r.stderr}")
        runs[length] = json.load(open(stats))

    def counters(j):
        return {k: v.get("value") for k, v in leaves({k: v for k, v in j.items() if k != "epochs"})}

    base = counters(runs[0])
    for length in (1000, 10000):
        diff = [k for k, v in counters(runs[length]).items() if base.get(k) != v]
        check(not diff and len(base) > 50,
              f"epochs of {length} cycles change no counter ({len(base)} compared; differ: "
              f"{diff[:5]})")
    check(runs[0]["epochs"]["count"]["value"] == 0, "stats.epoch_cycles=0 records no epoch")

    s = runs[1000]
    e = s["epochs"]
    cycles = s["chip"]["cycles"]["value"]
    L = e["length"]["value"]
    n = e["count"]["value"]
    check(L == 1000 and n == math.ceil(cycles / L),
          f"{n} epochs of {L} cycles for a frame of {cycles} cycles")
    check(e["last_length"]["value"] == cycles - (n - 1) * L, "the last epoch is the remainder")
    samples = e["chip"]["samples"]["per_epoch"]
    check(len(samples) == n and sum(samples) == s["chip"]["samples"]["processed"]["value"],
          "samples per epoch sum to chip.samples.processed")
    pipes = sum(1 for k in s["chip"] if k.startswith("pipe"))
    check(max(samples) <= pipes * L, f"no epoch has more than {pipes} x {L} samples")
    check(sum(1 for x in samples if x > 0) > 1, "samples spread over several epochs")
    mem = s["memory"]
    tck_ps = 7500  # the default part DDR-266-75E: 133 MHz (memory/ddr/ddr_timing.cpp)
    core_ps = 4000  # 250 MHz
    peak = 4 * L * core_ps / tck_ps + 16  # bytes per epoch per channel, plus one burst
    channels = [k for k in mem if k.startswith("ch")]
    for ch in channels:
        for what in ("bytes_read", "bytes_written"):
            series = e["memory"][ch][what]["per_epoch"]
            check(len(series) == n and sum(series) == mem[ch][what]["value"],
                  f"{ch}.{what} per epoch sums to the frame's {mem[ch][what]['value']}")
            check(max(series) <= peak, f"{ch}.{what}: no epoch above the channel's peak "
                  f"({max(series)} <= {peak:.0f} bytes)")
    check(len(channels) == 8, "eight channels have epoch series")

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
