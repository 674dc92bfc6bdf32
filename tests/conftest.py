"""Fixtures shared by the tests; program helpers live in programs.py."""

import os
import signal
import sys

import pytest
from click.testing import CliRunner

from orthoglide_cam.cli import cli
from orthoglide_cam.machine import default_machine
from programs import PAPER_LINEAR

# Where PYTHONDONTWRITEBYTECODE is set (some containers and CI images), every process the suite
# starts (each worker, each real CLI process: hundreds) would compile the package's sources again,
# 0.5 s of the 1.1 s an import of its CLI and figures takes, and pytest would rewrite every test
# module in each worker. The suite keeps the byte code as Python does by default (in the
# ignored __pycache__ folders).
if sys.dont_write_bytecode or os.environ.get("PYTHONDONTWRITEBYTECODE"):
    sys.dont_write_bytecode = False
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)

# A shell without job control starts its background commands (``pytest &``, some CI runners)
# with SIGINT ignored, nohup with SIGHUP ignored, and every process they start inherits that: the
# tests of what a signal does would see none. A user's Ctrl-C or closed terminal is what they
# test, so the suite (and the processes it starts) takes Python's own dispositions back.
for _signum, _handler in ((signal.SIGINT, signal.default_int_handler), (signal.SIGHUP, signal.SIG_DFL),
                          (signal.SIGTERM, signal.SIG_DFL)):
    if signal.getsignal(_signum) is signal.SIG_IGN:
        signal.signal(_signum, _handler)


@pytest.fixture(scope="session")
def machine():
    return default_machine()


@pytest.fixture(scope="session")
def converted_with_figures(tmp_path_factory):
    """out/ of ``orthoglide-cam convert lin.ngc -o out`` (the paper's linear trajectory, the default
    csv and PNG figures), converted once for the tests that only read it (mark them
    ``xdist_group("converted_with_figures")`` so that one worker converts it); the CliRunner's
    result beside it."""
    d = tmp_path_factory.mktemp("converted")
    prog = d / "lin.ngc"
    prog.write_text(PAPER_LINEAR)
    r = CliRunner().invoke(cli, ["convert", str(prog), "-o", str(d / "out")], catch_exceptions=False)
    return r, d / "out"
