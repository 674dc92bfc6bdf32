"""The limits the figures draw: the summary's machine over the default one."""

from __future__ import annotations

import pytest

from orthoglide_cam.limits import Limits
from orthoglide_cam.machine import default_machine
from orthoglide_cam.plots.draw import machine_limits


def test_limits_come_from_the_summary_or_the_default_machine(full_summary):
    d = machine_limits(None)
    assert isinstance(d, Limits) and machine_limits({}).tip_accel == d.tip_accel
    assert d.joint_name_speed("theta1") == 3.27 and d.joint_name_accel("rho2") == 13.0 and d.tip_speed == 1.2
    assert d.joint_name_range("rho3")[0] == pytest.approx(0.3169872981077807)
    assert d.speed_scale == 1.0 and d.tip_speed == default_machine().speed_max_m_s  # no speed scale drawn
    s = machine_limits(full_summary)  # speed_scale 0.5 there: the figures still draw the machine's limits
    assert s.joint_name_accel("rho1") == 10.0 and s.joint_name_accel("theta2") == 270.0
    assert s.joint_name_speed("rho1") == d.joint_name_speed("rho1")
    bad = machine_limits({"machine": {"joints": {"wrist_speed_max_rad_s": "fast", "rho_range_mm": [1]}}})
    assert bad.joint_name_speed("theta1") == 3.27 and bad.joint_name_range("rho1") == d.joint_name_range("rho1")
    assert machine_limits({"machine": "not a table"}).tip_accel == d.tip_accel
