#!/usr/bin/env python3
"""One self-contained HTML page (matplotlib figures embedded as PNG data URIs) from sweep
results and/or cycle runs' stats.json files.

    scripts/report.py INPUT... -o report.html [--plot Y:X]... [--point KEY]

INPUT is a sweep output folder (holding results.parquet and points/), a results.parquet or
results.csv, or a stats.json of `vpsim render --mode cycle --stats`. For each frame (a
stats.json, or the first point of a sweep, or --point KEY): cycles and stall breakdown per
unit, bytes per channel and DDR efficiency, bandwidth over the frame and samples per cycle
(epoch counters), buffer high-water marks. For a sweep: error against run time (with
`reference: golden` points), and counters against parameters with one line per scene:
every --plot Y:X (column names of the results table, e.g. stats.chip.cycles:hw.memory.channels),
by default stats.chip.cycles and stats.chip.samples_per_cycle against each parameter the
sweep varies. docs/exploration.md describes the figures.
"""

import argparse
import base64
import html
import io
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep import reexec_in_venv  # noqa: E402  (the same venv as sweep.py)


class ReportError(Exception):
    pass


UNITS = ("voxel_stepper", "zinterp", "sample_stepper", "pixel_writer")
CAUSES = ("busy", "stall_memory", "stall_buffer_full", "stall_downstream",
          "stall_section_switch", "stall_upstream", "stall_hazard", "stall_terminated", "idle")


def value(stats, name):
    node = stats
    for part in name.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node.get("value") if isinstance(node, dict) else None


def figure_png(fig):
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


class Page:
    def __init__(self, title):
        self.parts = [f"<h1>{html.escape(title)}</h1>"]
        self.figures = 0

    def heading(self, text):
        self.parts.append(f"<h2>{html.escape(text)}</h2>")

    def text(self, text):
        self.parts.append(f"<p>{html.escape(text)}</p>")

    def figure(self, fig, caption, fid):
        png = figure_png(fig)
        self.figures += 1
        self.parts.append(f'<figure id="{html.escape(fid)}"><img alt="{html.escape(caption)}" '
                          f'src="data:image/png;base64,{png}"><figcaption>'
                          f"{html.escape(caption)}</figcaption></figure>")

    def html(self):
        style = ("body{font-family:sans-serif;max-width:1100px;margin:auto}"
                 "figure{display:inline-block;margin:8px}img{max-width:520px}")
        return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>vpsim report</title>"
                f"<style>{style}</style></head><body>" + "\n".join(self.parts) + "</body></html>\n")


