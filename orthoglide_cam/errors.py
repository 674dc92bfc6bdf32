"""Exceptions and the documented exit codes, in one place.

Every error a user can cause is an :class:`InputError` that knows where it comes from
(file, line, column) and prints as one line ``FILE:LINE:COL: message``.
"""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    """Exit codes of every command (``docs/cli.md``)."""

    OK = 0  #: outputs written / verdict feasible
    INFEASIBLE = 1  #: the program cannot run within the machine's limits
    BAD_INPUT = 2  #: unreadable program, bad machine file, bad usage


class OrthoglideError(Exception):
    """Base class of the errors this package raises on purpose."""

    exit_code: ExitCode = ExitCode.BAD_INPUT


class InputError(OrthoglideError, ValueError):
    """Bad input with its source position.

    >>> str(InputError("unknown word 'C'", file="part.ngc", line=12, column=5))
    "part.ngc:12:5: unknown word 'C'"
    >>> str(InputError("not a number", file="m.toml"))
    'm.toml: not a number'
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column

    def __str__(self) -> str:
        where = [str(self.file) if self.file is not None else "<input>"]
        if self.line is not None:
            where.append(str(self.line))
            if self.column is not None:
                where.append(str(self.column))
        return ":".join(where) + ": " + self.message


class GCodeError(InputError):
    """A part program that cannot be read."""


class MachineError(InputError):
    """A machine description that is invalid."""


class InfeasibleError(OrthoglideError):
    """The program cannot run within the machine's limits."""

    exit_code = ExitCode.INFEASIBLE
