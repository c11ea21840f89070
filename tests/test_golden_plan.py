# test_golden_plan.py - the TaskPlan JSON of every program in programs/ and of focused cases
"""Golden plans in ``tests/golden/plan/``.

* ``program_<stem>.json`` for every ``programs/<stem>.ctl`` (the list is read at test time, so a
  new example program without a golden fails);
* ``<case>.ctl`` / ``<case>.json`` for focused cases of each law and each prediction.

Numbers are compared with a relative tolerance of 1e-9 (the plan is computed in floating point).
Regenerate only on purpose: ``pytest tests/test_golden_plan.py --update-goldens``; set
``CTL_GOLDEN=name`` to run one case while debugging.
"""

import json
import math
import os
from pathlib import Path

import pytest

from ctl_lang.check import check
from ctl_lang.compiler import lower
from ctl_lang.syntax import parse

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden" / "plan"


def _cases():
    cases = [(f"program_{p.stem}", p) for p in sorted((ROOT / "programs").glob("*.ctl"))]
    cases += [(p.stem, p) for p in sorted(GOLDEN.glob("*.ctl"))]
    only = os.environ.get("CTL_GOLDEN")
    return [c for c in cases if not only or only in c[0]]


def plan_json(source: Path) -> dict:
    rel = source.relative_to(ROOT).as_posix()
    text = source.read_text(encoding="utf-8")
    return lower(check(parse(text, rel), text, rel)).to_json()


def assert_same(actual, expected, where="plan"):
    if isinstance(expected, dict):
        assert isinstance(actual, dict), where
        assert list(actual) == list(expected), f"{where}: keys {list(actual)} != {list(expected)}"
        for key in expected:
            assert_same(actual[key], expected[key], f"{where}.{key}")
    elif isinstance(expected, list):
        assert isinstance(actual, list) and len(actual) == len(expected), f"{where}: {actual!r} != {expected!r}"
        for i, (a, e) in enumerate(zip(actual, expected)):
            assert_same(a, e, f"{where}[{i}]")
    elif isinstance(expected, float) and not isinstance(expected, bool):
        assert isinstance(actual, (int, float)), f"{where}: {actual!r} != {expected!r}"
        assert math.isclose(actual, expected, rel_tol=1e-9, abs_tol=1e-12), f"{where}: {actual!r} != {expected!r}"
    else:
        assert actual == expected, f"{where}: {actual!r} != {expected!r}"


@pytest.mark.parametrize("name, source", _cases(), ids=[c[0] for c in _cases()])
def test_golden_plan(name, source, update_goldens):
    golden = GOLDEN / f"{name}.json"
    actual = json.loads(json.dumps(plan_json(source)))
    if update_goldens:
        golden.write_text(json.dumps(actual, indent=2) + "\n", encoding="utf-8")
        return
    assert golden.exists(), f"no golden plan for {source.name}; run pytest --update-goldens and review it"
    assert_same(actual, json.loads(golden.read_text(encoding="utf-8")))


def test_every_golden_has_a_source():
    sources = {name for name, _ in _cases()} if not os.environ.get("CTL_GOLDEN") else None
    if sources is None:
        pytest.skip("subset run")
    stale = [p.name for p in GOLDEN.glob("*.json") if p.stem not in sources]
    assert stale == []


def test_golden_comparison_can_fail():
    with pytest.raises(AssertionError):
        assert_same({"K_vx": 2.656}, {"K_vx": 2.65})
    with pytest.raises(AssertionError):
        assert_same({"a": 1, "b": 2}, {"b": 2, "a": 1})
    assert_same({"K_vx": 2.656 * (1 + 1e-12)}, {"K_vx": 2.656})
