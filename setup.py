"""The wheel's build (pyproject.toml names setuptools): build_ext runs the project's CMake build
and takes from `cmake --install` the extension cefm._cefm and libcefm, which it puts beside
the extension (the extension's RPATH starts with $ORIGIN), so the wheel needs nothing of the
build but Debian's shared libraries (oneTBB, Embree, GMP, ...).

By default a fresh Release build of the library and the extension alone (no tests, no
benchmarks, no CLI) in build-wheel/ of the checkout, kept for the next run. With
CEFM_CMAKE_BUILD_DIR=DIR, an existing configured build tree (scripts/build.sh's) is brought up
to date and used instead, and setuptools' own files go to DIR/wheel, so the checkout is left as
it was; it must be for this interpreter (Python3_EXECUTABLE) and this version. CEFM_CMAKE_ARGS
adds arguments to a fresh configure step; CMAKE_BUILD_PARALLEL_LEVEL (else CEFM_JOBS, else the
core count) sets the build's jobs.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


def cmake_version():
    """The version of project(cefm VERSION X.Y.Z) in CMakeLists.txt."""
    text = (ROOT / "CMakeLists.txt").read_text(encoding="utf-8")
    m = re.search(r"project\(\s*cefm\s+VERSION\s+([0-9]+\.[0-9]+\.[0-9]+)\b", text)
    if not m:
        raise RuntimeError("CMakeLists.txt has no project(cefm VERSION X.Y.Z)")
    return m.group(1)


def cmake_cache(build):
    """The variables of BUILD/CMakeCache.txt, by name."""
    values = {}
    for line in (build / "CMakeCache.txt").read_text(encoding="utf-8").splitlines():
        m = re.match(r"([A-Za-z_0-9.+-]+):[A-Z_]+=(.*)$", line)
        if m:
            values[m.group(1)] = m.group(2)
    return values


def run(*args):
    print("setup.py:", " ".join(shlex.quote(str(a)) for a in args), flush=True)
    subprocess.run([str(a) for a in args], check=True)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        reused = os.environ.get("CEFM_CMAKE_BUILD_DIR")
        if reused:
            build = Path(reused).resolve()  # checked by setuptools_dir()
        else:
            build = Path(self.build_temp).resolve() / "cmake"
            self.configure(build)
        jobs = (os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or os.environ.get("CEFM_JOBS")
                or str(os.cpu_count() or 1))
        run("cmake", "--build", build, "--target", "cefm_python", "-j", jobs)

        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory() as stage:
            for component in ("runtime", "python"):
                run("cmake", "--install", build, "--prefix", stage, "--component", component)
            stage = Path(stage)
            suffix = sysconfig.get_config_var("EXT_SUFFIX")
            built = sorted(stage.rglob("_cefm*.so"))
            if [p.name for p in built] != ["_cefm" + suffix]:
                raise RuntimeError(
                    f"{build} holds the extension {[p.name for p in built]}, not _cefm{suffix} "
                    f"for {sys.executable}: configure it with -DPython3_EXECUTABLE=...")
            shutil.copyfile(built[0], target)
            # libcefm by its SONAME, the name the extension asks the loader for (none when
            # the build's libcefm is static: then it is inside the extension).
            for lib in stage.rglob("libcefm.so*"):
                if lib.is_symlink() and lib.name != "libcefm.so":
                    shutil.copyfile(lib.resolve(), target.parent / lib.name)
                    print(f"setup.py: {lib.name} beside the extension", flush=True)

    def configure(self, build):
        args = ["cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                "-DCEFM_BUILD_TESTS=OFF", "-DCEFM_BUILD_BENCH=OFF", "-DCEFM_BUILD_PYTHON=ON",
                f"-DPython3_EXECUTABLE={sys.executable}"]
        try:
            import pybind11  # the one build-system.requires brought, or Debian's
            args.append(f"-Dpybind11_DIR={pybind11.get_cmake_dir()}")
        except ImportError:
            pass  # CMake looks for Debian's pybind11-dev
        args += shlex.split(os.environ.get("CEFM_CMAKE_ARGS", ""))
        run(*args)


def check_reused(build):
    """Refuses a tree that cannot give this checkout's wheel, before anything is written."""
    if not (build / "CMakeCache.txt").is_file():
        raise RuntimeError(f"CEFM_CMAKE_BUILD_DIR={build} is not a configured build tree")
    cache = cmake_cache(build)
    if Path(cache.get("cefm_SOURCE_DIR", "")).resolve() != ROOT:
        raise RuntimeError(f"{build} is the build tree of {cache.get('cefm_SOURCE_DIR')}, "
                           f"not of {ROOT}")
    off = ("OFF", "0", "FALSE", "NO", "N", "")
    if cache.get("CEFM_BUILD_PYTHON", "ON").upper() in off:
        raise RuntimeError(f"{build} is configured with -DCEFM_BUILD_PYTHON=OFF")
    for sanitizer in ("CEFM_SANITIZE", "CEFM_TSAN"):
        if cache.get(sanitizer, "OFF").upper() not in off:
            raise RuntimeError(f"{build} is a sanitizer build ({sanitizer}), which has no "
                               f"Python package")
    header = (build / "include" / "cefm" / "version.h").read_text(encoding="utf-8")
    m = re.search(r'#define CEFM_VERSION_STRING "([^"]*)"', header)
    configured = m.group(1) if m else "unknown"
    if configured != cmake_version():
        raise RuntimeError(f"{build} is configured for cefm {configured}, this checkout is "
                           f"{cmake_version()}: run cmake there again")


def setuptools_dir():
    """Where setuptools builds: DIR/wheel beside a reused tree, else build-wheel/."""
    reused = os.environ.get("CEFM_CMAKE_BUILD_DIR")
    if reused:
        check_reused(Path(reused).resolve())
    base = Path(reused).resolve() / "wheel" if reused else ROOT / "build-wheel"
    base.mkdir(parents=True, exist_ok=True)
    return str(base)


base = setuptools_dir()
setup(
    version=cmake_version(),
    ext_modules=[CMakeExtension("cefm._cefm")],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": base}, "egg_info": {"egg_base": base}},
)
