#!/usr/bin/env python3
"""Whether a host-speed change of the cycle tier left everything simulated as it was.

    python3 scripts/identity_check.py save DIR [--vpsim EXE] [--cases NAME ...]
    python3 scripts/identity_check.py compare BEFORE_DIR AFTER_DIR
    python3 scripts/identity_check.py --list                 # the cases and their overrides
    python3 scripts/identity_check.py --self-test            # the comparison's own checks (ctest)

`save` renders every case of the matrix below with `vpsim render SCENE --mode cycle --stats`
and writes DIR/CASE.json (the frame's counters) and DIR/CASE.digest (the image digest the
render prints, `digest ...`). `compare` compares two such directories: every counter key by key
(scripts/compare_stats.py: values, units, descriptions, histograms bin by bin) and every
digest; it exits 1 naming each case and key that differs or is missing. Save the baseline
with the build before the change, then compare after each step (docs/performance.md).

The matrix: the four benchmark scenes on the default chip (scripts/bench.py), then
architectural variants on smaller scenes (one pipeline, one or two DDR channels, DDR-333,
small sections and buffers, FCFS with closed rows, inert samples computed, space leaping)
and the crop and cut-plane cases of testbench/regress_bittrue.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import compare_stats  # noqa: E402  (the key-by-key comparison of two stats.json files)

R, B = "testbench/regress", "testbench/regress_bittrue"
# (case, scene file under the project root, --hw overrides)
CASES = [
    ("aneurism", f"{R}/aneurism/scene.yaml", []),
    ("engine", f"{R}/engine/scene.yaml", []),
    ("bonsai", f"{R}/bonsai/scene.yaml", []),
    ("ct_head_headsq", f"{R}/ct_head_headsq/scene.yaml", []),
    ("headsq_pipelines1", f"{R}/ct_head_headsq/scene.yaml", ["pipelines=1"]),
    ("headsq_channels1", f"{R}/ct_head_headsq/scene.yaml", ["memory.channels=1"]),
    ("headsq_ddr333", f"{R}/ct_head_headsq/scene.yaml", ["memory.part=DDR-333-6T"]),
    ("headsq_small", f"{R}/ct_head_headsq/scene.yaml",
     ["section.width=16", "section.height=16", "buffers.slabs_ahead=2",
      "buffers.accumulator_banks=2"]),
    ("headsq_leap8", f"{R}/ct_head_headsq/scene.yaml", ["space_leaping.block=8"]),
    ("headsq_fcfs_closed", f"{R}/ct_head_headsq/scene.yaml",
     ["memory.scheduler=fcfs", "memory.row_policy=closed", "pipelines=3"]),
    ("headsq_compute", f"{R}/ct_head_headsq/scene.yaml",
     ["sim.inert_samples=compute", "voxel_stepper.issue_per_cycle=1"]),
    ("neghip_2x2", f"{R}/neghip/scene.yaml", ["pipelines=2", "memory.channels=2"]),
    ("cross_crop", f"{B}/phantom_cross_crop/scene.yaml", []),
    ("cross_crop_p1c3", f"{B}/phantom_cross_crop/scene.yaml", ["pipelines=1", "memory.channels=3"]),
    ("oblique_cut", f"{B}/ct_head_oblique_cut/scene.yaml", []),
    ("fence_cut_leap4", f"{B}/phantom_fence_inverted_cut/scene.yaml", ["space_leaping.block=4"]),
    ("minip_crop", f"{B}/phantom16_minip_crop/scene.yaml", []),
    ("hydrogen_mip_c2", f"{B}/hydrogen_mip/scene.yaml", ["memory.channels=2"]),
    ("sum_and_count", f"{B}/tooth_sum_and_count/scene.yaml", []),
    ("multifield_zi4", f"{B}/phantom_multifield_modulation/scene.yaml", ["zinterp.voxels_per_cycle=4"]),
    ("ert_sampling8", f"{B}/ct_head_ert_sampling8/scene.yaml", []),
    ("btf_classify_first", f"{B}/ironprot_btf_classify_first/scene.yaml", []),
]
DIGEST = re.compile(r"^digest ([0-9a-f]+)$", re.M)


def save(out, vpsim, only):
    names = {c[0] for c in CASES}
    unknown = [n for n in only if n not in names]
    if unknown:
        sys.exit(f"identity_check: unknown case(s) {', '.join(unknown)} (--list names them)")
    os.makedirs(out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, scene, hw in CASES:
            if only and name not in only:
                continue
            cmd = [vpsim, "render", scene, "--mode", "cycle", "--no-png",
                   "-o", os.path.join(tmp, name + ".exr"),
                   "--stats", os.path.join(out, name + ".json")]
            for kv in hw:
                cmd += ["--hw", kv]
            res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
            if res.returncode != 0:
                sys.exit(f"identity_check: {' '.join(cmd)} failed ({res.returncode}):\n"
                         f"{res.stderr.strip()}")
            m = DIGEST.search(res.stdout)
            if not m:
                sys.exit(f"identity_check: no 'digest ...' line in the output of {' '.join(cmd)}")
            with open(os.path.join(out, name + ".digest"), "w") as f:
                f.write(m.group(1) + "\n")
            print(f"{name}: digest {m.group(1)}")


def read_digest(path):
    try:
        with open(path) as f:
            return f.read().strip()
    except OSError as e:
        sys.exit(f"identity_check: cannot read {path}: {e}")


def compare(before, after):
    """The cases of `before` that differ in `after` (missing ones included), with the lines."""
    names = sorted(n[:-len(".json")] for n in os.listdir(before) if n.endswith(".json"))
    if not names:
        sys.exit(f"identity_check: no saved cases in {before}")
    bad = []
    for n in names:
        lines = []
        b_json, a_json = os.path.join(before, n + ".json"), os.path.join(after, n + ".json")
        if not os.path.exists(a_json):
            bad.append((n, ["  missing in " + after]))
            continue
        lines += compare_stats.differences(compare_stats.load(b_json), compare_stats.load(a_json),
                                           b_json, a_json, [])
        d0 = read_digest(os.path.join(before, n + ".digest"))
        d1_path = os.path.join(after, n + ".digest")
        d1 = read_digest(d1_path) if os.path.exists(d1_path) else "(missing)"
        if d0 != d1:
            lines.append(f"  image digest: {d0} -> {d1}")
        if lines:
            bad.append((n, lines))
    return names, bad


def self_test():
    """A changed counter, a changed digest and a missing case are each reported."""
    import json

    def write(d, name, cycles, digest):
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, name + ".json"), "w") as f:
            json.dump({"chip": {"cycles": {"value": cycles, "unit": "cycles",
                                           "description": "core cycles"}}}, f)
        with open(os.path.join(d, name + ".digest"), "w") as f:
            f.write(digest + "\n")

    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        a, b = os.path.join(tmp, "a"), os.path.join(tmp, "b")
        write(a, "same", 100, "00ff")
        write(b, "same", 100, "00ff")
        write(a, "counter", 100, "00ff")
        write(b, "counter", 101, "00ff")
        write(a, "image", 100, "00ff")
        write(b, "image", 100, "00fe")
        write(a, "gone", 100, "00ff")
        _, bad = compare(a, b)
        got = {n for n, _ in bad}
        if got != {"counter", "image", "gone"}:
            failed.append(f"reported {sorted(got)}, want ['counter', 'gone', 'image']")
        if not DIGEST.search("vpsim: cycles 1\ndigest 506b597c1682b09e\n"):
            failed.append("the digest line is not recognised")
    if failed:
        sys.exit(f"identity_check self-test: FAILED: {'; '.join(failed)}")
    print("identity_check self-test: OK (4 cases)")


def main():
    if sys.argv[1:] == ["--self-test"]:
        self_test()
        return
    if sys.argv[1:] == ["--list"]:
        for name, scene, hw in CASES:
            print(f"{name:22} {scene} {' '.join('--hw ' + kv for kv in hw)}")
        return
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("save", help="render the matrix, write DIR/CASE.json and DIR/CASE.digest")
    s.add_argument("dir")
    s.add_argument("--vpsim", default=os.path.join(ROOT, "build", "vpsim"))
    s.add_argument("--cases", nargs="+", default=[], help="only these cases (--list names them)")
    c = sub.add_parser("compare", help="compare two saved directories")
    c.add_argument("before")
    c.add_argument("after")
    args = ap.parse_args()
    if args.cmd == "save":
        save(os.path.abspath(args.dir), os.path.abspath(args.vpsim), args.cases)
        return
    names, bad = compare(args.before, args.after)
    for n, lines in bad:
        print(f"{n}: differs")
        for line in lines:
            print(line)
    print(f"identity_check: {len(names)} cases, {len(bad)} differ")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
