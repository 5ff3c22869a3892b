"""Repeated calls do not accumulate memory: the resident set after 200 rounds of every
function is within 20 MB of what it was after 20."""

import numpy as np

import cefm
import shapes


def resident_mb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise AssertionError("no VmRSS in /proc/self/status")


def test_resident_set_stays_flat(tmp_path):
    V, F = shapes.two_spheres(2)
    Vf = np.asfortranarray(V.astype(np.float32))
    ref = np.repeat([0, 1], len(F) // 2)
    path = tmp_path / "s.ply"
    steps = []

    def one_round(i):
        s = cefm.segment(Vf if i % 2 else V, F, progress=lambda st, fr: steps.append(st))
        cefm.evaluate(s, ref)
        cefm.sdf(V, F, params={"sdf.rays": 6})
        cefm.write(path, s)
        cefm.read_mesh(path)
        s.to_json()
        try:
            cefm.segment(V, F, params={"sdf.no_such": 1})
        except ValueError:
            pass
        steps.clear()

    for i in range(20):
        one_round(i)
    after_20 = resident_mb()
    for i in range(180):
        one_round(i)
    after_200 = resident_mb()
    print(f"VmRSS after 20 rounds {after_20:.1f} MB, after 200 {after_200:.1f} MB")
    assert after_200 - after_20 < 20.0
