#!/usr/bin/env python3
"""batch_folder.py: segment every mesh of a folder with a progress bar.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/batch_folder.py FOLDER OUT_DIR
        [--format seg,ply,json] [--threads N]

Every .off .obj .ply .stl .gltf .glb under FOLDER (recursively) is segmented; OUT_DIR receives
<stem>.<format> for each, written atomically, and report.ndjson, one record per mesh. A mesh
that fails is reported and the others go on. Meshes are processed several at once, so one
process keeps every core busy; the bar moves as each one finishes.
"""

import argparse
import os
import sys
import time

import cefm


def bar(done, total, width=30):
    filled = width * done // total if total else width
    return "[" + "#" * filled + "." * (width - filled) + f"] {done}/{total}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("folder")
    parser.add_argument("out_dir")
    parser.add_argument("--format", default="seg,json", help="any of seg ply obj glb json")
    parser.add_argument("--threads", type=int, default=None, help="default: every core")
    args = parser.parse_args()

    start = time.monotonic()
    failed = []

    def progress(record, done, total):
        name = os.path.basename(record["input"])
        if record["status"] == "ok":
            note = f"{name}: {record['parts']} parts"
        else:
            note = f"{name}: FAILED"
            failed.append(record)
        # \r returns to the start of the line: the bar redraws in place on a terminal.
        print(f"\r{bar(done, total)} {note:<40.40}", end="", file=sys.stderr, flush=True)

    records = cefm.batch(args.folder, args.out_dir, formats=args.format.split(","),
                         threads=args.threads, report=os.path.join(args.out_dir, "report.ndjson"),
                         progress=progress)
    print(file=sys.stderr)
    ok = [r for r in records if r["status"] == "ok"]
    faces = sum(r["faces"] for r in ok)
    print(f"{len(ok)} of {len(records)} meshes segmented ({faces} faces) in "
          f"{time.monotonic() - start:.1f} s; outputs in {args.out_dir}")
    for r in failed:
        print(f"failed: {r['input']}: {r['error']}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
