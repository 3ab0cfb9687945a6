#!/usr/bin/env python3
"""Compare two cycle-model stats.json files (vpsim render --mode cycle --stats) key by key.

    python3 scripts/compare_stats.py BEFORE.json AFTER.json [--ignore KEY ...]
    python3 scripts/compare_stats.py BEFORE_DIR AFTER_DIR      # every *.json in BEFORE_DIR
    python3 scripts/compare_stats.py --self-test               # the comparison's own checks (ctest)

Exits 0 when every counter (and its unit and description) is identical, 1 otherwise,
printing each key that differs, is missing or is new. Values are compared exactly (a
formula's double too: the same inputs give the same double). Used to show that a change to
the model's host code leaves every simulated figure unchanged (docs/performance.md).
"""
import argparse
import json
import os
import sys


def flatten(node, prefix, out):
    if isinstance(node, dict) and "value" in node and not isinstance(node["value"], dict):
        out[prefix] = (node["value"], node.get("unit"), node.get("description"))
        return
    if not isinstance(node, dict):  # a histogram's bins or bin width: compared as they are
        out[prefix] = (node, None, None)
        return
    for k, v in node.items():
        flatten(v, f"{prefix}.{k}" if prefix else k, out)


def load(path):
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"compare_stats: cannot read {path}: {e}")
    out = {}
    flatten(data, "", out)
    return out


def differences(a, b, a_name, b_name, ignore):
    bad = []
    for k in sorted(set(a) | set(b)):
        if any(k == i or k.startswith(i + ".") for i in ignore):
            continue
        if k not in b:
            bad.append(f"  {k}: only in {a_name}")
        elif k not in a:
            bad.append(f"  {k}: only in {b_name}")
        elif a[k] != b[k]:
            bad.append(f"  {k}: {a[k][0]!r} ({a[k][1]}) -> {b[k][0]!r} ({b[k][1]})"
                       + ("" if a[k][2] == b[k][2] else " (description differs)"))
    return bad


def compare(a_path, b_path, ignore):
    a, b = load(a_path), load(b_path)
    bad = differences(a, b, a_path, b_path, ignore)
    status = "identical" if not bad else f"{len(bad)} keys differ"
    print(f"{os.path.basename(a_path)}: {len(a)} keys, {status}")
    for line in bad:
        print(line)
    return not bad


def self_test():
    """Each kind of difference is reported; identical trees and ignored keys are not."""
    def tree(cycles=100, unit="cycles", desc="core cycles", bins=(1, 2, 3), extra=False):
        t = {"chip": {"cycles": {"value": cycles, "unit": unit, "description": desc}},
             "memory": {"ch0": {"latency": {"bin_width": 4, "bins": list(bins),
                                            "unit": "cycles", "description": "latency"}}}}
        if extra:
            t["chip"]["new"] = {"value": 0, "unit": "1", "description": "a new counter"}
        return t

    def diff(x, y, ignore=()):
        fx, fy = {}, {}
        flatten(x, "", fx)
        flatten(y, "", fy)
        return differences(fx, fy, "a", "b", list(ignore))

    cases = [("identical", tree(), tree(), (), 0),
             ("value", tree(), tree(cycles=101), (), 1),
             ("unit", tree(), tree(unit="ps"), (), 1),
             ("description", tree(), tree(desc="other"), (), 1),
             ("histogram bin", tree(), tree(bins=(1, 2, 4)), (), 1),
             ("new key", tree(), tree(extra=True), (), 1),
             ("missing key", tree(extra=True), tree(), (), 1),
             ("ignored prefix", tree(), tree(cycles=101), ("chip",), 0)]
    failed = [name for name, x, y, ign, want in cases if len(diff(x, y, ign)) != want]
    if failed:
        sys.exit(f"compare_stats self-test: FAILED: {', '.join(failed)}")
    print(f"compare_stats self-test: OK ({len(cases)} cases)")


def main():
    if sys.argv[1:] == ["--self-test"]:
        self_test()
        return
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--ignore", nargs="*", default=[], help="keys (or key prefixes) not compared")
    args = ap.parse_args()
    if os.path.isdir(args.before):
        if not os.path.isdir(args.after):
            sys.exit(f"compare_stats: {args.before} is a directory but {args.after} is not")
        names = sorted(n for n in os.listdir(args.before) if n.endswith(".json"))
        if not names:
            sys.exit(f"compare_stats: no .json files in {args.before}")
        pairs = []
        for n in names:
            other = os.path.join(args.after, n)
            if not os.path.exists(other):
                sys.exit(f"compare_stats: {other} is missing")
            pairs.append((os.path.join(args.before, n), other))
    else:
        pairs = [(args.before, args.after)]
    ok = all([compare(a, b, args.ignore) for a, b in pairs])
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
