#!/usr/bin/env python3
"""`vpsim describe --json` against what it describes, so the schema cannot drift:
- every key of sequencer/configs/vp1000.yaml is a hardware parameter;
- every key of docs/scene.md (its complete example, commented keys included, and its range
  table) is a scene key;
- every -d knob is accepted at both ends of its listed range and refused one step beyond,
  and every width `--mode functional` prints in its "datapath:" line is listed with that
  default;
- the counters are exactly the leaf names of a real cycle run's stats.json (units: all), on
  the default configuration and on one with other channel and pipeline counts.
Usage: describe_test.py VPSIM ROOT"""
import json
import os
import re
import subprocess
import sys
import tempfile

import yaml

VPSIM, ROOT = sys.argv[1], sys.argv[2]
failures = []


def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)


def run(*args, ok=True):
    r = subprocess.run([VPSIM, *args], capture_output=True, text=True)
    if ok and r.returncode != 0:
        sys.exit(f"FAIL: vpsim {' '.join(args)} exited {r.returncode}: {r.stderr}")
    return r


def flat_keys(node, prefix=""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from flat_keys(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(node, list) and node and all(isinstance(e, dict) for e in node):
        for e in node:
            yield from flat_keys(e, prefix + "[]")
    else:
        yield prefix


def describe(*args):
    return json.loads(run("describe", "--json", *args).stdout)


d = describe()
for section in ("hardware", "datapath", "scene", "counters"):
    check(len(d.get(section, [])) > 0, f"describe lists {section}")
    for e in d.get(section, []):
        if not e.get("description"):
            check(False, f"{section} {e.get('name')} has a description")

# Hardware: every key of the shipped configuration.
hw = {e["name"] for e in d["hardware"]}
vp1000 = yaml.safe_load(open(os.path.join(ROOT, "sequencer/configs/vp1000.yaml")))
missing = sorted(set(flat_keys(vp1000)) - hw)
check(not missing, f"every vp1000.yaml key is a hardware parameter (missing: {missing})")
for e in d["hardware"]:
    if "min" in e and "max" in e and e["min"] > e["max"]:
        check(False, f"hardware {e['name']} has min <= max")

# Scene: docs/scene.md's complete example (parsed, and its commented keys by leaf name) and
# every backquoted key of its range table.
scene_md = open(os.path.join(ROOT, "docs/scene.md")).read()
block = re.search(r"## Complete example\s+```yaml\n(.*?)```", scene_md, re.S).group(1)
scene = {e["name"] for e in d["scene"]}
missing = sorted(set(flat_keys(yaml.safe_load(block))) - scene)
check(not missing, f"every key of the complete example is a scene key (missing: {missing})")
components = {part.replace("[]", "") for n in scene for part in n.split(".")}
commented = set(re.findall(r"^\s*#\s+(\w+):", block, re.M))
missing = sorted(commented - components)
check(not missing, f"every commented key of the example is a scene key (missing: {missing})")
ranges = scene_md.split("## Ranges", 1)[1].split("\n## ", 1)[0]
listed = set()
for row in re.findall(r"^\| (.*?) \|", ranges, re.M):
    listed.update(re.findall(r"`([a-z_.\[\]]+)`", row))
# A key of the table is a full name, a section, or the end of a name (`tables[].field`).
missing = sorted(k for k in listed if not k.startswith(".") and k not in components
                 and not any(n == k or n.endswith("." + k) for n in scene))
check(not missing, f"every key of the range table is a scene key (missing: {missing})")

# Datapath: the defaults as the functional tier prints them, and the ranges as it enforces them.
with tempfile.TemporaryDirectory() as tmp:
    s = os.path.join(tmp, "s.yaml")
    with open(s, "w") as f:
        f.write("volume: {phantom: {kind: sphere, size: [8, 8, 8]}}\ncamera: {image: [8, 8]}\n"
                "classification: {table: {size: 256, points: [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}}\n")
    out = os.path.join(tmp, "o.exr")
    line = re.search(r"^datapath: (.*)$", run("render", s, "-m", "functional", "--no-png",
                                               "-o", out).stdout, re.M).group(1)
    printed = dict(kv.split("=") for kv in line.split())
    dp = {e["name"]: e for e in d["datapath"]}
    for name, value in printed.items():
        check(name in dp and dp[name]["default"] == value,
              f"datapath {name}={value} is listed with that default")
    # Knobs that constrain each other: weight_bits <= position_frac.
    context = {("position_frac", "min"): ["-d", "weight_bits=1"],
               ("weight_bits", "max"): ["-d", "position_frac=40"]}
    bad = []
    for name, e in dp.items():
        for end, v, beyond in (("min", e["min"], e["min"] - 1), ("max", e["max"], e["max"] + 1)):
            pre = context.get((name, end), [])
            r_ok = run("render", s, "-m", "functional", "--no-png", "-q", "-o", out, *pre,
                       "-d", f"{name}={v}", ok=False)
            r_bad = run("render", s, "-m", "functional", "--no-png", "-q", "-o", out, *pre,
                        "-d", f"{name}={beyond}", ok=False)
            if r_ok.returncode != 0 or "BadDatapath" not in r_bad.stderr:
                bad.append(f"{name} {end}")
    check(not bad, f"every datapath range end is accepted and one step beyond refused ({bad})")

    # Counters: exactly the leaves of a real run's stats.json.
    def stats_leaves(node, prefix=""):
        if isinstance(node, dict) and "unit" in node and "description" in node:
            yield prefix
        elif isinstance(node, dict):
            for k, v in node.items():
                yield from stats_leaves(v, f"{prefix}.{k}" if prefix else k)

    for hw_args in ([], ["--hw", "memory.channels=3", "--hw", "pipelines=2"]):
        stats = os.path.join(tmp, "stats.json")
        run("render", s, "-m", "cycle", "--no-png", "-q", "-o", out, "--stats", stats,
            "--hw", "units=all", *hw_args)
        real = set(stats_leaves(json.load(open(stats))))
        listed = {e["name"] for e in describe(*hw_args)["counters"]}
        check(real == listed and len(real) > 50,
              f"counters {hw_args or 'default'}: describe lists the {len(real)} of stats.json "
              f"(only in stats.json: {sorted(real - listed)[:5]}, only in describe: "
              f"{sorted(listed - real)[:5]})")

# Bad input: a clear refusal.
r = run("describe", "--hw", "no_such_key=1", ok=False)
check(r.returncode == 2 and "UnknownKey" in r.stderr, "describe refuses an unknown --hw key")
r = run("describe", "-c", "/nonexistent.yaml", ok=False)
check(r.returncode == 2 and "CantRead" in r.stderr, "describe refuses a missing -c file")
check("counters (" in run("describe").stdout, "describe prints a text table")

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
