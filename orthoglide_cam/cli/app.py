"""The command group and its entry point: errors become one line and a documented exit code.

0 success, 1 the program cannot run within the machine's limits, 2 bad input or usage, 128 + the
signal's number when interrupted (130 Ctrl-C/SIGINT, 143 SIGTERM, 129 SIGHUP). Errors are one
line on stderr, never a traceback; a usage error too (not click's "Usage: ... Error: ...").

Signals: :func:`main` turns SIGINT, SIGTERM and SIGHUP into an :class:`Interrupted` exception
(a KeyboardInterrupt) raised in the main thread, so the writers remove their temporary files
as it unwinds through them; a second signal while that cleanup runs is ignored, and a signal
the process ignored when it started (``nohup``, a background job) stays ignored. Whatever the
interrupt turns into on its way up (a ``SystemError`` out of a compiled kernel, an error of a
library that caught it or Python dropped, as in a ctypes callback of the JIT compiler), the
exit code is that of the signal received. A closed stdout or
stderr (``check ... | head -1``) is not an error: the rest of the output is dropped and the exit
code is the command's own.
"""

from __future__ import annotations

import io
import os
import re
import signal
import sys
import threading

import click

from .. import __version__
from ..errors import ExitCode, OrthoglideError
from .batch import EXIT_INTERRUPTED, batch_command
from .commands import COMMANDS
from .process import lean_process

__all__ = ["cli", "main", "Interrupted", "SIGNALS", "exit_code_of_signal"]

#: The signals that interrupt a command (each exits with 128 + its number).
SIGNALS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None)

#: The first signal received during :func:`main` (None: none yet).
_received: int | None = None


class Interrupted(KeyboardInterrupt):
    """Raised in the main thread by the first SIGINT, SIGTERM or SIGHUP during :func:`main`."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _Unwound(BaseException):
    """An interrupt on its way out of the command, past click (which would print a blank line
    for a KeyboardInterrupt and turn it into "Aborted!")."""


def exit_code_of_signal(signum: int) -> int:
    """128 + the signal's number, as a shell reports a process the signal ended."""
    return 128 + int(signum)


#: Modules an interrupt must not be raised in: the JIT compiler, inside ctypes callbacks of LLVM
#: (where Python drops the exception, and a cut-short callback can crash the process).
_DEFER_IN = ("numba", "llvmlite")


def _deferring(frame) -> bool:
    name = frame.f_globals.get("__name__", "") or ""
    return name.split(".", 1)[0] in _DEFER_IN


def _raise_later(signum: int, frame) -> None:
    """Raise :class:`Interrupted` at the next line run in ``frame`` (the first frame below the
    compiler's), or in its caller if it returns first."""
    targets = {frame}

    def trace(f, event, _arg):
        if f not in targets:
            return None
        if event == "return" and f.f_back is not None:
            targets.add(f.f_back)  # no line left here: the caller's next line
            f.f_back.f_trace = trace
            return trace
        if event in ("line", "exception"):
            targets.clear()
            if sys.gettrace() is _untraced:
                sys.settrace(None)
            f.f_trace = None
            if event == "line":
                raise Interrupted(signum)
        return trace

    frame.f_trace = trace
    frame.f_trace_lines = True
    if sys.gettrace() is None:  # (a debugger's or coverage's tracer keeps tracing on itself)
        sys.settrace(_untraced)  # tracing on (the frame's own tracer), new frames untraced


def _untraced(*_):
    return None


def _on_signal(signum, frame):
    global _received
    if _received is not None:
        return  # already unwinding: let the cleanup finish
    _received = signum
    outer = frame
    while outer is not None and _deferring(outer):
        outer = outer.f_back
    if outer is frame or outer is None:
        raise Interrupted(signum)
    _raise_later(signum, outer)  # inside the compiler: when it returns to the package


def _unraisable(hook):
    """``sys.unraisablehook`` that keeps quiet about an interrupt raised where Python can only
    drop it (a ctypes callback of the JIT compiler, a ``__del__``): main() exits as interrupted
    all the same."""

    def quiet(u):
        if isinstance(u.exc_value, KeyboardInterrupt) or _received is not None:
            return
        hook(u)

    return quiet


class _Group(click.Group):
    """Maps the package's errors to exit codes with a one-line message."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            raise _Unwound() from None
        except OrthoglideError as e:
            if _received is not None:
                raise _Unwound() from None
            click.echo(f"orthoglide-cam: {e}", err=True)
            ctx.exit(int(e.exit_code))
        except OSError as e:
            if _received is not None:
                raise _Unwound() from None
            name = getattr(e, "filename", None)
            where = f"{name}: " if name else ""
            click.echo(f"orthoglide-cam: {where}{e.strerror or e}", err=True)
            ctx.exit(int(ExitCode.BAD_INPUT))


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="orthoglide-cam")
def cli():
    """G-code in, checked joint tables for the Orthoglide 5-axis out.

    \b
    Examples:
      orthoglide-cam demo -o out                 # the paper's linear trajectory
      orthoglide-cam convert part.ngc -o out     # table + summary + plots
      orthoglide-cam check part.ngc              # verdict, cycle time, peak ratios
      orthoglide-cam ik 140 130 60 20 0          # tip in mm, angles in deg
      orthoglide-cam machine > my.toml           # the active machine, to edit

    Exit codes: 0 success; 1 the program cannot run within the machine's limits;
    2 bad input or usage; 130 interrupted (128 + the signal). Units: G-code and human output in
    mm and deg; tables in SI.
    """


for _command in (*COMMANDS, batch_command):
    cli.add_command(_command)


class _PipeSafeFile(io.FileIO):
    """A standard stream's file descriptor whose reader may go away (``| head -1``): once a
    write finds the pipe closed, the descriptor is pointed at /dev/null and the rest is dropped."""

    closed_pipe = False

    def write(self, b):
        try:
            return super().write(b)
        except BrokenPipeError:
            type(self).closed_pipe = True
            null = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(null, self.fileno())
            finally:
                os.close(null)
            return len(b)


def _pipe_safe(stream):
    """``stream`` (sys.stdout or sys.stderr) rewrapped over a :class:`_PipeSafeFile`; the same
    stream if it is not the process's own (a test's capture, an embedding program's)."""
    if stream is None or stream not in (sys.__stdout__, sys.__stderr__):
        return stream
    try:
        fd = stream.fileno()
        stream.flush()
    except (OSError, ValueError, io.UnsupportedOperation):
        return stream
    raw = _PipeSafeFile(fd, "w", closefd=False)
    return io.TextIOWrapper(io.BufferedWriter(raw), encoding=stream.encoding, errors=stream.errors,
                            line_buffering=stream.line_buffering, write_through=getattr(stream, "write_through", False))


