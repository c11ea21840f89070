# test_trial_spatial.py - what a new user's trial of the six directions found (README "Six
# directions", "On an arm"; DESIGN.md §8): each test failed before its fix
"""Spatial programs as a new user writes them: the trace's task-frame angles, the checker's
messages for spatial mistakes, the compiler's warnings and predictions. Null backend or no
run at all, except where MuJoCo is the point (kept to a fraction of a second of robot time)."""

import math

import numpy as np
import pytest

from ctl_lang import compile_program
from ctl_lang.backends.base import BackendOptions
from ctl_lang.backends.null import NullBackend
from ctl_lang.runtime import execute

ROBOT = """robot {
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
}
"""

FREE = {"x": "velocity 0 mm/s", "y": "velocity 0 mm/s", "z": "velocity 0 mm/s",
        "ax": "velocity 0 rad/s", "ay": "velocity 0 rad/s", "az": "velocity 0 rad/s"}


def move(dirs: dict, frame: str = "f", until: str = "time > 1 s") -> str:
    body = "\n".join(f"    {d}: {v}" for d, v in {**FREE, **dirs}.items())
    return f"move compliantly in {frame} {{\n{body}\n}} until {until}\n"


def run_null(text: str):
    plan = compile_program(text, "t.ctl")
    options = BackendOptions(robot=plan.robot, world=plan.world, extra={"wrench": (0.0,) * 6})
    return execute(plan, NullBackend(), options=options, watchdog=0)


# ---- the trace: a frame turning past a half turn reads on, as the tool does ----------------

def test_a_tracked_frame_turning_past_180_deg_is_unwrapped_in_the_trace_like_the_tool():
    # contour3d's frame ends at 180°: its tf_az flipped between +180° and -179° from tick to
    # tick (a comb in --plot) while the tool's az read 180.2°. Here two moves in one tracked
    # frame turn it 9 rad (past 180° and 360°); the second move carries the frame on.
    text = ("world wall3d\n" + ROBOT + "frame f { origin at tool  orientation tracked }\n"
            + move({"az": "velocity 3 rad/s"}, until="time >= 2 s")
            + move({"az": "velocity 3 rad/s"}, until="time >= 1 s"))
    result = run_null(text)
    assert result.outcome == "done"
    tr = result.trace
    tf_az, az = np.asarray(tr["tf_az"]), np.asarray(tr["az"])
    assert np.max(np.abs(np.diff(tf_az))) < 0.05  # 0.03 rad a tick, no jump of 2 pi
    assert tf_az[-1] == pytest.approx(az[-1], abs=1e-6)
    assert tf_az[-1] == pytest.approx(3.0 * 3.0, rel=0.02)
