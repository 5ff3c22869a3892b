#!/usr/bin/python3
"""PSB scores of one setting on the two fixed halves of the development set, over ray phases.

The development set holds 4 models per PSB category (ids 20 c + 1 .. 20 c + 20). Half A is
the models whose (id - 1) mod 20 is 0 or 1, half B the others: two per category each. A
setting is chosen on one half and adopted only if it helps both.

One run of the 76 models is a noisy estimate: turning the SDF's ray pattern about its axis
(`sdf.cone_phase_deg`, what listing each face from another corner would do) moves a half's
mean 1 - Rand index by about 0.005. So the setting runs once per phase (`cefm psb DATA/psb
-o DIR --json --param sdf.cone_phase_deg=P --param ...`), and the script prints each run's
half means (1 - Rand index, Hamming distance, cut discrepancy, parts, one-part collapses:
models cut into one part where the people's median part count is 2 or more), then their
mean over the phases and its standard error.

  scripts/quality-halves.py [--cefm PATH] [--data DIR] [--phases 0,72,144,216,288]
                            [--param NAME=VALUE ...] [--summary FILE ...] [--json OUT]

--summary reads `cefm psb --json` summaries instead of running (one per phase; --phases
is then ignored). --json writes the numbers as JSON, with each run's 1 - Rand index and part
count per model. Exit codes: 0 done, 2 usage or a failed run.
"""

import argparse
import glob
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METRICS = ("ri", "hd", "cd")


def fail(message):
    print("quality-halves: " + message, file=sys.stderr)
    sys.exit(2)


def half_of(model_id):
    return "A" if (model_id - 1) % 20 < 2 else "B"


def human_median_parts(data, model_id):
    """The median part count of the people's segmentations of a model; None without them."""
    counts = []
    for path in glob.glob(os.path.join(data, "psb", "seg", str(model_id), "*.seg")):
        with open(path) as f:
            counts.append(len(set(f.read().split())))
    return statistics.median(counts) if counts else None


def run_psb(cefm, data, phase, params):
    with tempfile.TemporaryDirectory(prefix="cefm-halves-") as out:
        command = [cefm, "psb", os.path.join(data, "psb"), "-o", out, "--json",
                   "--param", "sdf.cone_phase_deg=%g" % phase]
        for p in params:
            command += ["--param", p]
        print("quality-halves: " + " ".join(command), file=sys.stderr)
        done = subprocess.run(command, stdout=subprocess.PIPE, check=False)
        if done.returncode != 0:
            fail("cefm psb exited %d (phase %g)" % (done.returncode, phase))
        return json.loads(done.stdout)


def half_means(summary, data):
    """Per half (A, B, all): the mean of each metric over its models, the mean part count
    and the ids of the one-part collapses."""
    if summary.get("failed", 0) != 0:
        fail("%d models failed in the run" % summary["failed"])
    groups = {"A": [], "B": [], "all": []}
    for m in summary["models"]:
        groups[half_of(m["id"])].append(m)
        groups["all"].append(m)
    out = {}
    for name, models in groups.items():
        if not models:
            fail("half %s has no model" % name)
        row = {}
        for metric in METRICS:
            values = [m["scores"][metric] for m in models if m["scores"].get(metric) is not None]
            row[metric] = sum(values) / len(values) if values else None
        row["parts"] = sum(m["parts"] for m in models) / len(models)
        collapses = []
        for m in models:
            if m["parts"] <= 1:
                median = human_median_parts(data, m["id"])
                if median is not None and median >= 2:
                    collapses.append(m["id"])
        row["collapses"] = collapses
        row["models"] = len(models)
        out[name] = row
    out["by_model"] = {str(m["id"]): {"ri": m["scores"]["ri"], "parts": m["parts"]}
                       for m in summary["models"]}
    return out


def over_phases(runs):
    """Per half and metric: the mean over the runs and its standard error (0 for one run)."""
    result = {}
    for half in ("A", "B", "all"):
        row = {}
        for metric in METRICS + ("parts",):
            values = [r[half][metric] for r in runs if r[half][metric] is not None]
            mean = sum(values) / len(values) if values else None
            se = (statistics.stdev(values) / math.sqrt(len(values))
                  if len(values) > 1 else 0.0)
            row[metric] = {"mean": mean, "stderr": se}
        row["collapses"] = sum(len(r[half]["collapses"]) for r in runs) / len(runs)
        result[half] = row
    return result


def fmt(value, digits=4):
    return "-" if value is None else "%.*f" % (digits, value)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cefm", default=os.path.join(ROOT, "build", "cefm"))
    parser.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    parser.add_argument("--phases", default="0,72,144,216,288")
    parser.add_argument("--param", action="append", default=[])
    parser.add_argument("--summary", action="append", default=[])
    parser.add_argument("--json")
    args = parser.parse_args()

    runs, labels = [], []
    if args.summary:
        for path in args.summary:
            with open(path) as f:
                runs.append(half_means(json.load(f), args.data))
            labels.append(os.path.basename(path))
    else:
        if not os.access(args.cefm, os.X_OK):
            fail(args.cefm + " is not built (scripts/build.sh)")
        try:
            phases = [float(p) for p in args.phases.split(",") if p.strip()]
        except ValueError:
            fail("--phases takes degrees separated by commas, not " + args.phases)
        if not phases:
            fail("--phases is empty")
        for phase in phases:
            runs.append(half_means(run_psb(args.cefm, args.data, phase, args.param),
                                   args.data))
            labels.append("phase %g" % phase)

    print("%-14s %-4s %7s %7s %7s %6s %s" % ("run", "half", "1-RI", "HD", "CD", "parts",
                                            "collapses"))
    for label, run in zip(labels, runs):
        for half in ("A", "B", "all"):
            r = run[half]
            print("%-14s %-4s %7s %7s %7s %6.2f %s" % (
                label, half, fmt(r["ri"]), fmt(r["hd"]), fmt(r["cd"]), r["parts"],
                ",".join(str(i) for i in r["collapses"]) or "-"))
    summary = over_phases(runs)
    print("mean of %d runs (+- standard error):" % len(runs))
    for half in ("A", "B", "all"):
        s = summary[half]
        print("  %-4s 1-RI %s +- %s  HD %s +- %s  CD %s +- %s  parts %s  collapses %.2f" % (
            half, fmt(s["ri"]["mean"]), fmt(s["ri"]["stderr"]), fmt(s["hd"]["mean"]),
            fmt(s["hd"]["stderr"]), fmt(s["cd"]["mean"]), fmt(s["cd"]["stderr"]),
            fmt(s["parts"]["mean"], 2), s["collapses"]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"params": args.param, "runs": dict(zip(labels, runs)),
                       "mean": summary}, f, indent=2, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
