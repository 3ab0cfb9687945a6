#!/usr/bin/env python3
"""Run a sweep of vpsim renders on Dask: scenes x modes x configurations x repeats.

    scripts/sweep.py SWEEP.yaml [-o OUT] [--workers N] [--cluster local|ADDRESS|slurm]
                     [--max-points N] [--vpsim PATH] [--dry-run]

Every point is one `vpsim render SCENE --mode MODE --stats ... [--hw k=v] [-p k=v] [-d k=v]
[--reference golden]` subprocess, run inside a Dask task: on a LocalCluster by default (one
single-threaded worker per core, in-process, no network port), on a running scheduler when
`cluster` is its address, or on Slurm through dask-jobqueue (`cluster: slurm`). A finished
point is written atomically to OUT/points/KEY.json, KEY being a hash of the point's
configuration, and is not run again: an interrupted sweep resumes where it stopped. At the
end every finished point of the sweep is gathered into OUT/results.parquet and
OUT/results.csv (one row per point: configuration, every stats.json counter and formula,
error figures, host time). docs/exploration.md describes the sweep file.
Exit status: 0 every point done, 1 some point failed (OUT/failed/KEY.json says why), 2 a
refused sweep file, 130 interrupted (Ctrl-C or SIGTERM: the running vpsim processes are
stopped, finished points stay recorded).
"""

import argparse
import hashlib
import itertools
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV_PYTHON = os.path.join(ROOT, "build", "pyvenv", "bin", "python")


def reexec_in_venv(modules=("dask.distributed", "pandas", "pyarrow", "tqdm", "yaml")):
    """The packages of scripts/requirements.txt live in build/pyvenv (scripts/setup.sh): run
    this script again under that venv's python when one of `modules` does not import."""
    import importlib
    try:
        for m in modules:
            importlib.import_module(m)
    except ImportError as e:
        venv = os.path.dirname(os.path.dirname(VENV_PYTHON))
        if os.path.exists(VENV_PYTHON) and os.path.realpath(sys.prefix) != os.path.realpath(
                venv) and not os.environ.get("VPSIM_NO_REEXEC"):
            os.environ["VPSIM_NO_REEXEC"] = "1"
            os.execv(VENV_PYTHON, [VENV_PYTHON] + sys.argv)
        sys.exit(f"{os.path.basename(sys.argv[0])}: {e}; run scripts/setup.sh (it installs "
                 "scripts/requirements.txt into build/pyvenv)")


class SweepError(Exception):
    pass


SWEEP_KEYS = {"name", "output", "scenes", "modes", "mode", "fixed", "grid", "list", "repeats",
              "reference", "cluster", "workers", "slurm", "timeout"}
AXES = ("hw", "p", "d")
MODES = ("golden", "raycast", "functional", "cycle")


def value_text(v):
    """A sweep value as vpsim's key=value text (lists as YAML flow lists)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


def find_path(path, base):
    """Relative to the working directory first, then to the sweep file's folder and parents."""
    if os.path.isabs(path) or os.path.exists(path):
        return os.path.abspath(path)
    d = os.path.abspath(base)
    while True:
        cand = os.path.join(d, path)
        if os.path.exists(cand):
            return cand
        if os.path.dirname(d) == d:
            raise SweepError(f"scene file '{path}' not found (from the working directory or "
                             f"'{base}' and its parents)")
        d = os.path.dirname(d)


def axis_map(where, node):
    if node is None:
        return {}
    if not isinstance(node, dict):
        raise SweepError(f"{where} must be a map of hw/p/d")
    bad = set(node) - set(AXES)
    if bad:
        raise SweepError(f"{where}: unknown key(s) {sorted(bad)} (expected hw, p, d)")
    out = {}
    for axis in AXES:
        m = node.get(axis) or {}
        if not isinstance(m, dict):
            raise SweepError(f"{where}.{axis} must be a map of parameter: value")
        for k, v in m.items():
            out[(axis, str(k))] = v
    return out