def frame_figures(page, stats, label, fid):
    """The per-frame figures of one stats.json."""
    import matplotlib.pyplot as plt
    import numpy as np
    chip, mem = stats.get("chip", {}), stats.get("memory", {})
    cycles = value(stats, "chip.cycles")
    if cycles is None:
        raise ReportError(f"{label}: not a cycle run's stats.json (no chip.cycles)")
    page.heading(f"Frame: {label}")
    page.text(f"{cycles} cycles, {value(stats, 'chip.samples.processed')} samples, "
              f"{value(stats, 'chip.samples_per_cycle'):.3f} samples per cycle, DDR efficiency "
              f"{value(stats, 'chip.ddr_efficiency'):.3f} of "
              f"{value(stats, 'memory.peak_bandwidth'):.2f} GB/s peak")
    # Cycles and stall breakdown per unit.
    units = [u for u in UNITS if u in chip] + sorted(
        (k for k in chip if k.startswith("pipe") and k[4:].isdigit()), key=lambda k: int(k[4:]))
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(units) + 1.5))
    left = np.zeros(len(units))
    for cause in CAUSES:
        v = np.array([float(value(stats, f"chip.{u}.{cause}") or 0) for u in units])
        if v.any():
            ax.barh(units, v, left=left, label=cause)
            left += v
    ax.set_xlabel("core cycles")
    ax.invert_yaxis()
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title("cycles per unit: work and stalls")
    page.figure(fig, f"{label}: cycles and stall breakdown per unit", f"{fid}-cycles")
    # Bytes per channel.
    chans = sorted((k for k in mem if k.startswith("ch") and k[2:].isdigit()),
                   key=lambda k: int(k[2:]))
    fig, ax = plt.subplots(figsize=(7, 3))
    x = np.arange(len(chans))
    rd = [value(stats, f"memory.{c}.bytes_read") or 0 for c in chans]
    wr = [value(stats, f"memory.{c}.bytes_written") or 0 for c in chans]
    ax.bar(x, rd, label="read")
    ax.bar(x, wr, bottom=rd, label="written")
    ax.set_xticks(x, chans)
    ax.set_ylabel("bytes")
    ax.legend(fontsize=8)
    ax.set_title(f"bytes per channel (DDR efficiency {value(stats, 'chip.ddr_efficiency'):.3f})")
    page.figure(fig, f"{label}: bytes per channel and DDR efficiency", f"{fid}-bytes")
    # Epochs: bandwidth over the frame and samples per cycle.
    ep = stats.get("epochs", {})
    n = value(ep, "count") or 0
    if n:
        L = value(ep, "length")
        last = value(ep, "last_length")
        lengths = np.array([L] * (n - 1) + [last], dtype=float)
        t = np.cumsum(lengths) - lengths / 2
        core_mhz = cycles / (value(stats, "chip.frame_ps") * 1e-6) if value(
            stats, "chip.frame_ps") else 250.0
        secs = lengths / (core_mhz * 1e6)
        fig, ax = plt.subplots(figsize=(7, 3))
        total = np.zeros(n)
        for c in chans:
            b = np.array(ep["memory"][c]["bytes_read"]["per_epoch"], dtype=float) + np.array(
                ep["memory"][c]["bytes_written"]["per_epoch"], dtype=float)
            total += b
            ax.plot(t, b / secs / 1e9, lw=0.8, alpha=0.6, drawstyle="steps-mid")
        ax.plot(t, total / secs / 1e9, color="k", lw=1.5, marker=".", drawstyle="steps-mid",
                label="all channels")
        ax.axhline(value(stats, "memory.peak_bandwidth"), color="r", ls="--", lw=1, label="peak")
        ax.set_xlabel("core cycle")
        ax.set_ylabel("GB/s")
        ax.legend(fontsize=8)
        ax.set_title(f"bandwidth over the frame (epochs of {L} cycles; thin: channels)")
        page.figure(fig, f"{label}: bandwidth over the frame", f"{fid}-bandwidth")
        fig, ax = plt.subplots(figsize=(7, 3))
        s = np.array(ep["chip"]["samples"]["per_epoch"], dtype=float)
        ax.plot(t, s / lengths, marker=".", drawstyle="steps-mid")
        ax.axhline(len([u for u in units if u.startswith("pipe")]), color="r", ls="--", lw=1,
                   label="pipelines (peak)")
        ax.set_xlabel("core cycle")
        ax.set_ylabel("samples per cycle")
        ax.legend(fontsize=8)
        ax.set_title("samples per cycle over the frame")
        page.figure(fig, f"{label}: samples per cycle", f"{fid}-samples")
    # Buffer high-water marks (fraction of capacity where the size is known).
    marks = []

    def walk(node, prefix):
        for k, v in node.items():
            name = f"{prefix}.{k}" if prefix else k
            if isinstance(v, dict) and "value" in v and k == "high_water":
                marks.append((prefix, v["value"], v["unit"]))
            elif isinstance(v, dict) and "unit" not in v:
                walk(v, name)
    walk(chip, "chip")
    for k in ("queue_high_water",):
        if value(stats, f"chip.voxel_stepper.{k}") is not None:
            marks.append(("chip.voxel_stepper.queue", value(stats, f"chip.voxel_stepper.{k}"),
                          "bursts"))
    if marks:
        fig, ax = plt.subplots(figsize=(7, 0.3 * len(marks) + 1.2))
        ax.barh([m[0] for m in marks], [m[1] for m in marks])
        for i, m in enumerate(marks):
            ax.text(m[1], i, f" {m[1]} {m[2]}", va="center", fontsize=7)
        ax.set_xscale("symlog")
        ax.invert_yaxis()
        ax.set_title("buffer high-water marks")
        page.figure(fig, f"{label}: buffer high-water marks", f"{fid}-highwater")


def load_results(path):
    import pandas as pd
    folder = None
    if os.path.isdir(path):
        folder = path
        path = os.path.join(path, "results.parquet")
    if not os.path.exists(path):
        raise ReportError(f"no such file '{path}'")
    df = pd.read_parquet(path) if path.endswith(".parquet") else pd.read_csv(path)
    if "key" not in df.columns or "scene" not in df.columns:
        raise ReportError(f"{path}: not a sweep results table (no key/scene columns)")
    return df, folder or os.path.dirname(os.path.abspath(path))


def sort_key(v):
    try:
        return (0, float(v), ())
    except (TypeError, ValueError):
        return (1, 0.0, tuple(float(n) for n in re.findall(r"-?\d+(?:\.\d+)?", str(v))))


def swept_parameters(df):
    return [c for c in df.columns if c.split(".")[0] in ("hw", "p", "d")
            and df[c].nunique(dropna=True) > 1]


