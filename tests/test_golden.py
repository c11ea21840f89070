# test_golden.py - golden files: AST dumps of programs and focused cases, error messages
"""Golden tests. Each case is one file stem; its expected output sits next to it as ``.txt``.

* ``tests/golden/ast/*.ctl`` — the ``ctl parse`` dump of one construct each;
* ``programs/*.ctl`` — the dump of every example program, in ``tests/golden/ast/programs/``;
* ``tests/golden/errors/*.ctl`` — the exact message a user sees (``FILE:LINE:COL``, source line,
  caret, hint) for a bad program, or the warnings of a program that is accepted with warnings.

Goldens change only with ``pytest --update-goldens``; a case without a golden fails and says so.
Run one case with ``pytest tests/test_golden.py -k STEM``.
"""

from pathlib import Path

import pytest

from ctl_lang.check import check
from ctl_lang.errors import CtlError, render
from ctl_lang.syntax import parse
from ctl_lang.syntax.dump import dump_text

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
PROGRAMS = ROOT / "programs"


def _cases(folder: Path):
    return sorted(folder.glob("*.ctl"))


def compare_golden(golden: Path, actual: str, update: bool) -> None:
    """Assert ``actual`` equals the golden file (or rewrite it when ``update``)."""
    if update:
        golden.parent.mkdir(parents=True, exist_ok=True)
        golden.write_text(actual, encoding="utf-8")
        return
    if not golden.exists():
        pytest.fail(f"no golden file {golden.relative_to(ROOT)}; review the output and run "
                    f"`pytest tests/test_golden.py --update-goldens` to create it")
    assert actual == golden.read_text(encoding="utf-8"), (
        f"output differs from {golden.relative_to(ROOT)}; if the change is intended, run "
        f"`pytest tests/test_golden.py --update-goldens`")


@pytest.mark.parametrize("case", _cases(GOLDEN / "ast"), ids=lambda p: p.stem)
def test_ast_dump(case: Path, update_goldens):
    text = case.read_text(encoding="utf-8")
    compare_golden(case.with_suffix(".txt"), dump_text(parse(text, case.name)), update_goldens)


@pytest.mark.parametrize("program", _cases(PROGRAMS), ids=lambda p: p.stem)
def test_program_dump(program: Path, update_goldens):
    text = program.read_text(encoding="utf-8")
    compare_golden(GOLDEN / "ast" / "programs" / f"{program.stem}.txt",
                   dump_text(parse(text, program.name)), update_goldens)


@pytest.mark.parametrize("program", _cases(PROGRAMS), ids=lambda p: p.stem)
def test_program_checks(program: Path):
    text = program.read_text(encoding="utf-8")
    checked = check(parse(text, str(program)), text, str(program))
    assert checked.program.statements


def _user_message(case: Path) -> str:
    text = case.read_text(encoding="utf-8")
    try:
        checked = check(parse(text, case.name), text, case.name)
    except CtlError as exc:
        return exc.render(text) + "\n"
    if not checked.warnings:
        pytest.fail(f"{case.name} is accepted without warnings; an error case must be rejected or warned about")
    return render(checked.warnings, text) + "\n"


@pytest.mark.parametrize("case", _cases(GOLDEN / "errors"), ids=lambda p: p.stem)
def test_error_message(case: Path, update_goldens):
    compare_golden(case.with_suffix(".txt"), _user_message(case), update_goldens)


def test_enough_cases():
    assert len(_cases(GOLDEN / "ast")) >= 20
    assert len(_cases(GOLDEN / "errors")) >= 25
    assert len(_cases(PROGRAMS)) >= 2


def test_every_error_kind_has_a_golden():
    """Each kind of problem the checker reports (its ``code``) appears in some golden case."""
    from ctl_lang.errors import CtlSemanticError

    codes = set()
    for case in _cases(GOLDEN / "errors"):
        text = case.read_text(encoding="utf-8")
        try:
            checked = check(parse(text, case.name), text, case.name)
            codes |= {w.code for w in checked.warnings}
        except CtlSemanticError as exc:
            codes |= {d.code for d in exc.diagnostics}
        except CtlError:
            codes.add("syntax")
    assert {"syntax", "unknown-name", "unknown-direction", "missing-direction", "duplicate-direction",
            "duplicate", "unit", "missing-unit", "range", "misplaced", "argument", "outcome",
            "tracking", "recursion", "semantic", "never-ends", "never-fires"} <= codes
