"""batch(executor=...): many meshes on a concurrent.futures executor or a Dask cluster give the
outputs, records and resume of `cefm batch`, byte for byte, even when a worker is killed."""

import concurrent.futures
import json
import os
import pathlib
import shutil
import signal
import threading

import pytest

import cefm

FORMATS = ("seg", "ply", "glb")  # .json holds timings, which differ between runs


def outputs(folder):
    """{file name: bytes} of a batch's output folder."""
    return {p.name: p.read_bytes() for p in sorted(pathlib.Path(folder).iterdir())
            if p.is_file() and p.suffix != ".ndjson"}


def comparable(record):
    """A record without its timing, its outputs by name (runs write to other folders)."""
    out = {k: v for k, v in record.items() if k != "seconds"}
    out["outputs"] = [os.path.basename(p) for p in out.get("outputs", [])]
    return out


@pytest.fixture(scope="module")
def dev_set(data, tmp_path_factory):
    """One dev model of each PSB category (the first of its four, 19 in all) plus one broken
    file."""
    folder = tmp_path_factory.mktemp("dev")
    psb = data("psb/off")
    models = [psb / f"{k}.off" for k in range(1, 400, 20) if (psb / f"{k}.off").exists()]
    assert len(models) == 19
    for p in models:
        os.symlink(p, folder / p.name)
    (folder / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")  # truncated
    return folder


@pytest.fixture(scope="module")
def reference(dev_set, tmp_path_factory, cli_path):
    out = tmp_path_factory.mktemp("reference")
    import subprocess
    r = subprocess.run([cli_path, "batch", str(dev_set), "--out-dir", str(out), "--format",
                        ",".join(FORMATS), "--threads", "2", "--report",
                        str(out / "report.ndjson")], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr  # the broken file fails, the others are written
    records = [json.loads(line) for line in (out / "report.ndjson").read_text().splitlines()]
    return out, {r["input"]: comparable(r) for r in records}


@pytest.fixture(scope="module")
def cli_path():
    binary = pathlib.Path(os.environ.get("CEFM_BINARY_DIR", "build")) / "cefm"
    if not binary.is_file():
        pytest.fail(f"the cefm command line {binary} is missing")
    return str(binary)


def check_against(reference, out, records):
    ref_out, ref_records = reference
    got = outputs(out)
    want = outputs(ref_out)
    assert sorted(got) == sorted(want)
    different = [name for name in want if got[name] != want[name]]
    assert not different, f"outputs differ from cefm batch's: {different[:5]}"
    assert not [n for n in os.listdir(out) if ".tmp-" in n], "temporary files left"
    assert {r["input"]: comparable(r) for r in records} == ref_records


def test_a_process_pool_gives_cefm_batchs_outputs_and_records(dev_set, reference, tmp_path):
    out = tmp_path / "out"
    seen = []
    with concurrent.futures.ProcessPoolExecutor(2) as pool:
        records = cefm.batch(dev_set, out, FORMATS, threads=1, executor=pool, task_size=4,
                             report=out / "report.ndjson",
                             progress=lambda r, done, total: seen.append((done, total)))
    check_against(reference, out, records)
    total = len(reference[1])
    assert seen == [(k, total) for k in range(1, total + 1)]
    lines = (out / "report.ndjson").read_text().splitlines()
    assert sorted(json.loads(x)["input"] for x in lines) == sorted(reference[1])
    broken = [r for r in records if r["status"] == "failed"]
    assert len(broken) == 1 and broken[0]["exit_code"] == 3 and "broken.off" in broken[0]["error"]
    # Resume: nothing left to do, nothing rewritten.
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        again = cefm.batch(dev_set, out, FORMATS, executor=pool, skip_existing=True)
    assert [r["input"] for r in again] == [str(dev_set / "broken.off")]
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir() if p.suffix != ".ndjson"} == \
        {k: v for k, v in before.items() if not k.endswith(".ndjson")}


def test_a_lost_task_is_a_failed_record_and_the_others_go_on(dev_set, tmp_path):
    class Flaky(concurrent.futures.ThreadPoolExecutor):
        """Loses the task holding 1.off, as an engine does whose worker died for good."""
        def submit(self, fn, inputs, *args, **kwargs):
            if any(p.endswith("/1.off") for p in inputs):
                f = concurrent.futures.Future()
                f.set_exception(RuntimeError("worker lost"))
                return f
            return super().submit(fn, inputs, *args, **kwargs)

    inputs = [dev_set / "1.off", dev_set / "21.off", dev_set / "41.off"]
    with Flaky(2) as pool:
        records = cefm.batch(inputs, tmp_path, "seg", executor=pool)
    by_input = {pathlib.Path(r["input"]).name: r for r in records}
    assert by_input["1.off"]["status"] == "failed" and by_input["1.off"]["exit_code"] == 5
    assert "worker lost" in by_input["1.off"]["error"]
    assert by_input["21.off"]["status"] == by_input["41.off"]["status"] == "ok"
    assert sorted(os.listdir(tmp_path)) == ["21.seg", "41.seg"]


def test_bad_executor_arguments():
    with pytest.raises(TypeError, match="executor"):
        cefm.batch(["x.off"], "out", executor=object())
    with pytest.raises(ValueError, match="task_size"):
        cefm.batch(["x.off"], "out", executor=concurrent.futures.ThreadPoolExecutor(1),
                   task_size=0)


def test_a_dask_cluster_survives_a_killed_worker(dev_set, reference, tmp_path):
    distributed = pytest.importorskip("distributed") if os.environ.get("CI") != "true" else \
        __import__("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        # One worker is killed (SIGKILL, mid-task) once the first records are in: its task
        # is retried, on the other worker or the one the nanny restarts.
        out = tmp_path / "killed"
        pids = client.run(os.getpid)
        killed = threading.Event()

        def progress(record, done, total):
            if done == 3 and not killed.is_set():
                killed.set()
                os.kill(next(iter(pids.values())), signal.SIGKILL)

        records = cefm.batch(dev_set, out, FORMATS, threads=1, executor=client,
                             progress=progress)
        assert killed.is_set()
        check_against(reference, out, records)
    shutil.rmtree(tmp_path, ignore_errors=True)