def _one_line(text: str) -> str:
    return re.sub(r"\s+", " ", str(text)).strip()


def _usage_message(e: click.ClickException) -> str:
    """A usage error as one line: the command, the message, where to find the usage."""
    ctx = getattr(e, "ctx", None)
    path = ctx.command_path if ctx is not None else "orthoglide-cam"
    sub = path.split(" ", 1)[1] if " " in path else ""
    help_hint = f"see '{path} --help'" if isinstance(e, click.UsageError) else ""
    parts = [p for p in (sub, _one_line(e.format_message())) if p]
    return "orthoglide-cam: " + ": ".join(parts) + (f" ({help_hint})" if help_hint else "")


def _interrupted_message(signum: int) -> str:
    name = signal.Signals(signum).name
    if signum == signal.SIGINT:
        tty = False
        try:
            tty = sys.stderr.isatty()
        except (AttributeError, ValueError, OSError):
            pass
        return ("\n" if tty else "") + "orthoglide-cam: interrupted"  # (closing a terminal's ^C echo)
    return f"orthoglide-cam: interrupted by {name}"


def _run(argv) -> int:
    """The command's exit code; prints its one-line error, if any."""
    try:
        rv = cli.main(args=argv, prog_name="orthoglide-cam", standalone_mode=False)
        code = rv if isinstance(rv, int) else 0
    except click.exceptions.Exit as e:
        code = e.exit_code
    except SystemExit as e:  # a command's own sys.exit (batch)
        if _received is not None and e.code == EXIT_INTERRUPTED:
            return exit_code_of_signal(_received)  # it said so itself
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else int(ExitCode.BAD_INPUT))
    except click.exceptions.NoArgsIsHelpError as e:
        e.show()
        return int(ExitCode.BAD_INPUT)
    except click.ClickException as e:
        if _received is None:
            click.echo(_usage_message(e), err=True)
            return int(ExitCode.BAD_INPUT)
        code = int(ExitCode.BAD_INPUT)
    except (KeyboardInterrupt, _Unwound, click.exceptions.Abort):
        code = EXIT_INTERRUPTED
    except BaseException as e:  # noqa: BLE001 - a bug, or an interrupt turned into an error on its way
        if _received is None:  # a bug: one line, never a traceback, never mistaken for "infeasible"
            click.echo(_one_line(f"orthoglide-cam: internal error: {type(e).__name__}: {e}"), err=True)
            return int(ExitCode.BAD_INPUT)
        code = EXIT_INTERRUPTED
    if _received is not None:
        click.echo(_interrupted_message(_received), err=True)
        return exit_code_of_signal(_received)
    if code == EXIT_INTERRUPTED:  # a KeyboardInterrupt not from a signal (or one main did not handle)
        click.echo("orthoglide-cam: interrupted", err=True)
    return code


def main(argv=None):
    """Console entry point: runs the command and exits with its documented code (see the module
    docstring for signals and closed pipes). With ``argv`` (a call from Python), the signal
    handlers and standard streams are restored before exiting; without (the console script),
    the signals stay ignored to the end of the process, whose outputs are then complete."""
    global _received
    _received = None
    if argv is None:  # this process is the command's (see .process)
        lean_process()
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = {}
    if in_main_thread:
        for s in SIGNALS:
            old = signal.getsignal(s)
            if old is signal.SIG_IGN:
                continue  # nohup, a background job: stays ignored
            previous[s] = old
            signal.signal(s, _on_signal)
    streams, hook = (sys.stdout, sys.stderr), sys.unraisablehook
    sys.stdout, sys.stderr = _pipe_safe(sys.stdout), _pipe_safe(sys.stderr)
    sys.unraisablehook = _unraisable(hook)
    code = int(ExitCode.BAD_INPUT)
    try:
        try:
            code = _run(argv)
        finally:
            for s in previous:  # from here on the run is over: a late signal changes nothing
                signal.signal(s, signal.SIG_IGN)
    except Interrupted:  # in the few instructions before the line above
        click.echo(_interrupted_message(_received), err=True)
        code = exit_code_of_signal(_received)
    finally:
        if sys.gettrace() is _untraced:  # an interrupt deferred to a line that never came
            sys.settrace(None)
        for s in (sys.stdout, sys.stderr):
            try:
                s.flush()
            except (OSError, ValueError):
                pass
        if argv is not None:
            sys.stdout, sys.stderr = streams
            sys.unraisablehook = hook
            _received = None  # (the group invoked on its own, by click's test runner, say)
            for s, old in previous.items():
                signal.signal(s, old)
    sys.exit(code)
