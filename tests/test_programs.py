# test_programs.py - every program in programs/ runs to the outcome its `# expect:` header names
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pymunk")

ROOT = Path(__file__).resolve().parents[1]
PROGRAMS = sorted((ROOT / "programs").glob("*.ctl"))

# contour.ctl and insertion.ctl are the DESIGN.md examples, kept exactly as written there (no
# header); both end `done`, as their comments say.
UNHEADED = {"contour.ctl": "done", "insertion.ctl": "done", "contour3d.ctl": "done", "contour3d_arm.ctl": "done",
            "insert_retry.ctl": "done"}
PLANAR_FINAL = {"fx", "fy", "mz", "x", "y", "az"}
SPATIAL_FINAL = {"fx", "fy", "fz", "mx", "my", "mz", "x", "y", "z", "ax", "ay", "az"}
EXIT = {"done": 0, "fail": 1, "stopped": 3}


def expected(path: Path) -> str:
    match = re.search(r"^#\s*expect:\s*(\w+)", path.read_text(encoding="utf-8"), re.M)
    if match:
        return match.group(1)
    return UNHEADED[path.name]


def test_every_program_states_what_it_should_do():
    assert len(PROGRAMS) >= 8
    for path in PROGRAMS:
        assert expected(path) in EXIT, path.name


@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
def test_program_runs_to_its_expected_outcome(path, tmp_path):
    want = expected(path)
    trace = tmp_path / "trace.csv"
    proc = subprocess.run([sys.executable, "-m", "ctl_lang", "run", str(path), "--json",
                           "--trace", str(trace)], capture_output=True, text=True, cwd=tmp_path,
                          timeout=300, env=dict(os.environ, CTL_DEBUG=""))
    assert proc.returncode == EXIT[want], proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["outcome"] == want, summary["message"]
    assert summary["trace"] == str(trace) and trace.stat().st_size > 0
    for move in summary["moves"]:
        assert move["fired_line"] is not None
        assert set(move["final"]) in (PLANAR_FINAL, SPATIAL_FINAL)
