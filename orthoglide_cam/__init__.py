"""orthoglide-cam: G-code in, checked joint tables for the Orthoglide 5-axis out.

The Python API (``docs/api.md``)::

    import orthoglide_cam as oc
    m = oc.load_machine()                        # or oc.load_machine("my.toml")
    r = oc.convert("part.ngc", machine=m)        # r.table["rho1_m"], r.summary.cycle_time_s
    oc.write(r, "out/", format="npz"); oc.plot(r, "out/")
    oc.check("part.ngc").summary.feasible        # no table kept: bounded memory

The packages follow the data: ``gcode`` (read the program) -> ``path`` (moves, arcs, corner
blends) -> ``planning`` (time laws) -> ``run`` (sample, project through ``kinematics``, check,
summarize) -> ``io`` (tables and summaries on disk) and ``plots`` (figures) -> ``batch`` (many
programs) -> ``cli`` (the command line, the only part that prints).
"""

__version__ = "0.1.0"

from .api import SAMPLES, Written, check, convert, convert_files, load_machine, plot, read, sample, write  # noqa: E402
from .errors import ExitCode, GCodeError, InfeasibleError, InputError, MachineError, OrthoglideError  # noqa: E402
from .gcode import MoveKind, Program, read_program  # noqa: E402
from .limits import Limits  # noqa: E402
from .machine import Machine, default_machine  # noqa: E402
from .run import Corner, PeakRatio, Result, Settings, SlowedStretch, Summary, Violation  # noqa: E402
from .table import COLUMNS, Table  # noqa: E402

__all__ = [
    "__version__", "load_machine", "default_machine", "Machine", "Limits", "read", "read_program", "Program",
    "MoveKind", "convert", "check", "write", "plot", "convert_files", "Written", "sample", "SAMPLES", "Settings",
    "Result", "Summary", "Violation", "PeakRatio", "SlowedStretch", "Corner", "Table", "COLUMNS", "ExitCode",
    "OrthoglideError", "InputError", "GCodeError", "MachineError", "InfeasibleError",
]