def load_sweep(path):
    import yaml
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise SweepError(f"cannot read sweep file '{path}': {e.strerror}")
    except yaml.YAMLError as e:
        raise SweepError(f"{path}: malformed YAML: {e}")
    if not isinstance(doc, dict):
        raise SweepError(f"{path}: the top level must be a map")
    unknown = set(doc) - SWEEP_KEYS
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {sorted(unknown)} (known: "
                         f"{', '.join(sorted(SWEEP_KEYS))})")
    base = os.path.dirname(os.path.abspath(path))
    scenes = []
    if not isinstance(doc.get("scenes"), list) or not doc["scenes"]:
        raise SweepError(f"{path}: 'scenes' must list at least one scene")
    for i, s in enumerate(doc["scenes"]):
        if isinstance(s, str):
            s = {"file": s}
        if not isinstance(s, dict) or "file" not in s or set(s) - {"file", "name", "p", "hw"}:
            raise SweepError(f"{path}: scenes[{i}] must be a path or a map with file, and "
                             "optionally name, p and hw")
        file = find_path(str(s["file"]), base)
        name = str(s.get("name") or os.path.basename(os.path.dirname(file)))
        extra = axis_map(f"scenes[{i}]", {k: s[k] for k in ("p", "hw") if k in s})
        with open(file, "rb") as f:
            sha = hashlib.sha256(f.read()).hexdigest()
        scenes.append({"name": name, "file": file, "sha256": sha, "fixed": extra})
    names = [s["name"] for s in scenes]
    if len(set(names)) != len(names):
        raise SweepError(f"{path}: scene names repeat ({names}); give each a name")
    modes = doc.get("modes", [doc.get("mode", "cycle")])
    if not isinstance(modes, list) or not modes or any(m not in MODES for m in modes):
        raise SweepError(f"{path}: modes must be a list of {', '.join(MODES)}, got {modes}")
    fixed = axis_map("fixed", doc.get("fixed"))
    grid = axis_map("grid", doc.get("grid"))
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            raise SweepError(f"{path}: grid.{k[0]}.{k[1]} must be a non-empty list of values")
    configs = []
    keys = list(grid)
    for combo in itertools.product(*(grid[k] for k in keys)):
        configs.append(dict(zip(keys, combo)))
    if "list" in doc:
        if not isinstance(doc["list"], list) or not doc["list"]:
            raise SweepError(f"{path}: 'list' must be a non-empty list of points (hw/p/d maps)")
        listed = [axis_map(f"list[{i}]", e) for i, e in enumerate(doc["list"])]
        # A grid and a list: every listed point at every grid point.
        configs = [{**c, **l} for c in configs for l in listed]
    repeats = doc.get("repeats", 1)
    if not isinstance(repeats, int) or not 1 <= repeats <= 1000:
        raise SweepError(f"{path}: repeats must be an integer in 1..1000, got {repeats!r}")
    reference = doc.get("reference")
    if reference not in (None, "golden"):
        raise SweepError(f"{path}: reference must be golden (or absent), got {reference!r}")
    timeout = doc.get("timeout", 3600)
    if not isinstance(timeout, (int, float)) or timeout <= 0:
        raise SweepError(f"{path}: timeout must be a positive number of seconds")
    points = []
    for scene in scenes:
        for mode in modes:
            if reference and mode not in ("functional", "cycle"):
                raise SweepError(f"{path}: reference golden needs functional or cycle modes")
            for cfg in configs:
                for rep in range(repeats):
                    params = {**fixed, **scene["fixed"], **cfg}
                    if mode != "cycle" and any(a == "hw" for a, _ in params):
                        raise SweepError(f"{path}: --hw parameters need mode cycle ({mode})")
                    points.append(make_point(scene, mode, params, rep, reference))
    keys = [p["key"] for p in points]
    if len(set(keys)) != len(keys):
        raise SweepError(f"{path}: the sweep lists the same point twice")
    return doc, points


def make_point(scene, mode, params, repeat, reference):
    cfg = {f"{a}.{k}": v for (a, k), v in sorted(params.items())}
    ident = {"scene": scene["file"], "scene_sha256": scene["sha256"], "mode": mode,
             "config": {k: value_text(v)
             for k, v in cfg.items()}, "repeat": repeat, "reference": reference}
    key = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:16]
    args = []
    for (a, k), v in sorted(params.items()):
        args += [{"hw": "--hw", "p": "-p", "d": "-d"}[a], f"{k}={value_text(v)}"]
    return {"key": key, "scene": scene["name"], "scene_file": scene["file"], "mode": mode,
            "repeat": repeat, "reference": reference or "", "config": cfg, "args": args}


ERROR_RE = re.compile(r"^error vs golden: MAE ([\d.eE+-]+) LSB, RMSE ([\d.eE+-]+) LSB, PSNR "
                      r"([\w.+-]+) dB, max \|d\| ([\d.eE+-]+) LSB", re.M)
END_RE = re.compile(r"^vpsim: cycles (\S+), samples (\d+), host ([\d.]+) s \(([\d.]+) s CPU\)",
                    re.M)


# vpsim processes of this process's tasks (LocalCluster threads), stopped when the sweep is
# interrupted so that none runs on unrecorded.
RUNNING = set()


def stop_running():
    for proc in list(RUNNING):
        proc.kill()


