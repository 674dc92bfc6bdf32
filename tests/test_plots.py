"""Figures: every figure renders for any table, files are written safely, no pyplot state."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from orthoglide_cam import plots  # noqa: E402
from orthoglide_cam.output import COLUMNS, open_table_writer  # noqa: E402
from orthoglide_cam.plots import decimate, limits_from_summary, plot_table, write_plots  # noqa: E402


def synthetic_columns(n: int = 3000, rate_hz: float = 1500.0) -> dict[str, np.ndarray]:
    """A smooth closed 3D curve with orientation changes, its rates, and plausible joints."""
    t = np.arange(n) / rate_hz
    T = t[-1] if n > 1 else 1.0
    u = 2 * np.pi * t / T
    c = {"t_s": t, "line": (1 + (4 * t / T).astype(np.int64)).clip(1, 4)}
    pos = {"x": 0.05 * np.sin(u), "y": 0.03 * np.sin(2 * u), "z": -0.072 + 0.01 * (1 - np.cos(u)),
           "alpha": 0.2 * np.sin(u), "beta": 0.1 * np.sin(3 * u)}  # fmt: skip
    for k, (name, unit) in enumerate([("x", "m"), ("y", "m"), ("z", "m"), ("alpha", "rad"), ("beta", "rad")]):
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
    return {k: c[k] for k in COLUMNS}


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


def count_pdf_pages(data: bytes) -> int:
    return len(re.findall(rb"/Type\s*/Page\b", data))


@pytest.mark.parametrize("summary", [None, {}, FULL_SUMMARY], ids=["none", "empty", "full"])
def test_png_figures(tmp_path, summary):
    paths = write_plots(synthetic_columns(), summary, tmp_path, "part", "png")
    assert [p.name for p in paths] == [f"part.{f}.png" for f in plots.FIGURES]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert sorted(os.listdir(tmp_path)) == sorted(p.name for p in paths)


@pytest.mark.parametrize("summary", [None, FULL_SUMMARY], ids=["none", "full"])
def test_pdf_report(tmp_path, summary):
    (path,) = write_plots(synthetic_columns(), summary, tmp_path, "part", "pdf")
    assert path.name == "part.report.pdf"
    data = path.read_bytes()
    assert data.startswith(b"%PDF") and count_pdf_pages(data) == 1 + len(plots.FIGURES)
    assert os.listdir(tmp_path) == ["part.report.pdf"]


def test_none_writes_nothing_and_bad_format_is_refused(tmp_path):
    assert write_plots(synthetic_columns(10), None, tmp_path, "p", "none") == []
    with pytest.raises(ValueError):
        write_plots(synthetic_columns(10), None, tmp_path, "p", "svg")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("n", [1, 2, 7])
def test_tiny_tables_draw(tmp_path, n):
    assert len(write_plots(synthetic_columns(n), None, tmp_path, "tiny", "png")) == 4


def test_constant_table_draws(tmp_path):
    c = synthetic_columns(500)
    for k in COLUMNS:
        if k not in ("t_s", "line"):
            c[k] = np.zeros_like(c[k])
    assert len(write_plots(c, {}, tmp_path, "rest", "pdf")) == 1


def test_failed_figure_leaves_no_file(tmp_path, monkeypatch):
    def boom(columns, summary=None):
        raise RuntimeError("drawing failed")

    monkeypatch.setitem(plots._BUILDERS, "path", boom)
    with pytest.raises(RuntimeError):
        write_plots(synthetic_columns(), None, tmp_path, "p", "pdf")
    assert os.listdir(tmp_path) == []
    with pytest.raises(RuntimeError):
        write_plots(synthetic_columns(), None, tmp_path, "p", "png")
    assert all(not n.startswith(".") for n in os.listdir(tmp_path))  # no temporaries
    assert "p.path.png" not in os.listdir(tmp_path)


def test_long_table_is_decimated(tmp_path):
    c = synthetic_columns(400_000)
    c["rho1_ddot_m_s2"][123_457] = 11.0  # a one-sample spike must survive decimation
    fig = plots.figure_joints(c, None)
    ys = [line.get_ydata() for ax in fig.axes for line in ax.get_lines()]
    assert max(len(y) for y in ys) <= plots.MAX_POINTS + 4
    assert any(np.max(y, initial=0) == 11.0 for y in ys)
    for p in write_plots(c, None, tmp_path, "long", "png"):
        assert p.stat().st_size < 1_000_000


def test_decimate_keeps_extremes():
    rng = np.random.default_rng(1)
    y = rng.standard_normal(100_003)
    t = np.arange(y.size, dtype=float)
    td, yd = decimate(t, y, 1000)
    assert len(td) <= 1004 and np.all(np.diff(td) > 0)
    assert yd.max() == y.max() and yd.min() == y.min() and td[0] == 0 and td[-1] == t[-1]
    short = np.arange(10.0)
    assert decimate(short, short, 1000)[1] is short


def test_limits_come_from_the_summary_or_the_default_machine():
    d = limits_from_summary(None)
    assert d.wrist_speed_rad_s == 3.27 and d.prismatic_accel_m_s2 == 13.0 and d.tip_speed_m_s == 1.2
    assert d.rho_range_m[0] == pytest.approx(0.3169872981077807)
    s = limits_from_summary(FULL_SUMMARY)
    assert s.prismatic_accel_m_s2 == 10.0 and s.wrist_accel_rad_s2 == 270.0
    bad = limits_from_summary({"machine": {"joints": {"wrist_speed_max_rad_s": "fast", "rho_range_mm": [1]}}})
    assert bad.wrist_speed_rad_s == 3.27 and bad.rho_range_m == d.rho_range_m


def test_plot_table_from_a_file(tmp_path):
    c = synthetic_columns(800)
    rows = np.column_stack([c[k] for k in COLUMNS]).astype(float)
    with open_table_writer(tmp_path / "part.npz", "npz", summary=FULL_SUMMARY) as w:
        w.write(rows)
    paths = plot_table(tmp_path / "part.npz", fmt="pdf")
    assert paths == [tmp_path / "part.report.pdf"]


def test_no_pyplot_and_no_display():
    code = (
        "import sys, numpy as np\n"
        "sys.path.insert(0, %r)\n"
        "import orthoglide_cam.plots as p\n"
        "assert 'matplotlib' not in sys.modules\n"
        "import test_plots as tp\n"
        "import tempfile; d = tempfile.mkdtemp()\n"
        "p.write_plots(tp.synthetic_columns(300), None, d, 's', 'png')\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    ) % os.path.dirname(__file__)
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("MPLBACKEND", None)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[0] == "False"


def test_digest_keeps_every_bins_extremes():
    c = synthetic_columns(50_000)
    rows = np.column_stack([c[k] for k in COLUMNS]).astype(float)
    rows[31_337, 24] = 3.0  # a one-sample spike in rho1_dot
    rows[777, 29] = -20.0
    d = plots.TableDigest(max_bins=256)
    for i in range(0, len(rows), 7_001):
        d.add(rows[i:i + 7_001])
    got = d.columns()
    assert d.rows == 50_000 and len(got["t_s"]) < 256 * 8
    assert np.all(np.diff(got["t_s"]) > 0) and got["t_s"][0] == 0 and got["t_s"][-1] == rows[-1, 0]
    for j, k in enumerate(COLUMNS):
        assert got[k].max() == rows[:, j].max() and got[k].min() == rows[:, j].min(), k
    assert got["line"].dtype == np.int64
    # the limits figure finds the same peaks and lines from the digest as from the whole table
    full = {k: rows[:, j] for j, k in enumerate(COLUMNS)}
    lab = lambda cols: sorted(ln.get_label() for ax in plots.figure_limits(cols).axes for ln in ax.get_lines())  # noqa: E731
    assert lab(got) == lab(full)


def test_digest_never_holds_more_than_twice_its_bins(monkeypatch):
    """A chunk far longer than the bins allow is binned wide at once (no chunk-sized temporary
    of one-sample bins, which took 150 MB on a 65,536-row chunk), and the peaks survive."""
    c = synthetic_columns(60_000)
    rows = np.column_stack([c[k] for k in COLUMNS]).astype(float)
    rows[12_345, 27] = 99.0
    seen = []
    merge = plots.TableDigest._merge

    def spy(self):
        seen.append(self._first.size)
        merge(self)

    monkeypatch.setattr(plots.TableDigest, "_merge", spy)
    d = plots.TableDigest(max_bins=128)
    for i in range(0, len(rows), 30_000):
        d.add(rows[i:i + 30_000])
    assert max(seen, default=0) <= 2 * 128 and d._first.size <= 128
    assert d.columns()[COLUMNS[27]].max() == 99.0


def test_digest_of_a_short_table_is_the_table():
    c = synthetic_columns(1000)
    rows = np.column_stack([c[k] for k in COLUMNS]).astype(float)
    d = plots.TableDigest()
    d.add(rows[:400])
    d.add(rows[400:])
    assert np.array_equal(np.column_stack(list(d.columns().values())), rows)
