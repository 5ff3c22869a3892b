"""Shared fixtures of the cefm package's tests.

CTest runs them with PYTHONPATH=BUILD/python, CEFM_DATA_DIR (the folder of psb/ and gltf/)
and CEFM_BINARY_DIR (the build folder, for the `cefm` command line). A test that needs
something absent skips with a message, except under CI=true, where that is a failure.
"""

import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]


def missing(what):
    """Skips the test, or fails it under CI, because `what` is absent."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"{what} is missing (CI needs it)", pytrace=False)
    pytest.skip(f"{what} is missing")


@pytest.fixture(scope="session")
def data_dir():
    d = pathlib.Path(os.environ.get("CEFM_DATA_DIR", SOURCE_DIR.parent / "shared" / "data"))
    if not (d / "psb" / "off").is_dir():
        missing(f"the test data folder {d}")
    return d


@pytest.fixture(scope="session")
def data(data_dir):
    """data(relative_path): a file of the data folder, or a skip (a failure under CI)."""
    def get(relative):
        p = data_dir / relative
        if not p.exists():
            missing(str(p))
        return p
    return get


@pytest.fixture(scope="session")
def cli():
    """cli(*args): runs the `cefm` command line, returning its CompletedProcess (stdout as
    text); fails the test when it exits non-zero."""
    binary = pathlib.Path(os.environ.get("CEFM_BINARY_DIR", SOURCE_DIR / "build")) / "cefm"
    if not binary.is_file():
        missing(f"the cefm command line {binary}")

    def run(*args):
        r = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        assert r.returncode == 0, f"cefm {' '.join(map(str, args))}: {r.stderr}"
        return r
    return run


@pytest.fixture(scope="session")
def bad_inputs():
    return SOURCE_DIR / "tests" / "bad_inputs"