def on_signal(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def run_point(point, vpsim, timeout):
    """One point: a vpsim subprocess (runs on a Dask worker). Returns the point's record."""
    import resource  # noqa: F401  (os.wait4 returns a resource.struct_rusage)
    with tempfile.TemporaryDirectory(prefix="vpsim-sweep-") as tmp:
        stats_path = os.path.join(tmp, "stats.json")
        cmd = [vpsim, "render", point["scene_file"], "--mode", point["mode"], "-o",
               os.path.join(tmp, "out.exr"), "--no-png"] + point["args"]
        if point["mode"] == "cycle":
            cmd += ["--stats", stats_path]
        if point["reference"]:
            cmd += ["--reference", point["reference"], "--error-image",
                    os.path.join(tmp, "error.png")]
        out_path = os.path.join(tmp, "stdout")
        t0 = time.perf_counter()
        with open(out_path, "w") as out:
            proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=tmp)
            RUNNING.add(proc)
            deadline = t0 + timeout
            while True:  # os.wait4 gives this child's own CPU time (workers run concurrently)
                pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
                if pid:
                    break
                if time.perf_counter() > deadline:
                    proc.kill()
                    pid, status, usage = os.wait4(proc.pid, 0)
                    break
                time.sleep(0.02)
            RUNNING.discard(proc)
            proc.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - t0
        text = open(out_path, errors="replace").read()
        rec = {k: point[k] for k in ("key", "scene", "scene_file", "mode", "repeat",
                                     "reference", "config")}
        rec["command"] = " ".join(cmd[1:])
        rec["host"] = {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime,
                       "max_rss_kib": usage.ru_maxrss}
        rec["returncode"] = proc.returncode
        if proc.returncode != 0:
            rec["error"] = text[-4000:] if wall < timeout else f"timed out after {timeout} s"
            return rec
        m = END_RE.search(text)
        if m:
            rec["host"]["frame_wall_s"] = float(m.group(3))
            rec["host"]["frame_cpu_s"] = float(m.group(4))
            rec["samples"] = int(m.group(2))
            if m.group(1).isdigit():
                rec["cycles"] = int(m.group(1))
        m = ERROR_RE.search(text)
        if m:
            rec["error_vs_golden"] = {"mae_lsb": float(m.group(1)), "rmse_lsb": float(m.group(2)),
                                      "psnr_db": float(m.group(3)), "max_lsb": float(m.group(4))}
        if point["mode"] == "cycle":
            with open(stats_path) as f:
                rec["stats"] = json.load(f)
        return rec


def write_atomic(path, obj):
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def flatten_stats(node, prefix, row):
    """stats.json leaves -> row columns stats.NAME (histograms and epoch series stay in the
    point's JSON: they are not one number)."""
    if isinstance(node, dict) and "unit" in node and "description" in node:
        if "value" in node and not isinstance(node["value"], (list, dict)):
            row["stats." + prefix] = node["value"]
        return
    if isinstance(node, dict):
        for k, v in node.items():
            flatten_stats(v, f"{prefix}.{k}" if prefix else k, row)


def record_row(rec):
    row = {k: rec[k] for k in ("key", "scene", "scene_file", "mode", "repeat", "reference")}
    for k, v in rec["config"].items():
        row[k] = value_text(v) if isinstance(v, (list, dict)) else v
    for k in ("cycles", "samples"):
        if k in rec:
            row[k] = rec[k]
    for k, v in rec.get("error_vs_golden", {}).items():
        row["error." + k] = v
    for k, v in rec["host"].items():
        row["host." + k] = v
    flatten_stats(rec.get("stats", {}), "", row)
    return row


def write_table(out, points):
    import pandas as pd
    rows = []
    for p in points:
        path = os.path.join(out, "points", p["key"] + ".json")
        if os.path.exists(path):
            with open(path) as f:
                rows.append(record_row(json.load(f)))
    df = pd.DataFrame(rows)
    # A column whose values mix kinds (a grid of ['off', 8]) is written as text: Parquet
    # columns have one type.
    for c in df.columns:
        if df[c].dtype == object:
            kinds = {type(v) for v in df[c] if v is not None and v == v}
            if len(kinds) > 1:
                df[c] = df[c].map(lambda v: v if v is None or v != v else value_text(v))
    df.to_parquet(os.path.join(out, "results.parquet"), index=False)
    df.to_csv(os.path.join(out, "results.csv"), index=False)
    return df


def make_client(cluster, workers, slurm):
    from dask.distributed import Client, LocalCluster
    if cluster == "local":
        # Threads in this process: each task waits on its own vpsim process, so a thread per
        # core keeps every core busy, and no port is opened on a shared machine.
        lc = LocalCluster(n_workers=workers, threads_per_worker=1, processes=False,
                          dashboard_address=None)
        return Client(lc), lc
    if cluster == "slurm":
        try:
            from dask_jobqueue import SLURMCluster
        except ImportError:
            raise SweepError("cluster: slurm needs dask-jobqueue (build/pyvenv/bin/python -m pip "
                             "install dask-jobqueue)")
        sc = SLURMCluster(**(slurm or {}))
        sc.scale(jobs=workers)
        return Client(sc), sc
    return Client(cluster), None


