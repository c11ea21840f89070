# test_progress.py - the status line of ctl run and ctl repl
import io

from ctl_lang.runtime.progress import ProgressLine


def test_quiet_before_the_delay_then_one_redrawn_line_then_cleared():
    out = io.StringIO()
    line = ProgressLine(stream=out, delay=3600.0)
    line.start(2, horizon=100.0)
    line(5.0, 0)
    assert out.getvalue() == ""  # a short run shows nothing
    line.delay = 0.0
    line(50.0, 1)
    shown = out.getvalue()
    assert shown.startswith("\r  running: move 2/2  t =    50.00 s  [")
    assert "#" * 15 + "." * 15 in shown  # half of the horizon
    line.close()
    assert out.getvalue().endswith(" \r") and len(out.getvalue()) > len(shown)
    line.close()  # twice is harmless
    assert out.getvalue().count("\r") == 3


def test_one_move_and_no_horizon_show_neither_count_nor_bar():
    out = io.StringIO()
    line = ProgressLine(stream=out, delay=0.0, note="(Ctrl-C stops safely)")
    line.start(1)
    line(1.5, 0)
    assert "move" not in out.getvalue() and "[" not in out.getvalue()
    assert out.getvalue().rstrip().endswith("(Ctrl-C stops safely)")
