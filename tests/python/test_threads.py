"""Threads and interrupts: calls release the GIL, concurrent calls give each one's own
answer, and Ctrl-C stops a long segmentation within about a second, leaving no output."""

import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import cefm
import shapes

HERE = pathlib.Path(__file__).resolve().parent


def test_concurrent_threads_get_their_own_labels():
    meshes = [shapes.dumbbell(), shapes.two_spheres(3), shapes.dumbbell(80, 40),
              shapes.icosphere(4)]
    alone = [cefm.segment(V, F) for V, F in meshes]
    results = {}

    def work(i):
        V, F = meshes[i % len(meshes)]
        results[i] = cefm.segment(V, F, threads=1 + i % 2)

    for _ in range(2):
        threads = [threading.Thread(target=work, args=(i,)) for i in range(2 * len(meshes))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for i, s in results.items():
            expected = alone[i % len(meshes)]
            np.testing.assert_array_equal(s.labels, expected.labels)
            np.testing.assert_array_equal(s.sdf_raw, expected.sdf_raw)


def test_the_gil_is_released_while_segmenting():
    V, F = shapes.icosphere(6)
    done = threading.Event()
    worker = threading.Thread(target=lambda: (cefm.segment(V, F), done.set()))
    spins = 0
    worker.start()
    while not done.is_set() and worker.is_alive():
        spins += 1
    worker.join()
    assert done.is_set()
    assert spins > 10000, f"the calling thread ran {spins} loops while the other segmented"


CHILD = textwrap.dedent("""
    import os, sys, time
    sys.path.insert(0, sys.argv[1])
    import numpy as np
    import cefm, shapes
    mode, folder = sys.argv[2], sys.argv[3]
    V, F = shapes.icosphere(7)
    mesh = os.path.join(folder, "big.ply")
    if mode == "segment_file":
        cefm.write(mesh, V, F, np.zeros(len(F), np.int32))
    def progress(step, fraction):
        print("progress", step, flush=True)
    print("ready", len(F), flush=True)
    start = time.monotonic()
    try:
        if mode == "segment":
            cefm.segment(V, F, progress=progress)
        else:
            cefm.segment_file(mesh, [os.path.join(folder, "out.seg"),
                                     os.path.join(folder, "out.json")], progress=progress)
        print("finished", time.monotonic() - start, flush=True)
    except KeyboardInterrupt:
        print("interrupted", time.monotonic(), flush=True)
""")


def interrupt(mode, folder, after):
    """Starts a child segmenting a 327,680-face sphere, sends it SIGINT once it printed
    `after` (a progress step, or "ready" for as soon as the call starts) and returns the
    seconds from the signal to the child's KeyboardInterrupt."""
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(HERE), mode, str(folder)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        for line in child.stdout:
            lines.append(line.strip())
            if line.split()[0] == after or line.startswith("progress " + after):
                break
        else:
            raise AssertionError(f"the child ended early: {lines} {child.stderr.read()}")
        if after == "ready":
            time.sleep(0.3)  # inside the call
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    last = out.strip().splitlines()[-1]
    assert last.startswith("interrupted"), f"no KeyboardInterrupt: {lines + out.splitlines()}"
    return float(last.split()[1]) - sent


def test_ctrl_c_stops_segment(tmp_path):
    for after in ("ready", "prepare"):
        latency = interrupt("segment", tmp_path, after)
        print(f"segment: KeyboardInterrupt {latency:.3f} s after SIGINT (sent after {after})")
        assert 0 <= latency < 1.5


def test_ctrl_c_stops_segment_file_without_output(tmp_path):
    latency = interrupt("segment_file", tmp_path, "prepare")
    print(f"segment_file: KeyboardInterrupt {latency:.3f} s after SIGINT")
    assert 0 <= latency < 1.5
    assert sorted(os.listdir(tmp_path)) == ["big.ply"], "an interrupted call left output"


def test_a_set_cancel_event_stops_a_segmentation_on_another_thread():
    V, F = shapes.icosphere(6)
    cancel = threading.Event()
    outcome = {}

    def work():
        start = time.monotonic()
        try:
            cefm.segment(V, F, cancel=cancel)
            outcome["result"] = "finished"
        except KeyboardInterrupt:
            outcome["result"] = "cancelled"
        outcome["seconds"] = time.monotonic() - start

    full = time.monotonic()
    cefm.segment(V, F)
    full = time.monotonic() - full
    worker = threading.Thread(target=work)
    worker.start()
    time.sleep(0.05)
    set_at = time.monotonic()
    cancel.set()
    worker.join()
    latency = time.monotonic() - set_at
    assert outcome["result"] == "cancelled"
    # The whole segmentation takes `full` seconds; a cancelled one ends well before it.
    assert latency < max(0.5 * full, 0.5), f"stopped {latency:.3f} s after the event (full {full:.3f} s)"
    # A clear event changes nothing.
    V, F = shapes.dumbbell()
    np.testing.assert_array_equal(cefm.segment(V, F, cancel=threading.Event()).labels,
                                  cefm.segment(V, F).labels)


def test_cancel_must_be_an_event():
    V, F = shapes.icosphere(1)
    with pytest.raises(TypeError, match="is_set"):
        cefm.segment(V, F, cancel=True)
