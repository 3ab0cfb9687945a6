#!/usr/bin/env python3
"""Checks that #include directives follow the dependency direction of ARCHITECTURE §2.

Usage:
  check_layering.py [PROJECT_ROOT] run the self-test, then check the project (CTest runs this;
                                   default root: the folder above scripts/)
  check_layering.py --self-test    run only the self-test

Layers (a file's layer is its top-level folder; testbench/golden/** is its own layer):

  sim         -> sim
  rtl_models  -> rtl_models, sim
  memory      -> memory, rtl_models, sim
  pipelines   -> pipelines, rtl_models, sim
  sequencer   -> sequencer, pipelines, memory, rtl_models, sim
  golden      -> golden, sim                (testbench/golden: the independent reference)
  testbench   -> anything
  scripts     -> holds no C/C++ at all

Project headers are included as "folder/...". A quoted include that does not start with a
project folder is resolved beside the including file; if it is not there it is taken to be a
third-party header found on the include path and is not checked. Also rejected: a "folder/..."
include whose file does not exist, and any include path with a ".." component. Angle-bracket
includes are checked only when they name an existing project file ("folder/..." form).

Exit status 0 when clean, 1 on any violation (each printed as file:line: rule), 2 on usage
errors. Standard library only.
"""

import os
import re
import sys
import tempfile

FOLDERS = ("sim", "rtl_models", "memory", "pipelines", "sequencer", "testbench")
GOLDEN = "golden"
ALLOWED = {
    "sim": {"sim"},
    "rtl_models": {"rtl_models", "sim"},
    "memory": {"memory", "rtl_models", "sim"},
    "pipelines": {"pipelines", "rtl_models", "sim"},
    "sequencer": {"sequencer", "pipelines", "memory", "rtl_models", "sim"},
    GOLDEN: {GOLDEN, "sim"},
    "testbench": set(FOLDERS) | {GOLDEN},
}
CXX_SUFFIXES = (".h", ".hh", ".hpp", ".hxx", ".inl", ".ipp", ".tpp",
                ".c", ".cc", ".cpp", ".cxx", ".cu")
INCLUDE_RE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def layer_of(rel):
    """Layer of a project-relative path (forward slashes), or None outside the layers."""
    parts = rel.split("/")
    if parts[0] not in FOLDERS:
        return None
    if parts[0] == "testbench" and len(parts) > 2 and parts[1] == GOLDEN:
        return GOLDEN
    return parts[0]


def describe(layer):
    return "testbench/golden" if layer == GOLDEN else layer


def strip_comments(lines):
    """Yields (line_number, text) with /* */ and // comments removed (strings not parsed)."""
    in_block = False
    for number, line in enumerate(lines, 1):
        out = []
        i = 0
        while i < len(line):
            if in_block:
                end = line.find("*/", i)
                if end < 0:
                    i = len(line)
                else:
                    in_block = False
                    i = end + 2
            elif line.startswith("/*", i):
                in_block = True
                i += 2
            elif line.startswith("//", i):
                break
            else:
                out.append(line[i])
                i += 1
        yield number, "".join(out)


def source_files(root):
    """Project-relative paths of C/C++ files under the layer folders and scripts/."""
    for top in FOLDERS + ("scripts",):
        base = os.path.join(root, top)
        if not os.path.isdir(base):
            continue
        for dirpath, dirnames, filenames in os.walk(base):
            dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
            for name in sorted(filenames):
                if name.endswith(CXX_SUFFIXES):
                    full = os.path.join(dirpath, name)
                    yield os.path.relpath(full, root).replace(os.sep, "/")


def check_file(root, rel):
    """Returns a list of (rel, line, message) violations for one file."""
    problems = []
    layer = layer_of(rel)
    if rel.split("/")[0] == "scripts":
        return [(rel, 0, "scripts/ holds no C/C++ (it reads the files the executables write)")]
    try:
        with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError as e:
        return [(rel, 0, "cannot read: %s" % e)]

    for number, text in strip_comments(lines):
        m = INCLUDE_RE.match(text)
        if not m:
            continue
        quoted, target = m.group(1) == '"', m.group(2).strip()
        spelled = ('"%s"' if quoted else "<%s>") % target
        parts = target.replace("\\", "/").split("/")
        if ".." in parts:
            problems.append((rel, number, "include %s climbs out of its folder with '..'; "
                             "include project headers as \"folder/...\"" % spelled))
            continue
        if parts[0] in FOLDERS and len(parts) > 1:
            resolved = "/".join(parts)
            if not os.path.isfile(os.path.join(root, resolved)):
                if quoted:
                    problems.append((rel, number, "include %s names a project header that "
                                     "does not exist" % spelled))
                continue
        elif quoted:
            beside = os.path.normpath(os.path.join(os.path.dirname(rel), *parts))
            if not os.path.isfile(os.path.join(root, beside)):
                continue  # third-party header from the include path
            resolved = beside.replace(os.sep, "/")
        else:
            continue  # system or third-party header
        target_layer = layer_of(resolved)
        if target_layer is None or target_layer in ALLOWED[layer]:
            continue
        allowed = ", ".join(describe(x) for x in sorted(ALLOWED[layer]))
        problems.append((rel, number, "%s may not include %s (%s); %s may include only: %s"
                         % (describe(layer), describe(target_layer), spelled,
                            describe(layer), allowed)))
    return problems


def check_tree(root):
    """Returns (files_checked, violations) for a project tree."""
    files = list(source_files(root))
    problems = []
    for rel in files:
        problems.extend(check_file(root, rel))
    return len(files), problems


def print_problems(problems, out=sys.stdout):
    for rel, line, message in problems:
        print("%s:%d: %s" % (rel, line, message), file=out)


