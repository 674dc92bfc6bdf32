"""Fixtures shared by the tests; program helpers live in programs.py."""

import pytest

from orthoglide_cam.machine import default_machine


@pytest.fixture(scope="session")
def machine():
    return default_machine()
