"""`pip install .` into a fresh venv, offline (issue 35): the venv sees
Debian's site packages (numpy, pybind11, setuptools' wheel), pip builds
without isolation and without an index, and docs/python_example.py then runs
from the installed package alone.

    pip_install.py SOURCE_DIR WORK_DIR [BUILD_DIR]

BUILD_DIR (ctest passes the build's own): setup.py packages the module
built there (QCD_BUILD_DIR, QCD_SKIP_BUILD=1) instead of configuring a
temporary build, so the test checks the packaging, not a second compile of
the project, and never relinks a module other tests are loading. Without it
the whole path runs (a temporary build-pip-* in the source tree).
"""
import os
import shutil
import subprocess
import sys
import time

source, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
build = os.path.abspath(sys.argv[3]) if len(sys.argv) > 3 else None
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
venv = os.path.join(work, "venv")
python = os.path.join(venv, "bin", "python")

env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
env.update(PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_CACHE_DIR="1", PYTHONDONTWRITEBYTECODE="1")
if build:
    env.update(QCD_BUILD_DIR=build, QCD_SKIP_BUILD="1")


def step(what, cmd, **kw):
    start = time.monotonic()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, **kw)
    print(f"{what}: {time.monotonic() - start:.1f} s (exit {done.returncode})", flush=True)
    if done.returncode != 0:
        print(done.stdout[-4000:], done.stderr[-4000:], sep="\n", file=sys.stderr)
        sys.exit(f"{what} failed: {' '.join(cmd)}")
    return done


step("venv", ["/usr/bin/python3", "-m", "venv", "--system-site-packages", venv])
step("pip install", [python, "-m", "pip", "install", "--no-build-isolation", "--no-index", source], cwd=work)
# The package imported is the venv's, its version the project's.
where = step("import", [python, "-c", "import qcd; print(qcd.__file__); print(qcd.__version__)"], cwd=work).stdout.split()
site = os.path.join(venv, "lib")
if not where[0].startswith(site):
    sys.exit(f"qcd was imported from {where[0]}, not from the venv's {site}")
with open(os.path.join(source, "CMakeLists.txt")) as f:
    import re
    version = re.search(r"project\(qcd\s+VERSION\s+([0-9.]+)", f.read()).group(1)
if where[1] != version:
    sys.exit(f"qcd.__version__ {where[1]} is not the project's {version}")
env["MPLBACKEND"] = "Agg"
out = step("docs/python_example.py", [python, os.path.join(source, "docs", "python_example.py")], cwd=work).stdout
print(out[-1500:])
# Leftovers pip or setuptools might leave in the source tree.
left = [p for p in os.listdir(source) if p.startswith("build-pip-")] + \
       [p for p in os.listdir(os.path.join(source, "python")) if p.endswith(".egg-info")]
if left:
    sys.exit(f"pip install left {left} in the source tree")
shutil.rmtree(work, ignore_errors=True)
