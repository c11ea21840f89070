# test_cli_frontend.py - `ctl parse`, `ctl check`, `ctl fmt` run as a user runs them (subprocess)
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONTOUR = ROOT / "programs" / "contour.ctl"
HEAVY = ("pymunk", "matplotlib", "scipy", "numpy")  # numpy too: the stability check is plain Python


def ctl(*args, stdin=None, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "ctl_lang", *map(str, args)], input=stdin,
                          capture_output=True, text=True, cwd=cwd, timeout=60,
                          env={**os.environ, "CTL_DEBUG": ""})


@pytest.fixture
def bad(tmp_path):
    path = tmp_path / "bad.ctl"
    path.write_text("frame f { origin at tool }\nmove compliantly in f {\n    x: velocity 0 mm/s\n"
                    "    y: force 10 mm/s\n    az: velocity 0 rad/s\n} until time > 1 s\n")
    return path


def test_check_shows_the_caret_line_and_exits_2(bad):
    result = ctl("check", bad)
    assert result.returncode == 2
    lines = result.stderr.splitlines()
    assert lines[0] == f"{bad}:4:14: expected a force in N, got a velocity (mm/s)"
    assert lines[1] == "        y: force 10 mm/s"
    assert lines[2] == "                 ^^^^^^^"
    assert lines[3] == "    hint: to control the velocity of `y`, write `y: velocity …`"
    assert "Traceback" not in result.stderr


def test_check_json_gives_records(bad):
    result = ctl("check", "--json", bad)
    assert result.returncode == 2
    data = json.loads(result.stdout)
    assert data["ok"] is False and data["warnings"] == []
    (record,) = data["errors"]
    assert (record["line"], record["col"], record["code"]) == (4, 14, "unit")


def test_check_accepts_a_good_program():
    result = ctl("check", CONTOUR)
    assert (result.returncode, result.stdout.strip()) == (0, f"{CONTOUR}: ok")


def test_check_prints_warnings(tmp_path):
    path = tmp_path / "w.ctl"
    path.write_text("frame f { origin at tool }\nmove compliantly in f { x: velocity 0 mm/s y: force 1 N az: velocity 0 rad/s }\n")
    result = ctl("check", path)
    assert result.returncode == 0
    assert f"{path}:2:1: warning: this move has no `until`: it never ends by itself" in result.stderr
    assert result.stdout.strip() == f"{path}: ok (1 warning)"
    data = json.loads(ctl("check", "--json", path).stdout)
    assert data["ok"] and data["warnings"][0]["code"] == "never-ends"


def test_syntax_error_in_parse(tmp_path):
    path = tmp_path / "s.ctl"
    path.write_text("param speed = 10 mms\n")
    result = ctl("parse", path)
    assert result.returncode == 2
    assert result.stderr.splitlines()[:3] == [f"{path}:1:18: unknown unit `mms`",
                                              "    param speed = 10 mms", "                     ^^^"]


def test_parse_prints_the_tree():
    result = ctl("parse", CONTOUR)
    assert result.returncode == 0
    assert result.stdout.startswith("Program @2:1\n  statements:\n    - WorldStmt @2:1 name=\"contour\"")
    data = json.loads(ctl("parse", "--json", CONTOUR).stdout)
    assert data["type"] == "Program" and data["statements"][0]["name"] == "contour"


def test_fmt_check_and_write(tmp_path):
    path = tmp_path / "p.ctl"
    path.write_text("param a=1 mm  # one\n")
    result = ctl("fmt", "--check", path)
    assert result.returncode == 1 and "+param a = 1 mm  # one" in result.stdout
    assert ctl("fmt", path).stdout == "param a = 1 mm  # one\n"
    assert ctl("fmt", "--write", path).returncode == 0
    assert path.read_text() == "param a = 1 mm  # one\n"
    assert ctl("fmt", "--check", path).returncode == 0
    assert ctl("fmt", "-", stdin="run t").stdout == "run t\n"


def test_help_and_misuse():
    for command in ("parse", "check", "fmt"):
        result = ctl(command, "--help")
        assert result.returncode == 0 and "FILE" in result.stdout
    assert ctl("check").returncode == 2
    missing = ctl("check", "no/such/file.ctl")
    assert missing.returncode == 2 and "no such file: no/such/file.ctl" in missing.stderr


def test_check_does_not_import_heavy_libraries():
    code = ("import sys; from ctl_lang.cli import main; rc = main(['check', sys.argv[1]]); "
            "print(rc, ' '.join(sorted(m for m in sys.modules)))")
    result = subprocess.run([sys.executable, "-c", code, str(CONTOUR)], capture_output=True, text=True,
                            cwd=ROOT, timeout=60)
    rc, *_ = result.stdout.splitlines()[-1].split(" ", 1)
    modules = set(result.stdout.splitlines()[-1].split()[1:])
    assert rc == "0", result.stderr
    assert "ctl_lang.check" in modules  # the wrapper really ran the check
    assert not {m for m in modules if m.split(".")[0] in HEAVY}


def test_run_and_compile_json_answer_a_rejected_program_in_json(tmp_path):
    bad = tmp_path / "bad.ctl"
    bad.write_text("world wall\nmove compliantly in f { x: velocity 1 N }\n")
    run = ctl("run", bad, "--json", "--trace", tmp_path / "t.csv")
    assert run.returncode == 2 and run.stderr == ""
    out = json.loads(run.stdout)
    assert out["outcome"] == "rejected" and out["moves"] == [] and out["trace"] is None
    assert out["message"].startswith(f"{bad}:2:1:")
    assert {e["code"] for e in out["errors"]} == {"missing-direction", "unknown-name", "unit"}
    assert not (tmp_path / "t.csv").exists()  # nothing ran
    comp = ctl("compile", bad, "--json")
    assert comp.returncode == 2 and json.loads(comp.stdout)["ok"] is False
    missing = json.loads(ctl("run", tmp_path / "none.ctl", "--json").stdout)
    assert missing["outcome"] == "rejected" and missing["errors"][0]["code"] == "input"