def sweep_figures(page, df, folder, plots, point, title):
    import matplotlib.pyplot as plt
    page.heading(f"Sweep: {title} ({len(df)} points, {df['scene'].nunique()} scenes)")
    # Error against run time.
    if "error.rmse_lsb" in df.columns and df["error.rmse_lsb"].notna().any():
        e = df[df["error.rmse_lsb"].notna()]
        fig, ax = plt.subplots(figsize=(7, 4))
        tcol = "host.frame_cpu_s" if "host.frame_cpu_s" in e.columns else "host.cpu_s"
        for scene, g in e.groupby("scene"):
            g = g.sort_values(tcol)
            ax.plot(g[tcol], g["error.rmse_lsb"], "o-", label=str(scene))
        ax.set_xlabel(f"{tcol} (s)")
        ax.set_ylabel("RMSE against the golden (LSB)")
        ax.set_yscale("log")
        ax.legend(fontsize=8)
        ax.set_title("error against run time")
        page.figure(fig, f"{title}: error against run time", "error-vs-runtime")
    if not plots:
        ys = [y for y in ("stats.chip.cycles", "stats.chip.samples_per_cycle")
              if y in df.columns and df[y].notna().any()] or ["host.cpu_s"]
        plots = [(y, x) for x in swept_parameters(df) for y in ys]
    for y, x in plots:
        for c in (x, y):
            if c not in df.columns:
                raise ReportError(f"--plot {y}:{x}: no column '{c}' in the results (columns: "
                                  f"{', '.join(list(df.columns)[:30])}, ...)")
        fig, ax = plt.subplots(figsize=(7, 4))
        others = [c for c in swept_parameters(df) if c != x]
        # Numbers on a numeric axis; other values (lists such as [128, 128]) as categories in
        # the order of their numbers.
        order = sorted(df[x].dropna().unique(), key=sort_key)
        numeric = all(sort_key(v)[0] == 0 for v in order)
        if not numeric:
            ax.set_xticks(range(len(order)), [str(v) for v in order], fontsize=7)
        for (scene, *rest), g in df.groupby(["scene"] + others, dropna=False):
            agg = g.groupby(x, dropna=False)[y].median()
            vals = [v for v in order if v in agg.index]
            xs = [float(v) for v in vals] if numeric else [order.index(v) for v in vals]
            label = str(scene) + "".join(f", {o}={v}" for o, v in zip(others, rest))
            ax.plot(xs, [agg[v] for v in vals], "o-", label=label)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        ax.set_title(f"{y} against {x}")
        page.figure(fig, f"{title}: {y} against {x}, one line per scene", f"plot-{y}-{x}")
    # The per-frame figures of one point.
    key = point or df["key"].iloc[0]
    pj = os.path.join(folder, "points", f"{key}.json")
    if os.path.exists(pj):
        with open(pj) as f:
            rec = json.load(f)
        if "stats" in rec:
            frame_figures(page, rec["stats"], f"point {key} ({rec['scene']}, {rec['command']})",
                          f"point-{key}")
    elif point:
        raise ReportError(f"--point {point}: no {pj}")


def main():
    reexec_in_venv(("matplotlib", "pandas", "pyarrow"))
    import matplotlib
    matplotlib.use("Agg")
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+", help="sweep folders, results tables, stats.json files")
    ap.add_argument("-o", "--output", required=True, help="HTML file to write")
    ap.add_argument("--plot", action="append", default=[], metavar="Y:X",
                    help="a counter (results column) against a parameter, one line per scene")
    ap.add_argument("--point", help="sweep point KEY whose frame figures are shown")
    a = ap.parse_args()
    page = Page("vpsim report")
    try:
        plots = []
        for p in a.plot:
            if p.count(":") != 1:
                raise ReportError(f"--plot {p}: expected Y:X")
            plots.append(tuple(p.split(":")))
        for i, path in enumerate(a.inputs):
            if path.endswith(".json"):
                try:
                    with open(path) as f:
                        stats = json.load(f)
                except (OSError, json.JSONDecodeError) as e:
                    raise ReportError(f"cannot read '{path}': {e}")
                frame_figures(page, stats, os.path.basename(path), f"frame{i}")
            else:
                df, folder = load_results(path)
                sweep_figures(page, df, folder, list(plots), a.point, os.path.basename(
                    os.path.normpath(folder)))
    except ReportError as e:
        print(f"report.py: error: {e}", file=sys.stderr)
        return 2
    with open(a.output, "w") as f:
        f.write(page.html())
    print(f"wrote {a.output}: {page.figures} figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
