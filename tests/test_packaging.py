# test_packaging.py - the wheel ships the grammar, and an installed copy parses from package data
import importlib.util
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from lark import Lark

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    cmd = [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q", "-w", str(out)]
    if importlib.util.find_spec("hatchling") is not None:
        cmd.append("--no-build-isolation")  # the backend is here already: no download needed
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    (path,) = out.glob("ctl_lang-*.whl")
    return path


def test_wheel_contains_the_grammar(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        assert "ctl_lang/grammar/ctl.lark" in names
        assert "ctl_lang/syntax/parser.py" in names and "ctl_lang/check/__init__.py" in names
        text = z.read("ctl_lang/grammar/ctl.lark").decode("utf-8")
        entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        assert "ctl = ctl_lang.cli:entry" in z.read(entry_points).decode()
    assert text == (ROOT / "grammar" / "ctl.lark").read_text(encoding="utf-8")
    Lark(text, parser="lalr", strict=True, propagate_positions=True)  # it loads as shipped


def test_installed_copy_parses_from_package_data(wheel, tmp_path):
    target = tmp_path / "site"
    result = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                             str(target), str(wheel)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    code = (
        "import sys, ctl_lang\n"
        "from importlib import resources\n"
        "from ctl_lang.syntax import parse\n"
        "from ctl_lang.check import check\n"
        "assert ctl_lang.__file__.startswith(sys.argv[1]), ctl_lang.__file__\n"
        "assert resources.files('ctl_lang').joinpath('grammar/ctl.lark').is_file()\n"
        "text = open(sys.argv[2]).read()\n"
        "print(len(check(parse(text), text).program.statements))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(target), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    run = subprocess.run([sys.executable, "-c", code, str(target), str(ROOT / "programs" / "contour.ctl")],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "7"
