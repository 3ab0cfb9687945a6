#!/usr/bin/env python3
"""scripts/sweep.py end to end on a LocalCluster of two workers: a 6-point sweep (2 scenes
x 3 configurations, cycle mode, one point with --reference golden), run first with
--max-points 2 (an interrupted sweep), then in full. Checks that the second run runs only
the 4 missing points (the finished ones keep their files untouched), that results.parquet
and results.csv hold 6 rows with the configuration, the counters, the error figures and
host time, that the counters are the ones stats.json holds (memory.channels as set, cycles
equal to the chip's), that a bad sweep file is refused with exit status 2 naming the
problem, and that scripts/report.py makes its HTML page from the sweep and a stats.json
(parsed with html.parser: each figure's <img> is a PNG data URI that decodes to a PNG).
Usage: sweep_test.py ROOT VPSIM (run with build/pyvenv/bin/python)"""
import base64
import json
import os
import subprocess
import sys
import tempfile
from html.parser import HTMLParser

import pandas as pd

ROOT, VPSIM = sys.argv[1], sys.argv[2]
SWEEP = os.path.join(ROOT, "scripts", "sweep.py")
failures = []


def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)


class Figures(HTMLParser):
    """<figure id=...><img src="data:image/png;base64,..."> -> {id: decoded PNG bytes}."""

    def __init__(self):
        super().__init__()
        self.current, self.found = None, {}

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "figure":
            self.current = a.get("id")
        elif tag == "img" and self.current:
            src = a.get("src", "")
            prefix = "data:image/png;base64,"
            data = base64.b64decode(src[len(prefix):]) if src.startswith(prefix) else b""
            self.found[self.current] = len(data) if data.startswith(b"\x89PNG\r\n\x1a\n") else 0


def report_figures(path):
    p = Figures()
    p.feed(open(path).read())
    return p.found


def sweep(path, *args):
    r = subprocess.run([sys.executable, SWEEP, path, "--vpsim", VPSIM, "--no-progress", *args],
                       capture_output=True, text=True)
    print(r.stdout + r.stderr)
    return r


