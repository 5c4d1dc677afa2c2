"""`pip install .`: the qcd Python package (python/qcd) with its compiled
part qcd._qcd, built by the project's own CMake (python/CMakeLists.txt).

build_ext configures the project into a temporary build directory inside the
source tree (build-pip-*, removed afterwards; inside the tree so that ccache,
when it is on PATH, finds the objects of other builds under CCACHE_BASEDIR),
builds the target qcd_python and packages the module with python/qcd.

Environment:
  QCD_BUILD_DIR   an existing, configured build directory to build the target
                  in and take the module from (no configure, no temporary dir)
  QCD_SKIP_BUILD  1: with QCD_BUILD_DIR, take the module as it is built there
                  (ctest's python.pip_install: no rebuild under running tests)
  QCD_CMAKE_ARGS  extra arguments for the configure step
  QCD_JOBS        parallel build jobs (default: all cores)
"""
import atexit
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


def project_version():
    """CMakeLists.txt's project(qcd VERSION …): the one version of the project."""
    with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
        return re.search(r"project\(qcd\s+VERSION\s+([0-9.]+)", f.read()).group(1)


def run(cmd, **kw):
    print("setup.py: " + " ".join(shlex.quote(c) for c in cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True, **kw)


class CMakeBuild(build_ext):
    """Builds qcd._qcd with CMake instead of setuptools' compiler."""

    def build_extension(self, ext):
        build_dir = os.environ.get("QCD_BUILD_DIR")
        temporary = not build_dir
        if temporary:
            build_dir = tempfile.mkdtemp(prefix="build-pip-", dir=ROOT)
        build_dir = os.path.abspath(build_dir)
        try:
            env = dict(os.environ)
            if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
                args = ["cmake", "-S", ROOT, "-B", build_dir, "-DCMAKE_BUILD_TYPE=Release", "-DBUILD_TESTING=OFF",
                        "-DQCD_BUILD_BENCH=OFF", "-DPython3_EXECUTABLE=" + sys.executable]
                if shutil.which("ccache"):
                    args += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache", "-DCMAKE_C_COMPILER_LAUNCHER=ccache"]
                    env.setdefault("CCACHE_BASEDIR", ROOT)
                args += shlex.split(os.environ.get("QCD_CMAKE_ARGS", ""))
                run(args, env=env)
            if temporary or os.environ.get("QCD_SKIP_BUILD") != "1":
                jobs = os.environ.get("QCD_JOBS", str(os.cpu_count() or 1))
                run(["cmake", "--build", build_dir, "--target", "qcd_python", "-j", jobs], env=env)
            built = glob.glob(os.path.join(build_dir, "python", "qcd", "_qcd*.so"))
            if len(built) != 1:
                raise RuntimeError(f"setup.py: expected one qcd/_qcd*.so in {build_dir}/python, found {built}")
            target = self.get_ext_fullpath(ext.name)
            os.makedirs(os.path.dirname(target), exist_ok=True)
            shutil.copy2(built[0], target)
            # Where the seed's scenarios are for qcd.reproduce outside the source tree.
            with open(os.path.join(os.path.dirname(target), "_build.py"), "w") as f:
                f.write(f"SOURCE_DIR = {ROOT!r}\n")
        finally:
            if temporary:
                shutil.rmtree(build_dir, ignore_errors=True)


# setuptools' own scratch directory: not build/, which is CMake's.
_scratch = tempfile.mkdtemp(prefix="qcd-setuptools-")
atexit.register(shutil.rmtree, _scratch, True)

setup(
    name="qcd",
    version=project_version(),
    description="Design and certification of robust quadcopter flight controllers",
    packages=["qcd"],
    package_dir={"": "python"},
    ext_modules=[Extension("qcd._qcd", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    install_requires=["numpy"],
    zip_safe=False,
    options={"build": {"build_base": _scratch}, "egg_info": {"egg_base": _scratch}},
)