def main():
    reexec_in_venv()
    signal.signal(signal.SIGTERM, on_signal)  # a killed job stops like Ctrl-C
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep", help="sweep file (YAML, docs/exploration.md)")
    ap.add_argument("-o", "--output", help="output folder (default: the sweep's `output`, else "
                    "sweep-NAME in the working directory)")
    ap.add_argument("--workers", type=int, help="local workers / Slurm jobs (default: the "
                    "sweep's `workers`, else every core)")
    ap.add_argument("--cluster", help="local | a scheduler address (tcp://host:8786) | slurm "
                    "(default: the sweep's `cluster`, else local)")
    ap.add_argument("--max-points", type=int, help="run at most this many of the unfinished "
                    "points (then stop; a later run does the rest)")
    ap.add_argument("--vpsim", default=os.path.join(ROOT, "build", "vpsim"),
                    help="vpsim executable (default: build/vpsim of this checkout)")
    ap.add_argument("--dry-run", action="store_true", help="list the points and exit")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = ap.parse_args()
    try:
        doc, points = load_sweep(a.sweep)
        name = str(doc.get("name") or os.path.splitext(os.path.basename(a.sweep))[0])
        out = os.path.abspath(a.output or doc.get("output") or f"sweep-{name}")
        workers = a.workers or doc.get("workers") or os.cpu_count()
        if not isinstance(workers, int) or workers < 1:
            raise SweepError(f"workers must be a positive integer, got {workers!r}")
        cluster = a.cluster or doc.get("cluster", "local")
        if not os.access(a.vpsim, os.X_OK):
            raise SweepError(f"vpsim executable '{a.vpsim}' not found (build it, or --vpsim)")
    except SweepError as e:
        print(f"sweep.py: error: {e}", file=sys.stderr)
        return 2
    os.makedirs(os.path.join(out, "points"), exist_ok=True)
    os.makedirs(os.path.join(out, "failed"), exist_ok=True)
    done = [p for p in points if os.path.exists(os.path.join(out, "points", p["key"] + ".json"))]
    todo = [p for p in points if p not in done]
    if a.max_points is not None:
        todo = todo[:max(0, a.max_points)]
    print(f"sweep {name}: {len(points)} points, {len(done)} already done, {len(todo)} to run "
          f"({cluster}, {workers} workers) -> {out}")
    if a.dry_run:
        for p in points:
            print(p["key"], p["scene"], p["mode"], " ".join(p["args"]))
        return 0
    failed = 0
    t0 = time.perf_counter()
    cpu = 0.0
    if todo:
        from dask.distributed import as_completed
        from tqdm import tqdm
        try:
            client, cl = make_client(cluster, workers, doc.get("slurm"))
        except SweepError as e:
            print(f"sweep.py: error: {e}", file=sys.stderr)
            return 2
        timeout = doc.get("timeout", 3600)
        try:
            futures = [client.submit(run_point, p, os.path.abspath(a.vpsim), timeout,
                                     key=f"point-{p['key']}", pure=False) for p in todo]
            bar = tqdm(total=len(points), initial=len(done), unit="point", disable=a.no_progress,
                       desc=name)
            for fut in as_completed(futures):
                rec = fut.result()
                cpu += rec["host"]["cpu_s"]
                if rec["returncode"] == 0:
                    write_atomic(os.path.join(out, "points", rec["key"] + ".json"), rec)
                    stale = os.path.join(out, "failed", rec["key"] + ".json")
                    if os.path.exists(stale):
                        os.remove(stale)
                else:
                    failed += 1
                    write_atomic(os.path.join(out, "failed", rec["key"] + ".json"), rec)
                    bar.write(f"point {rec['key']} ({rec['scene']} {rec['mode']} "
                              f"{rec['command']}) failed: {rec['error'].strip()[-300:]}")
                bar.update(1)
            bar.close()
        except KeyboardInterrupt:
            stop_running()
            done_now = sum(1 for p in todo if os.path.exists(
                os.path.join(out, "points", p["key"] + ".json")))
            print(f"\nsweep {name}: interrupted; {done_now} of the {len(todo)} points of this run "
                  "are recorded, a new run resumes from there", file=sys.stderr)
            return 130
        finally:
            stop_running()
            client.close()
            if cl is not None:
                cl.close()
    df = write_table(out, points)
    print(f"sweep {name}: {len(df)} of {len(points)} points in {out}/results.parquet and "
          f"results.csv; this run: {len(todo) - failed} done, {failed} failed, "
          f"{time.perf_counter() - t0:.1f} s wall, {cpu:.1f} s CPU in vpsim")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
