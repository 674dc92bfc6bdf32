"""The console command's own process (cli.process): numba's compiler started without SciPy's
linear algebra, which the package's kernels never use."""

from __future__ import annotations

import subprocess
import sys
from importlib import resources

PROGRAM = str(resources.files("orthoglide_cam") / "samples" / "paper_linear.ngc")

LEAN_RUN = f"""
import sys
from orthoglide_cam.cli.process import lean_process
lean_process()
from orthoglide_cam import api
r = api.check({PROGRAM!r})
assert r.feasible
assert "scipy.linalg" not in sys.modules, "numba imported scipy.linalg"
import scipy.linalg.cython_blas  # afterwards it imports as usual
import scipy.linalg
assert scipy.linalg.norm([3.0, 4.0]) == 5.0
print("ok")
"""

PLAIN_RUN = f"""
import sys
from orthoglide_cam import api
assert api.check({PROGRAM!r}).feasible
print("scipy.linalg" in sys.modules)
"""


def test_a_lean_process_checks_without_scipy_linalg_and_can_import_it_after():
    r = subprocess.run([sys.executable, "-c", LEAN_RUN], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["ok"]


def test_the_python_api_leaves_numba_as_it_is():
    # (a program using the API may compile its own np.dot: numba gets SciPy's BLAS as usual)
    r = subprocess.run([sys.executable, "-c", PLAIN_RUN], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True"]
