#!/usr/bin/python3
"""scripts/quality-halves.py on made-up `cefm psb --json` summaries: the halves are the
models with (id - 1) mod 20 in {0, 1} and the rest, a metric's missing values are left out
of its mean, a one-part model counts as a collapse only where the people's median part count
is 2 or more, and the runs' mean and standard error are the textbook ones. The expected
numbers below are worked out by hand from the made-up scores."""

import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "quality-halves.py")
failures = []

# Two categories of four models: A = {1, 2, 21, 22}, B = {3, 4, 23, 24}.
IDS = (1, 2, 3, 4, 21, 22, 23, 24)


def summary(shift, parts_of):
    models = []
    for i in IDS:
        scores = {"ri": i / 100 + shift, "hd": i / 1000, "cd": None if i == 24 else i / 10}
        models.append({"id": i, "category": "c%d" % (i // 20), "parts": parts_of(i),
                       "scores": scores})
    return {"failed": 0, "models": models}


def write_seg(data, model_id, labels_per_file):
    folder = os.path.join(data, "psb", "seg", str(model_id))
    os.makedirs(folder)
    for k, labels in enumerate(labels_per_file):
        with open(os.path.join(folder, "%d_%d.seg" % (model_id, k)), "w") as f:
            f.write("\n".join(str(x) for x in labels) + "\n")


def near(name, got, want, tol=1e-12):
    if got is None or abs(got - want) > tol:
        failures.append("%s: got %r, want %r" % (name, got, want))


def main():
    with tempfile.TemporaryDirectory() as work:
        data = os.path.join(work, "data")
        # People cut model 3 into 2 parts (median of 2, 2, 3 labels) and model 4 into 1.
        write_seg(data, 3, [[0, 0, 1], [0, 1, 1], [0, 1, 2]])
        write_seg(data, 4, [[0, 0, 0], [5, 5, 5]])
        one_part = (3, 4)
        first = summary(0.0, lambda i: 1 if i in one_part else 4)
        second = summary(0.01, lambda i: 1 if i == 3 else 6)
        paths = []
        for k, s in enumerate((first, second)):
            paths.append(os.path.join(work, "run%d.json" % k))
            with open(paths[-1], "w") as f:
                json.dump(s, f)
        out = os.path.join(work, "out.json")
        done = subprocess.run([sys.executable, SCRIPT, "--data", data, "--summary", paths[0],
                               "--summary", paths[1], "--json", out],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if done.returncode != 0:
            print(done.stdout)
            print("FAIL: exit %d" % done.returncode)
            return 1
        with open(out) as f:
            result = json.load(f)
        run0 = result["runs"]["run0.json"]
        near("A ri, run 0", run0["A"]["ri"], (1 + 2 + 21 + 22) / 400)
        near("B ri, run 0", run0["B"]["ri"], (3 + 4 + 23 + 24) / 400)
        near("all hd, run 0", run0["all"]["hd"], sum(IDS) / 8000)
        near("B cd, run 0 (model 24 has none)", run0["B"]["cd"], (3 + 4 + 23) / 30)
        near("B parts, run 0", run0["B"]["parts"], (1 + 1 + 4 + 4) / 4)
        if run0["B"]["collapses"] != [3] or run0["A"]["collapses"] != []:
            failures.append("collapses, run 0: %r / %r" % (run0["A"]["collapses"],
                                                           run0["B"]["collapses"]))
        if run0["by_model"]["23"] != {"ri": 0.23, "parts": 4}:
            failures.append("model 23, run 0: %r" % run0["by_model"].get("23"))
        mean = result["mean"]
        # A's 1-RI: 0.115 and 0.125; mean 0.12, sample deviation 0.01 / sqrt(2), standard
        # error that over sqrt(2) = 0.005.
        near("A ri mean", mean["A"]["ri"]["mean"], 0.12)
        near("A ri stderr", mean["A"]["ri"]["stderr"], 0.005)
        near("all hd stderr (the same in both runs)", mean["all"]["hd"]["stderr"], 0.0)
        near("B parts mean", mean["B"]["parts"]["mean"], (2.5 + (1 + 6 + 6 + 6) / 4) / 2)
        near("B collapses per run", mean["B"]["collapses"], 1.0)
        if "mean of 2 runs" not in done.stdout:
            failures.append("the printed table lacks the mean line:\n" + done.stdout)
        # A failed model makes the run unusable: exit 2, no numbers.
        first["failed"] = 1
        with open(paths[0], "w") as f:
            json.dump(first, f)
        bad = subprocess.run([sys.executable, SCRIPT, "--data", data, "--summary", paths[0]],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if bad.returncode != 2 or "1 models failed" not in bad.stdout:
            failures.append("a failed model: exit %d, %r" % (bad.returncode, bad.stdout))
    for f in failures:
        print("FAIL: " + f)
    if not failures:
        print("quality-halves: all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
