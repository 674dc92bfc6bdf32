"""The command group and its entry point: errors become one line and a documented exit code.

0 success, 1 the program cannot run within the machine's limits, 2 bad input or usage, 130
interrupted. Errors are one line on stderr, never a traceback.
"""

from __future__ import annotations

import sys

import click

from .. import __version__
from ..errors import ExitCode, OrthoglideError
from .batch import EXIT_INTERRUPTED, batch_command
from .commands import COMMANDS


class _Group(click.Group):
    """Maps the package's errors to exit codes with a one-line message."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except OrthoglideError as e:
            click.echo(f"orthoglide-cam: {e}", err=True)
            ctx.exit(int(e.exit_code))
        except OSError as e:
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
    2 bad input or usage. Units: G-code and human output in mm and deg; tables in SI.
    """


for _command in (*COMMANDS, batch_command):
    cli.add_command(_command)


def main(argv=None):
    """Console entry point: exit codes as documented, Ctrl-C is 130 (not click's "Aborted!" 1)."""
    try:
        rv = cli.main(args=argv, prog_name="orthoglide-cam", standalone_mode=False)
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.ClickException as e:
        e.show()
        sys.exit(int(ExitCode.BAD_INPUT))
    except (KeyboardInterrupt, click.exceptions.Abort):
        click.echo("orthoglide-cam: interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except Exception as e:  # a bug: one line, never a traceback, never mistaken for "infeasible"
        click.echo(f"orthoglide-cam: internal error: {type(e).__name__}: {e}", err=True)
        sys.exit(int(ExitCode.BAD_INPUT))
    sys.exit(rv if isinstance(rv, int) else 0)