with tempfile.TemporaryDirectory() as tmp:
    for name, kind in (("ball", "sphere"), ("head", "shepp-logan")):
        os.makedirs(os.path.join(tmp, name))
        with open(os.path.join(tmp, name, "scene.yaml"), "w") as f:
            f.write(f"volume: {{phantom: {{kind: {kind}, size: [24, 24, 24]}}}}\n"
                    "camera: {image: [32, 32], azimuth: 20}\n"
                    "classification: {table: {size: 256, points: [[0, 0, 0, 0, 0], "
                    "[1, 1, 1, 1, 0.5]]}}\n")
    sw = os.path.join(tmp, "t.yaml")
    out = os.path.join(tmp, "out")
    with open(sw, "w") as f:
        f.write(f"""name: t
output: {out}
scenes: [ball/scene.yaml, {{file: head/scene.yaml, name: head}}]
mode: cycle
workers: 2
fixed: {{hw: {{stats.epoch_cycles: 2000}}}}
list:
  - {{hw: {{memory.channels: 4}}}}
  - {{hw: {{memory.channels: 8}}, p: {{camera.image: [24, 24]}}}}
  - {{hw: {{memory.channels: 8}}, d: {{weight_bits: 8}}}}
""")
    r = sweep(sw, "--max-points", "2")
    pts = os.path.join(out, "points")
    first = {f: os.stat(os.path.join(pts, f)).st_mtime_ns for f in os.listdir(pts)}
    check(r.returncode == 0 and len(first) == 2, "an interrupted sweep (2 of 6) leaves 2 points")
    r = sweep(sw)
    check(r.returncode == 0 and "2 already done, 4 to run" in r.stdout,
          "the full run runs only the 4 missing points")
    after = {f: os.stat(os.path.join(pts, f)).st_mtime_ns for f in os.listdir(pts)}
    check(len(after) == 6 and all(after[f] == t for f, t in first.items()),
          "6 points, the first 2 untouched")
    r = sweep(sw)
    check(r.returncode == 0 and "6 already done, 0 to run" in r.stdout, "a third run runs nothing")
    df = pd.read_parquet(os.path.join(out, "results.parquet"))
    csv = pd.read_csv(os.path.join(out, "results.csv"))
    check(len(df) == 6 and len(csv) == 6 and list(df.columns) == list(csv.columns),
          "results.parquet and results.csv hold 6 rows and the same columns")
    for col in ("scene", "mode", "hw.memory.channels", "p.camera.image", "d.weight_bits",
                "cycles", "host.cpu_s", "host.wall_s", "stats.chip.cycles",
                "stats.memory.total.bytes_read", "stats.chip.samples_per_cycle",
                "stats.epochs.length"):
        check(col in df.columns, f"column {col}")
    if not failures:
        check(sorted(df["scene"].unique()) == ["ball", "head"], "both scenes")
        check((df["cycles"] == df["stats.chip.cycles"]).all(),
              "cycles of the end-of-run line equal stats.chip.cycles")
        four = df[df["hw.memory.channels"] == 4]
        check(len(four) == 2 and four["stats.memory.ch3.bytes_read"].gt(0).all()
              and four["stats.memory.ch4.bytes_read"].isna().all(),
              "4-channel points read on channels 0..3 only")
        check((df["stats.epochs.length"] == 2000).all(), "the fixed hw key reaches every point")
        check(df["host.cpu_s"].gt(0).all(), "host CPU time is measured")
        rec = json.load(open(os.path.join(pts, df["key"][0] + ".json")))
        check("per_epoch" in json.dumps(rec["stats"]["epochs"]),
              "a point's JSON keeps the epoch series")
        small = df[df["p.camera.image"] == "[24, 24]"]
        check(len(small) == 2 and (small["stats.chip.pixel_writer.pixels"] == 24 * 24).all(),
              "-p camera.image reaches vpsim")
    # scripts/report.py on the sweep (with a --plot) and on one point's stats.json: every
    # figure an <img> holding a PNG data URI that decodes to a PNG.
    stats_file = os.path.join(tmp, "one.stats.json")
    with open(stats_file, "w") as f:
        json.dump(json.load(open(os.path.join(pts, df["key"][0] + ".json")))["stats"], f)
    html_path = os.path.join(tmp, "report.html")
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "report.py"), out,
                        stats_file, "-o", html_path, "--plot",
                        "stats.memory.total.bytes_read:hw.memory.channels"],
                       capture_output=True, text=True)
    print(r.stdout + r.stderr)
    check(r.returncode == 0, "report.py writes the report")
    figures = report_figures(html_path) if r.returncode == 0 else {}
    for fid in ("plot-stats.memory.total.bytes_read-hw.memory.channels", "frame1-cycles",
                "frame1-bytes", "frame1-bandwidth", "frame1-samples", "frame1-highwater"):
        check(figures.get(fid, 0) > 1000, f"report figure {fid} is a non-empty PNG "
              f"({figures.get(fid, 0)} bytes)")
    check(any(k.startswith("point-") and k.endswith("-bandwidth") for k in figures),
          "the sweep's point has its frame figures")
    r = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "report.py"), out, "-o",
                        html_path, "--plot", "stats.no_such:hw.memory.channels"],
                       capture_output=True, text=True)
    check(r.returncode == 2 and "no column 'stats.no_such'" in r.stderr,
          "report.py refuses an unknown column")
    # Error figures with --reference golden.
    ref = os.path.join(tmp, "ref.yaml")
    with open(ref, "w") as f:
        f.write(f"scenes: [ball/scene.yaml]\nmodes: [functional]\nreference: golden\n"
                f"grid: {{d: {{weight_bits: [6, 12]}}}}\noutput: {tmp}/ref\nworkers: 1\n")
    r = sweep(ref)
    rdf = pd.read_parquet(os.path.join(tmp, "ref", "results.parquet"))
    check(r.returncode == 0 and len(rdf) == 2 and rdf["error.rmse_lsb"].notna().all(),
          "reference golden: error columns")
    if r.returncode == 0 and len(rdf) == 2:
        e = rdf.set_index("d.weight_bits")["error.rmse_lsb"]
        check(e[6] > e[12], f"6-bit weights are further from the golden ({e[6]:.3f} > "
              f"{e[12]:.3f} LSB)")
    # A grid whose values mix kinds (text and numbers): one text column in the table.
    mixed = os.path.join(tmp, "mixed.yaml")
    with open(mixed, "w") as f:
        f.write(f"scenes: [ball/scene.yaml]\nmodes: [cycle]\n"
                f"grid: {{hw: {{space_leaping.block: ['off', 4]}}}}\noutput: {tmp}/mixed\n"
                f"workers: 1\n")
    r = sweep(mixed)
    mpath = os.path.join(tmp, "mixed", "results.parquet")
    check(r.returncode == 0 and os.path.exists(mpath), f"a mixed-kind grid: {r.stderr[-300:]}")
    if os.path.exists(mpath):
        mdf = pd.read_parquet(mpath)
        check(sorted(mdf["hw.space_leaping.block"]) == ["4", "off"],
              "a mixed-kind grid column is written as text")
    # Refusals.
    for text, needle in (("scenes: [ball/scene.yaml]\nbogus: 1\n", "unknown key"),
                         ("scenes: [nothere.yaml]\n", "not found"),
                         ("scenes: [ball/scene.yaml]\nmodes: [fast]\n", "modes must be"),
                         ("scenes: [ball/scene.yaml]\ngrid: {hw: {pipelines: 4}}\n",
                          "non-empty list"),
                         ("scenes: [ball/scene.yaml]\nmodes: [golden]\nlist: [{hw: {a: 1}}]\n",
                          "need mode cycle"),
                         ("scenes: [ball/scene.yaml\n", "malformed YAML")):
        with open(sw, "w") as f:
            f.write(text)
        r = sweep(sw)
        check(r.returncode == 2 and needle in r.stderr, f"refused: {needle}")
    # A point vpsim refuses fails the sweep (exit 1) and is not recorded as done.
    with open(sw, "w") as f:
        f.write(f"scenes: [ball/scene.yaml]\noutput: {tmp}/bad\nworkers: 1\n"
                "list: [{hw: {no_such_key: 1}}]\n")
    r = sweep(sw)
    check(r.returncode == 1 and "UnknownKey" in r.stdout + r.stderr
          and not os.listdir(os.path.join(tmp, "bad", "points"))
          and len(os.listdir(os.path.join(tmp, "bad", "failed"))) == 1,
          "a failing point exits 1, is kept under failed/ and not under points/")

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