# ---- Self-test ------------------------------------------------------------------------------

SELF_TEST_TREE = {
    # Allowed includes.
    "sim/clock.h": "#pragma once\n#include <vector>\n#include <memory>\n",
    "sim/port.h": '#include "sim/clock.h"\n#include "clock.h"\n',
    "rtl_models/fixed.h": '#include "sim/clock.h"\n',
    "memory/ddr.h": '#include "rtl_models/fixed.h"\n#include "sim/port.h"\n',
    "pipelines/classify.h": '#include "rtl_models/fixed.h"\n#include "yaml-cpp/yaml.h"\n',
    "sequencer/chip.cpp": '#include "memory/ddr.h"\n#include "pipelines/classify.h"\n',
    "testbench/golden/ref.h": '#include "sim/port.h"\n#include "testbench/golden/ray.h"\n',
    "testbench/golden/ray.h": '#include "ref.h"\n',
    "testbench/cli/main.cpp": ('#include "sequencer/chip.cpp"\n'
                               '#include "testbench/golden/ref.h"\n'
                               '// #include "nowhere/commented.h"\n'
                               '/* #include "sim/missing_in_comment.h" */\n'),
    # Violations: (file, line) listed in SELF_TEST_EXPECTED.
    "sim/bad_sim.h": '#pragma once\n#include "sequencer/chip.cpp"\n',
    "testbench/golden/bad_golden.cpp": '#include "sim/clock.h"\n#include "pipelines/classify.h"\n',
    "testbench/golden/bad_golden2.cpp": '#include "rtl_models/fixed.h"\n',
    "memory/bad_memory.cpp": '#include "pipelines/classify.h"\n',
    "pipelines/bad_pipelines.cpp": '#include <memory>\n#include "memory/ddr.h"\n',
    "rtl_models/bad_rtl.h": '#include "testbench/golden/ref.h"\n',
    "sequencer/bad_missing.cpp": '#include "sim/no_such_header.h"\n',
    "sequencer/bad_relative.cpp": '#include "../sim/clock.h"\n',
    "sim/sub/bad_sibling.h": '#include "../../memory/ddr.h"\n',
    "sim/bad_angle.h": '#include <memory/ddr.h>\n',
    "scripts/bad_tool.cpp": "int main() { return 0; }\n",
}
SELF_TEST_EXPECTED = {
    ("sim/bad_sim.h", 2): "sim may not include sequencer",
    ("testbench/golden/bad_golden.cpp", 2): "testbench/golden may not include pipelines",
    ("testbench/golden/bad_golden2.cpp", 1): "testbench/golden may not include rtl_models",
    ("memory/bad_memory.cpp", 1): "memory may not include pipelines",
    ("pipelines/bad_pipelines.cpp", 2): "pipelines may not include memory",
    ("rtl_models/bad_rtl.h", 1): "rtl_models may not include testbench/golden",
    ("sequencer/bad_missing.cpp", 1): "does not exist",
    ("sequencer/bad_relative.cpp", 1): "climbs out",
    ("sim/sub/bad_sibling.h", 1): "climbs out",
    ("sim/bad_angle.h", 1): "sim may not include memory",
    ("scripts/bad_tool.cpp", 0): "scripts/ holds no C/C++",
}


def self_test():
    """Builds a temporary tree with good and bad includes; returns a list of failures."""
    failures = []
    with tempfile.TemporaryDirectory(prefix="vpsim_layering_") as root:
        for rel, text in SELF_TEST_TREE.items():
            path = os.path.join(root, *rel.split("/"))
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
        checked, problems = check_tree(root)
        if checked != len(SELF_TEST_TREE):
            failures.append("checked %d files, expected %d" % (checked, len(SELF_TEST_TREE)))
        found = {(rel, line): message for rel, line, message in problems}
        if len(found) != len(problems):
            failures.append("more than one violation reported on a line")
        for key, needle in sorted(SELF_TEST_EXPECTED.items()):
            if key not in found:
                failures.append("not caught: %s:%d (%s)" % (key[0], key[1], needle))
            elif needle not in found[key]:
                failures.append("wrong rule at %s:%d: %r lacks %r"
                                % (key[0], key[1], found[key], needle))
        for key, message in sorted(found.items()):
            if key not in SELF_TEST_EXPECTED:
                failures.append("false alarm: %s:%d: %s" % (key[0], key[1], message))
    return failures


def run_self_test():
    failures = self_test()
    for failure in failures:
        print("layering self-test: FAIL: %s" % failure)
    if failures:
        return False
    print("layering self-test: OK (%d bad includes caught, %d good files passed)"
          % (len(SELF_TEST_EXPECTED), len(SELF_TEST_TREE) - len(SELF_TEST_EXPECTED)))
    return True


def main(argv):
    if len(argv) == 2 and argv[1] == "--self-test":
        return 0 if run_self_test() else 1
    if len(argv) > 2 or (len(argv) == 2 and argv[1].startswith("-")):
        print(__doc__.strip().split("\n\n")[1], file=sys.stderr)
        return 2
    # Without an argument: the project this script belongs to.
    root = argv[1] if len(argv) == 2 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if not all(os.path.isdir(os.path.join(root, d)) for d in ("sim", "testbench")):
        print("layering: %s does not look like the project root (no sim/ or testbench/)" % root,
              file=sys.stderr)
        return 2
    ok = run_self_test()
    checked, problems = check_tree(root)
    print_problems(problems)
    if problems:
        print("layering: FAIL (%d violations in %d files checked)" % (len(problems), checked))
        ok = False
    else:
        print("layering: OK (%d files checked)" % checked)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
