#!/usr/bin/python3
"""scripts/update-quality-baseline.py on made-up `cefm psb --json` summaries: it records
values equal to or better than the baseline's, and refuses (exit 1, the file unchanged) any
value worse than recorded, a category without a result, another model count and a part
count beyond parts_tolerance; --check never writes."""

import copy
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "update-quality-baseline.py")
BASELINE = os.path.join(ROOT, "tests", "quality_baseline.json")
failures = []


def summary_of(baseline):
    """A summary whose every value is the baseline's."""
    overall = dict(baseline["overall"])
    categories = [{"name": name, "scores": {"ri": c["ri"]}}
                  for name, c in baseline["categories"].items()]
    return {"models": [{}] * baseline["models"], "failed": 0, "overall": overall,
            "categories": categories, "parts": baseline["parts"]}


def run(work, summary, *flags):
    path = os.path.join(work, "summary.json")
    with open(path, "w") as f:
        json.dump(summary, f)
    done = subprocess.run([sys.executable, SCRIPT, "--summary", path, "--baseline",
                           os.path.join(work, "baseline.json"), *flags],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    with open(os.path.join(work, "baseline.json")) as f:
        return done.returncode, f.read(), done.stdout


def case(name, edit, want_code, want_recorded=None, flags=()):
    with tempfile.TemporaryDirectory() as work:
        shutil.copy(BASELINE, os.path.join(work, "baseline.json"))
        with open(BASELINE) as f:
            before_text = f.read()
        baseline = json.loads(before_text)
        summary = summary_of(baseline)
        edit(summary)
        code, after_text, output = run(work, summary, *flags)
        ok = code == want_code
        if want_code != 0 or flags:
            ok = ok and after_text == before_text
        if want_recorded is not None:
            ok = ok and want_recorded(json.loads(after_text))
        print(("ok" if ok else "FAIL") + ": " + name + " (exit %d)" % code)
        if not ok:
            print(output)
            failures.append(name)


def set_overall(key, delta):
    return lambda s: s["overall"].__setitem__(key, s["overall"][key] + delta)


def set_category(index, delta):
    return lambda s: s["categories"][index]["scores"].__setitem__(
        "ri", s["categories"][index]["scores"]["ri"] + delta)


with open(BASELINE) as f:
    recorded = json.load(f)
first_category = next(iter(recorded["categories"]))

case("the same values are recorded as they are", lambda s: None, 0,
     lambda b: b == recorded)
for key in ("ri", "hd", "rm", "rf", "cd", "gce", "lce"):
    case("a worse overall %s is refused" % key, set_overall(key, 1e-6), 1)
case("a worse category 1-RI is refused", set_category(0, 1e-6), 1)
case("a worse category within the gate's tolerance is still refused", set_category(3, 0.01), 1)
case("a category without a result is refused", lambda s: s["categories"].pop(), 1)
case("another model count is refused", lambda s: s.__setitem__("models", [{}] * 75), 1)
case("a part count beyond parts_tolerance is refused",
     lambda s: s.__setitem__("parts", s["parts"] + recorded["parts_tolerance"] + 0.01), 1)
case("better values are recorded",
     lambda s: (set_overall("ri", -0.001)(s), set_category(0, -0.002)(s)), 0,
     lambda b: (abs(b["overall"]["ri"] - (recorded["overall"]["ri"] - 0.001)) < 1e-9 and
                abs(b["categories"][first_category]["ri"] -
                    (recorded["categories"][first_category]["ri"] - 0.002)) < 1e-9 and
                b["tolerance"] == recorded["tolerance"]))
case("--check writes nothing", set_overall("ri", -0.001), 0, flags=("--check",))
if failures:
    sys.exit("FAILED: " + ", ".join(failures))
print("PASS")
