# test_repl_polish.py - the REPL's :plot title and :state beside the move summary
import re

import pytest

pytest.importorskip("pymunk")

from ctl_lang.repl import Session  # noqa: E402
from ctl_lang.repl.report import outcome_phrase  # noqa: E402

DEFS = "frame f { origin at tool  orientation fixed to tool }\n"
SLIDE = """\
move compliantly in f {
    x:  velocity 10 mm/s
    y:  force 10 N using PI
    az: velocity 0 rad/s
} until time > 1 s
"""


def _session():
    lines: list[str] = []
    return Session("wall", out=lines.append, err=lines.append), lines


def test_the_plot_title_says_the_moves_own_outcome(tmp_path, monkeypatch):
    from ctl_lang.repl import engine
    titles = []
    monkeypatch.setattr(engine, "write_plot", lambda result, path, plan=None, **kw: titles.append(kw["title"]))
    s, lines = _session()
    assert s.submit(DEFS) and s.submit(SLIDE)
    assert s.submit(f":plot {tmp_path / 'p.png'}")
    assert titles[-1].endswith("—  next after 1.02 s: time > 1 s")  # not "done: 1 move done"
    assert outcome_phrase(s.last.result) == "next after 1.02 s: time > 1 s"


def test_state_shows_the_move_summarys_final_pose_beside_now():
    s, lines = _session()
    assert s.submit(DEFS) and s.submit(SLIDE)
    summary = lines[-1]
    x_end = float(re.search(r"pose\s+x\s+([-\d.]+) mm", summary).group(1))
    assert s.submit(":state")
    state = lines[-1]
    ended = re.search(r"at the end of the last move, t = ([\d.]+) s: x ([-\d.]+) mm", state)
    assert ended and float(ended.group(2)) == pytest.approx(x_end, abs=0.005)
    assert float(ended.group(1)) == pytest.approx(s.last.result.moves[-1].t_end)

