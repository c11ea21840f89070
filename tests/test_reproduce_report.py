# test_reproduce_report.py - ctl reproduce: terminal table, stamp, commands, figure data, loops
import csv
import math
import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pymunk")
pytest.importorskip("matplotlib")

from ctl_lang.reproduce import claims as cl  # noqa: E402
from ctl_lang.reproduce import reproduce  # noqa: E402
from ctl_lang.reproduce.figures import write_figures  # noqa: E402
from ctl_lang.reproduce.loops import loop_response  # noqa: E402
from ctl_lang.reproduce.report import stamp, terminal_table, what_happened  # noqa: E402
from ctl_lang.reproduce.runner import Run, RunData  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Claims 1, 2, 6 and 9 (position and force steps, the I law, the moving wall): 8 short runs."""
    out = tmp_path_factory.mktemp("repro")
    return reproduce(str(out), quick=True, workers=1, claim_ids=["1", "2", "6", "9"]), out


def test_the_terminal_table_is_compact_and_complete(small):
    result, _ = small
    text = terminal_table(result.results, width=100)
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= 100
    assert "|" not in text  # no Markdown on the terminal
    ids = [line.split()[0] for line in lines[2:]]
    assert ids == [r.claim.id for r in result.results]
    assert all(line.split()[1] == "pass" for line in lines[2:])


def test_the_report_is_stamped(small):
    result, out = small
    report = (out / "report.md").read_text(encoding="utf-8")
    from ctl_lang import __version__
    line = next(line for line in report.splitlines() if line.startswith("Produced by"))
    import re
    pattern = (rf"Produced by ctl_lang {re.escape(__version__)} · (commit [0-9a-f]{{12}}"
               r"( \+ local changes)? · )?seed 0 · \d{4}-\d\d-\d\d \d\d:\d\d UTC\.")
    assert re.fullmatch(pattern, line), line
    assert re.fullmatch(pattern, "Produced by " + stamp(result.runs) + ".")


def test_every_figure_has_its_data_beside_it(small):
    result, out = small
    assert "position_step.png" in result.figures and "loops.png" in result.figures
    for name in result.figures:
        assert (out / (Path(name).stem + ".csv")).is_file(), name
    with open(out / "position_step.csv", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["series"].startswith("simulated tool position")]
    data = result.runs[cl.POSITION_STEP.key]
    _rise, step, _middle = cl._position_step(data)
    y = (data.trace["y"] - data.trace["y"][0]) / step
    np.testing.assert_allclose([float(r["y"]) for r in rows], y, rtol=1e-8, atol=1e-9)


def test_a_runs_command_repeats_it_as_printed(small):
    result, _ = small
    data = result.runs[cl._step_run(100).key]
    argv = shlex.split(data.run.command_line())
    assert argv[:2] == ["ctl", "run"] and Path(argv[2]).is_file()
    proc = subprocess.run([sys.executable, "-m", "ctl_lang", *argv[1:], "--json", "--trace",
                           os.devnull], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    import json
    final = json.loads(proc.stdout)["moves"][-1]["final"]
    assert final["fy"] == pytest.approx(float(data.trace["fy"][-1]), abs=1e-6)


def test_a_done_run_without_contact_says_so(small):
    result, _ = small
    lost = result.runs["moving_x1.10"]
    assert what_happened(lost).startswith("done — never in contact (y force 0.00 N at the end, 15 N asked)")
    kept = result.runs["moving_x0.90"]
    assert what_happened(kept) == "done"


def test_the_loops_margins_are_the_compilers(small):
    result, _ = small
    for key in (cl._step_run(100).key, cl.I_STEP.key):
        data = result.runs[key]
        y = cl._force_direction(data, -1, "y")
        response = loop_response(y["law"], cl._robot(data), "force")
        assert response.gain_margin == pytest.approx(y["predictions"]["stability"]["gain_margin"], rel=0.01)
        assert 30.0 < response.phase_margin < 90.0
        assert math.isfinite(response.crossover)


def test_the_insertion_map_tells_a_jam_from_a_timeout(tmp_path):
    tilts, offsets = cl.insertion_grid(True)
    runs = {}
    outcomes = [("done", ""), ("fail", "jammed"), ("fail", "timeout")]
    for n, (a, o) in enumerate((a, o) for a in tilts for o in offsets):
        outcome, message = outcomes[n % 3]
        key = cl.insertion_key(a, o)
        runs[key] = RunData(Run(key, "insertion.ctl"), trace={"t": np.zeros(2)}, outcome=outcome,
                            message=message)
    assert write_figures(tmp_path, runs, True) == ["insertion_map.png"]
    with open(tmp_path / "insertion_map.csv", encoding="utf-8") as f:
        series = {r["series"] for r in csv.DictReader(f)}
    assert {'fail "jammed"', 'fail "timeout"', "inserted"} <= series
