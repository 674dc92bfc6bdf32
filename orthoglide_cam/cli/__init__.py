"""The command line (click): the only part of the package that prints.

``app`` (the group, the entry point and the exit codes) -> ``commands`` (convert, check, demo,
plot, ik, fk, machine) and ``batch`` (the batch command) -> ``options`` (shared options and
their conversion to the core's types) and ``render`` (everything printed) -> ``progress`` (the
progress bar on stderr).
"""

from .app import cli, main

__all__ = ["cli", "main"]
