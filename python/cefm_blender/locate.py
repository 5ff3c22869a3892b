"""Finding the `cefm` Python package from Blender's Python.

In order: a normal import (Debian's Blender uses Debian's Python, which sees cefm installed
for /usr/bin/python3); the folder in the add-on's preferences; the CEFM_PYTHONPATH variable;
the folder recorded when `cmake --install` put the add-on in place (install_paths.py, absent
in a source checkout); the Python folder of the install prefix the add-on sits in
(P/share/cefm/blender/cefm_blender -> P/lib/python3/dist-packages).
"""

import importlib
import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
_state = {"module": None, "error": None}


def _candidates(preference):
    folders = []
    if preference:
        folders.append(preference)
    folders += [p for p in os.environ.get("CEFM_PYTHONPATH", "").split(os.pathsep) if p]
    try:
        from . import install_paths  # written by `cmake --install`
        folders.append(install_paths.PYTHON_DIR)
    except ImportError:
        pass
    folders.append(os.path.normpath(os.path.join(_HERE, "..", "..", "..", "..", "lib",
                                                 "python3", "dist-packages")))
    seen, out = set(), []
    for f in folders:
        f = os.path.abspath(os.path.expanduser(f))
        if f not in seen:
            seen.add(f)
            out.append(f)
    return out


def _try_import():
    return importlib.import_module("cefm")


def find(preference=""):
    """The cefm module, or None when it cannot be imported (error() then says why)."""
    if _state["module"] is not None:
        return _state["module"]
    errors = []
    try:
        _state["module"] = _try_import()
        return _state["module"]
    except ImportError as e:
        errors.append(f"import cefm: {e}")
    for folder in _candidates(preference):
        if not os.path.isfile(os.path.join(folder, "cefm", "__init__.py")):
            continue
        sys.path.insert(0, folder)
        try:
            _state["module"] = _try_import()
            return _state["module"]
        except ImportError as e:
            sys.path.remove(folder)
            errors.append(f"{folder}: {e}")
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    _state["error"] = (f"cefm's Python package is not found by Blender's Python {version}. "
                       + ("; ".join(errors[-2:])))
    return None


def forget():
    """Lets the next find() look again (after the preference changed)."""
    _state["module"] = None
    _state["error"] = None


def error():
    return _state["error"] or ""


def python_version():
    return f"{sys.version_info.major}.{sys.version_info.minor}"
