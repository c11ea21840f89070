# test_readme.py - every shell block of the README runs as written in a fresh copy of the repo
"""The README is the user's manual: its ``sh`` blocks must work as printed.

The first two blocks are the set-up (create ``.venv``, install). Creating a venv per test run
would cost minutes, so the copy gets this test run's own environment as its ``.venv`` (the same
editable install the set-up makes), and then every other ``sh`` block runs with bash, in order,
in a copy of the repository's tracked files with nothing of ours on the ``PATH``: a block that
says bare ``ctl`` fails here as it would for a new user. Afterwards the copy's ``git status``
must be clean: what the commands write stays out of a clone's status.

A block that cannot run on one machine (a Dask cluster across machines) says so on the line
before its fence, ``<!-- not run by tests/test_readme.py: why -->``, and is left out.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
VENV = Path(sys.prefix)


SKIP = "<!-- not run by tests/test_readme.py"


def shell_blocks(text: str, runnable_only: bool = False) -> list[str]:
    blocks = re.findall(r"^([^\n]*)\n```sh\n(.*?)^```", text, flags=re.S | re.M)
    return [body for before, body in blocks if not (runnable_only and before.startswith(SKIP))]


def tracked_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:  # not a git checkout (an sdist): every file but the outputs
        return [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file()
                and not {".venv", ".git", "__pycache__"} & set(p.relative_to(ROOT).parts)]
    return [f for f in out.stdout.split("\0") if f and (ROOT / f).is_file()]


def git(cwd, *args):
    return subprocess.run(["git", "-c", "user.name=readme", "-c", "user.email=readme@test",
                           "-c", "init.defaultBranch=main", *args], cwd=cwd, capture_output=True,
                          text=True, check=True).stdout


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    if shutil.which("git") is None:
        pytest.skip("git is needed to copy the repository")
    if not (VENV / "bin" / "ctl").exists():
        pytest.skip("this environment has no `ctl` script (install with pip install -e .)")
    where = tmp_path_factory.mktemp("clone") / "ctl_lang"
    for name in tracked_files():
        target = where / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, target)
    git(where, "init", "-q")
    git(where, "add", "-A")
    git(where, "commit", "-qm", "as cloned")
    (where / ".venv").symlink_to(VENV, target_is_directory=True)  # what the set-up creates
    return where


def test_the_first_two_blocks_are_the_set_up():
    blocks = shell_blocks(README.read_text(encoding="utf-8"))
    assert len(blocks) >= 3
    for block in blocks[:2]:
        assert "python3 -m venv .venv" in block and ".venv/bin/pip install -e" in block


def test_every_shell_block_runs_as_written(clone, tmp_path):
    blocks = shell_blocks(README.read_text(encoding="utf-8"), runnable_only=True)[2:]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("VIRTUAL_ENV", "PYTHON"))}
    env.update(PATH="/usr/local/bin:/usr/bin:/bin", HOME=str(tmp_path), MPLBACKEND="Agg",
               XDG_DATA_HOME=str(tmp_path / "data"), CTL_DEBUG="")
    failed = []
    for block in blocks:
        proc = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", block], cwd=clone, env=env,
                              stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=600)
        if proc.returncode != 0 or "internal error" in proc.stderr:
            failed.append(f"{block}--- exit {proc.returncode}, stderr:\n{proc.stderr[-2000:]}")
    assert not failed, "README blocks that do not run as written:\n\n" + "\n\n".join(failed)
    status = git(clone, "status", "--porcelain", "--untracked-files=all")
    assert status == "", f"the README's commands leave files in git status:\n{status}"
