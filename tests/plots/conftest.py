"""Tables and summaries for the figure tests."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from orthoglide_cam.table import COLUMNS, Table

pytest.importorskip("matplotlib")


def synthetic_table(n: int = 3000, rate_hz: float = 1500.0) -> Table:
    """A smooth closed 3D curve with orientation changes, its rates, and plausible joints."""
    t = np.arange(n) / rate_hz
    T = t[-1] if n > 1 else 1.0
    u = 2 * np.pi * t / T
    c = {"t_s": t, "line": (1 + (4 * t / T).astype(np.int64)).clip(1, 4)}
    pos = {"x": 0.05 * np.sin(u), "y": 0.03 * np.sin(2 * u), "z": -0.072 + 0.01 * (1 - np.cos(u)),
           "alpha": 0.2 * np.sin(u), "beta": 0.1 * np.sin(3 * u)}  # fmt: skip
    for name, unit in [("x", "m"), ("y", "m"), ("z", "m"), ("alpha", "rad"), ("beta", "rad")]:
        p = pos[name]
        v = np.gradient(p, t) if n > 1 else np.zeros(n)
        a = np.gradient(v, t) if n > 1 else np.zeros(n)
        c[f"{name}_{unit}"], c[f"{name}_dot_{unit}_s"], c[f"{name}_ddot_{unit}_s2"] = p, v, a
    joints = {"theta1": pos["alpha"], "theta2": pos["beta"] * 1.1, "rho1": 0.776 + pos["x"],
              "rho2": 0.776 + pos["y"], "rho3": 0.776 + pos["z"] + 0.072}  # fmt: skip
    for name, q in joints.items():
        unit = "rad" if name.startswith("theta") else "m"
        v = np.gradient(q, t) if n > 1 else np.zeros(n)
        c[f"{name}_{unit}"], c[f"{name}_dot_{unit}_s"] = q, v
        c[f"{name}_ddot_{unit}_s2"] = np.gradient(v, t) if n > 1 else np.zeros(n)
    assert set(c) == set(COLUMNS)
    return Table(np.column_stack([c[k] for k in COLUMNS]))


FULL_SUMMARY = {
    "program": "samples/part.ngc", "planner": "optimal", "feasible": False, "cycle_time_s": 1.999,
    "samples": 3000, "rate_hz": 1500.0, "speed_scale": 0.5, "path_length_m": 0.4, "blends": 3,
    "slowed_corners": 1, "feed_adherence": 0.93,
    "peak_ratio": {j: {"speed": 0.4, "acceleration": 0.9, "speed_line": 2, "acceleration_line": 3}
                   for j in ("theta1", "theta2", "rho1", "rho2", "rho3")},
    "warnings": ["G41 ignored (cutter compensation is not supported)"] * 3 + ["a very long warning " * 12],
    "violations": [{"line": 3, "quantity": "rho1 acceleration", "value": 14.2, "limit": 13.0,
                    "unit": "m/s^2", "time_s": 0.51}] * 15,
    "violating_samples": 42,
    "corners": [{"line": 2, "x_m": 0.0, "y_m": 0.0, "z_m": -0.072, "slowed": False},
                {"line": 3, "x_m": 0.05, "y_m": 0.0, "z_m": -0.07, "slowed": True},
                {"line": 4, "x_m": -0.05, "y_m": 0.01, "z_m": -0.065, "slowed": False}],
    "machine": {"joints": {"prismatic_accel_max_m_s2": 10.0}},
}  # fmt: skip


@pytest.fixture
def synthetic():
    """synthetic_table(n=3000, rate_hz=1500.0) -> Table."""
    return synthetic_table


@pytest.fixture
def full_summary():
    """A summary with every key the figures use (a fresh copy)."""
    return copy.deepcopy(FULL_SUMMARY)


def blank_figure(table, summary=None):
    """A figure builder that draws in no time: an empty page of its own (for the tests of what is
    done with the files, an error or a signal, which does not depend on what the figures show)."""
    from orthoglide_cam.plots.draw import new_figure

    return new_figure((2.0, 1.5))


def set_lines(table: Table, lines) -> Table:
    """A copy of the table with its ``line`` column set (the Table's int64 line column is a copy)."""
    from orthoglide_cam.table import column_index

    rows = np.asarray(table).copy()
    rows[:, column_index("line")] = lines
    return Table(rows)


@pytest.fixture(scope="session")
def reference_pngs(tmp_path_factory):
    """``write_plots(synthetic_table(3000), FULL_SUMMARY, ..., "p", "png", parallel=False)``: the
    four figures drawn in one process, drawn once for the tests that compare another way of
    drawing them with these (mark them ``xdist_group("reference_pngs")`` so that one worker draws
    them)."""
    from orthoglide_cam.plots import write_plots

    out = tmp_path_factory.mktemp("reference_pngs")
    return write_plots(synthetic_table(3000), copy.deepcopy(FULL_SUMMARY), out, "p", "png", parallel=False)


@pytest.fixture(scope="session")
def full_pdf(tmp_path_factory):
    """``write_plots(synthetic_table(3000), FULL_SUMMARY, folder, "part", "pdf")``: (its paths, the
    folder, which holds nothing else), drawn once for the tests that read it or compare another way
    of drawing it with it (mark them ``xdist_group("full_pdf")``)."""
    from orthoglide_cam.plots import write_plots

    out = tmp_path_factory.mktemp("full_pdf")
    return write_plots(synthetic_table(3000), copy.deepcopy(FULL_SUMMARY), out, "part", "pdf"), out
