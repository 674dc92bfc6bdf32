"""Figures of a joint table, for a person: what the program asks of the machine.

Four figures, each from the table (a :class:`~orthoglide_cam.table.Table`, as
:func:`orthoglide_cam.io.read_table` gives it, or anything indexable by column name) and,
optionally, the run's summary (its JSON form, a Mapping):

- :func:`figure_tip`: tool-tip position and orientation, their rates and accelerations vs time;
- :func:`figure_joints`: joint positions, rates and accelerations vs time;
- :func:`figure_limits`: the share of each joint's speed and acceleration limit in use vs time,
  the G-code lines of the peaks named;
- :func:`figure_path`: the 3D tool path coloured by feed, blends and slowed corners marked.

:func:`write_plots` writes them as PNG files or as one PDF report whose first page summarizes the
run (:func:`figure_summary`); :func:`start_plots` starts the process that will draw a
conversion's before the conversion runs. Only matplotlib's object API is used (``matplotlib.figure.Figure``
on an Agg canvas): no pyplot, no global state, no display. Long tables are decimated for
drawing, keeping each bin's minimum and maximum, so that peaks survive and 5 million samples
draw in seconds; :class:`TableDigest` keeps such rows of a streamed table (``docs/plots.md``).

Modules: :mod:`.digest` (decimation, the digest), :mod:`.draw` (the limits drawn, the layout,
shared helpers), :mod:`.marks` (the violations marked), :mod:`.figures` (tip and joints against
time), :mod:`.limits_figure` (the share of the limits), :mod:`.path_figure` (the path),
:mod:`.report` (the summary page and the files), :mod:`.png` (the PNG encoder).
"""

from .digest import TableDigest, decimate
from .figures import figure_joints, figure_tip
from .limits_figure import figure_limits
from .path_figure import figure_path
from .report import FIGURES, EarlyPlots, figure_summary, plot_table, start_plots, write_plots

__all__ = [
    "decimate", "TableDigest", "figure_tip", "figure_joints", "figure_limits", "figure_path",
    "figure_summary", "write_plots", "plot_table", "start_plots", "EarlyPlots", "FIGURES",
]  # fmt: skip
