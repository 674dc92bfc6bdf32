"""The console command's own process (cli.process): numba's compiler started without SciPy's
linear algebra, which the package's kernels never use."""

from __future__ import annotations

import subprocess
import sys
from importlib import resources

import pytest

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


SHED_RUN = """
import sys
import numba
from orthoglide_cam.cli.process import CodeShedder, code_ranges

def resident_kb():  # of the library's mappings: all, and those code_ranges names
    total, named, span = 0, 0, None
    ranges = {start for start, _ in code_ranges()}
    for line in open("/proc/self/smaps"):
        head = line.split()
        if "-" in head[0] and not head[0].endswith(":"):
            lib = len(head) > 5 and head[5].rsplit("/", 1)[-1].startswith("libllvmlite")
            span = int(head[0].split("-")[0], 16) if lib else None
        elif head[0] == "Rss:" and span is not None:
            total += int(head[1])
            named += int(head[1]) if span in ranges else 0
    return total, named

@numba.njit(cache=False)
def f(x):
    return x * 2.0 + 1.0

assert f(1.0) == 3.0  # (LLVM has run: its pages are resident)
total, named = resident_kb()
assert named > 10_000 and total - named < 4_000, (total, named)
s = CodeShedder()
assert s.shed() and s.ranges
assert resident_kb()[1] < 1_000, resident_kb()

@numba.njit(cache=False)
def g(x):
    return x - 1.0

assert g(3.0) == 2.0 and f(2.0) == 5.0  # (LLVM runs again: its pages read again from the file)
assert resident_kb()[1] > 1_000
print("ok")
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/smaps and madvise: Linux")
def test_the_compilers_code_pages_are_let_go_of_and_read_again_when_it_runs():
    r = subprocess.run([sys.executable, "-c", SHED_RUN], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["ok"]


def test_code_ranges_name_only_unwritable_clean_mappings_of_the_library():
    from orthoglide_cam.cli.process import code_ranges

    assert code_ranges("no-such-library-here") == []
    for start, length in code_ranges("libc"):  # (this process's C library: its code, not its data)
        assert start % 4096 == 0 and length > 0
