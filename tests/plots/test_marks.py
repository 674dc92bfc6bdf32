"""Infeasible programs look infeasible: the title says so, each violation's span and line marked."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.plots import figure_joints, figure_limits, figure_path, figure_tip
from orthoglide_cam.plots.marks import SPAN_GID, WORST_GID, violation_spans

FIGURES = [figure_tip, figure_joints, figure_limits, figure_path]


def title(fig) -> str:
    return fig._suptitle.get_text()


@pytest.mark.parametrize("figure", FIGURES, ids=lambda f: f.__name__)
def test_title_says_infeasible(synthetic, full_summary, figure):
    t = synthetic(1500)
    assert title(figure(t, full_summary)).startswith("INFEASIBLE")
    assert "INFEASIBLE" not in title(figure(t, dict(full_summary, feasible=True, violations=[])))
    assert "INFEASIBLE" not in title(figure(t, None))


def test_span_of_the_violations_line_at_its_time(synthetic, full_summary):
    t = synthetic(3000)  # lines 1..4, a quarter of the time each: line 3 from 1.0 s to 1.5 s
    full_summary["violations"] = [dict(line=3, quantity="rho1 acceleration", value=14.2, limit=13.0,
                                       unit="m/s^2", time_s=1.2)]
    (span,) = violation_spans(t, full_summary)
    on3 = t["t_s"][t["line"] == 3]
    assert span.line == 3 and (span.t0_s, span.t1_s) == (on3[0], on3[-1]) and span.worst_s == (1.2,)
    for fig in (figure_tip(t, full_summary), figure_joints(t, full_summary), figure_limits(t, full_summary)):
        spans = [p for ax in fig.axes for p in ax.patches if p.get_gid() == SPAN_GID]
        assert spans and all(np.isclose(p.get_x(), on3[0]) and np.isclose(p.get_x() + p.get_width(), on3[-1])
                             for p in spans)
        worst = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == WORST_GID]
        assert worst and all(ln.get_xdata()[0] == 1.2 for ln in worst)
        assert any(tx.get_text() == "line 3" for ax in fig.axes for tx in ax.texts)


def test_path_marks_the_violation_where_it_happens(synthetic, full_summary):
    t = synthetic(3000)
    full_summary["violations"] = [dict(line=3, quantity="wrist centre x", value=1.0, limit=0.9, unit="mm",
                                       time_s=1.2)]
    fig = figure_path(t, full_summary)
    i = int(np.searchsorted(t["t_s"], 1.2))
    ax2 = fig.axes[1]
    (mark,) = [c for c in ax2.collections if c.get_gid() == "violation"]
    assert np.allclose(mark.get_offsets()[0], [t["x_m"][i] * 1e3, t["y_m"][i] * 1e3])
    assert any(tx.get_text() == "line 3: wrist centre x" for tx in ax2.texts)


def test_never_planned_violations_have_no_span(synthetic):
    s = {"feasible": False, "violations": [dict(line=2, quantity="reach", value=0.0, limit=0.0, unit="",
                                                time_s=None)]}
    assert violation_spans(synthetic(100), s) == []
