#!/usr/bin/python3
"""Records cefm's current PSB scores in tests/quality_baseline.json, never worse ones.

Runs `cefm psb DATA/psb -o DIR --json` over the development set (or reads such a summary
with --summary) and compares it with the baseline: every overall metric the baseline
records (ri, hd, rm, rf, cd, gce, lce), every category's 1 - Rand index and the model
count. All of them are errors, lower is better. When none is worse than recorded (at the
baseline's precision, six decimals) and the mean part count is within parts_tolerance, the
file is rewritten with the new values; otherwise nothing is written, the worse values are
listed and the exit code is 1. The tolerances and the description are kept as they are:
loosening the gate is a deliberate edit by hand, with the numbers in its commit message.

  scripts/update-quality-baseline.py [--cefm PATH] [--data DIR] [--summary FILE]
                                     [--baseline FILE] [--check]

--check compares and reports without writing. Exit codes: 0 recorded (or, with --check,
nothing worse), 1 something is worse, 2 usage or a failed run.
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METRICS = ("ri", "hd", "rm", "rf", "cd", "gce", "lce")
DECIMALS = 6


def fail(message, code=2):
    print("update-quality-baseline: " + message, file=sys.stderr)
    sys.exit(code)


def run_psb(cefm, data):
    if not os.access(cefm, os.X_OK):
        fail(cefm + " is not built (scripts/build.sh)")
    with tempfile.TemporaryDirectory(prefix="cefm-baseline-") as out:
        command = [cefm, "psb", os.path.join(data, "psb"), "-o", out, "--json"]
        print("update-quality-baseline: " + " ".join(command), file=sys.stderr)
        done = subprocess.run(command, stdout=subprocess.PIPE, check=False)
        if done.returncode != 0:
            fail("cefm psb exited %d" % done.returncode)
        return json.loads(done.stdout)


def measured(summary):
    """The baseline's values as the summary gives them, rounded to the baseline's precision."""
    if summary.get("failed", 0) != 0:
        fail("%d models failed in the run" % summary["failed"])
    overall = {}
    for name in METRICS:
        value = summary["overall"].get(name)
        if value is None:
            fail("the summary has no overall " + name)
        overall[name] = round(value, DECIMALS)
    categories = {c["name"]: {"ri": round(c["scores"]["ri"], DECIMALS)}
                  for c in summary["categories"]}
    return {"models": len(summary["models"]), "overall": overall, "categories": categories,
            "parts": round(summary["parts"], 3)}


def compare(baseline, new):
    """Lines for the report, and the list of values that would loosen the gate."""
    lines, worse = [], []

    def check(label, old, value):
        mark = "worse" if value > old else ("better" if value < old else "same")
        lines.append("  %-22s %.6f -> %.6f  %s" % (label, old, value, mark))
        if value > old:
            worse.append("%s %.6f -> %.6f" % (label, old, value))

    if new["models"] != baseline["models"]:
        worse.append("models %d -> %d" % (baseline["models"], new["models"]))
    unknown = set(baseline["overall"]) - set(METRICS)
    if unknown:
        fail("the baseline records unknown metrics: " + ", ".join(sorted(unknown)))
    for name in METRICS:
        if name in baseline["overall"]:
            check("overall " + name, baseline["overall"][name], new["overall"][name])
    old_categories = baseline.get("categories", {})
    for name in sorted(set(old_categories) | set(new["categories"])):
        if name not in new["categories"]:
            worse.append("category %s: no result" % name)
        elif name in old_categories:
            check(name + " ri", old_categories[name]["ri"], new["categories"][name]["ri"])
        else:
            lines.append("  %-22s (new) %.6f" % (name + " ri", new["categories"][name]["ri"]))
    old_parts, parts = baseline["parts"], new["parts"]
    lines.append("  %-22s %.3f -> %.3f" % ("parts per model", old_parts, parts))
    if abs(parts - old_parts) > baseline["parts_tolerance"]:
        worse.append("parts %.3f -> %.3f (beyond parts_tolerance %g)"
                     % (old_parts, parts, baseline["parts_tolerance"]))
    return lines, worse


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cefm", default=os.path.join(ROOT, "build", "cefm"))
    parser.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    parser.add_argument("--summary", help="a `cefm psb --json` summary instead of a run")
    parser.add_argument("--baseline", default=os.path.join(ROOT, "tests", "quality_baseline.json"))
    parser.add_argument("--check", action="store_true", help="compare only; write nothing")
    args = parser.parse_args()

    with open(args.baseline) as f:
        baseline = json.load(f)
    for key in ("models", "overall", "parts", "parts_tolerance"):
        if key not in baseline:
            fail("the baseline has no " + key)
    if args.summary:
        with open(args.summary) as f:
            summary = json.load(f)
    else:
        summary = run_psb(args.cefm, args.data)
    new = measured(summary)
    lines, worse = compare(baseline, new)
    print("\n".join(lines))
    if worse:
        print("update-quality-baseline: not recorded, worse than the baseline:", file=sys.stderr)
        for w in worse:
            print("  " + w, file=sys.stderr)
        return 1
    if args.check:
        print("update-quality-baseline: nothing worse (--check: not written)")
        return 0
    baseline["overall"] = {name: new["overall"][name] for name in METRICS}
    baseline["categories"] = new["categories"]  # in the benchmark's category order
    baseline["parts"] = new["parts"]
    # One line per category: {"ri": value}.
    text = re.sub(r'\{\n\s+"ri": ([-+.e0-9]+)\n\s+\}', r'{"ri": \1}',
                  json.dumps(baseline, indent=2)) + "\n"
    tmp = args.baseline + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, args.baseline)
    print("update-quality-baseline: recorded in " + args.baseline)
    return 0


if __name__ == "__main__":
    sys.exit(main())
