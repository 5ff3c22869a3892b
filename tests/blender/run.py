"""Runs the add-on's tests inside Blender:

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py [-- ARGS]

with PYTHONPATH=BUILD/python (cefm and cefm_blender), CEFM_BINARY_DIR=BUILD (the `cefm`
command line and the install), CEFM_DATA_DIR and CEFM_BLENDER_OUT (a scratch folder). ARGS go
to pytest. Exits with pytest's status."""

import os
import sys

import pytest

here = os.path.dirname(os.path.abspath(__file__))
extra = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
sys.exit(int(pytest.main(["-q", "-p", "no:cacheprovider", "--rootdir", here, here] + extra)))
