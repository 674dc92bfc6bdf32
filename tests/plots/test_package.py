"""The plots package: its public names; drawing needs no pyplot and no display."""

from __future__ import annotations

import os
import subprocess
import sys

import orthoglide_cam.plots as plots


def test_public_names():
    assert set(plots.__all__) == {
        "decimate", "TableDigest", "figure_tip", "figure_joints", "figure_limits", "figure_path",
        "figure_summary", "write_plots", "plot_table", "start_plots", "EarlyPlots", "FIGURES",
    }  # fmt: skip
    assert all(hasattr(plots, n) for n in plots.__all__)
    assert plots.FIGURES == ("tip", "joints", "limits", "path")


def test_no_pyplot_and_no_display():
    """Every figure drawn in the process that looks at sys.modules (parallel=False: a forked
    process would draw half of them)."""
    code = (
        "import sys, tempfile, numpy as np\n"
        "import orthoglide_cam.plots as p\n"
        "from orthoglide_cam.table import Table, column_index\n"
        "rows = np.zeros((300, 32)); rows[:, column_index('t_s')] = np.arange(300) / 1500\n"
        "rows[:, column_index('x_m')] = np.linspace(0, 0.01, 300)\n"
        "p.write_plots(Table(rows), None, tempfile.mkdtemp(), 's', 'png', parallel=False)\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    )
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("MPLBACKEND", None)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[0] == "False"
