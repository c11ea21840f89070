# test_reproduce.py - `ctl reproduce`: every claim of part II within its stated tolerance
"""The reproduction of the paper, as tests.

One full (not quick) reproduction of the planar claims runs once per session (a few seconds
on two cores), and one ``--quick`` reproduction of the spatial claims (13-17: MuJoCo, both
robots, the arm's coupling figure; about 10 s); each claim is a test case asserting its verdict. Claims our runtime does not reproduce yet are
strict ``xfail`` with the reason: they turn
into failures the day they start to pass, so the list stays honest. The rest checks the
machinery: determinism, the theory against the compiler's model, the runner, the CLI.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ctl_lang.reproduce import claims as cl
from ctl_lang.reproduce import reproduce, select_claims, theory
from ctl_lang.reproduce.analysis import overshoot, rise_time
from ctl_lang.reproduce.runner import Run, experiment_text, run_all, run_one
from ctl_lang.reproduce.spatial import spatial_claims

# Claims the runtime does not reproduce today, each with why (none at present).
KNOWN_GAPS: dict[str, str] = {}
SPATIAL = [c.id for c in spatial_claims()]
PLANAR = [c.id for c in cl.CLAIMS if c.id not in SPATIAL]


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The full reproduction of the planar claims, with report and figures, run once."""
    out = tmp_path_factory.mktemp("reproduce")
    return reproduce(str(out), quick=False, workers=2, claim_ids=PLANAR)


@pytest.fixture(scope="module")
def spatial_quick(tmp_path_factory):
    """The spatial claims in --quick mode (MuJoCo, arm point and arm ur5e), with the report."""
    out = tmp_path_factory.mktemp("reproduce_spatial")
    return reproduce(str(out), quick=True, workers=2, claim_ids=SPATIAL)


@pytest.mark.parametrize("claim_id", PLANAR)
def test_claim_within_tolerance(full, claim_id):
    _assert_holds(full, claim_id)


@pytest.mark.parametrize("claim_id", SPATIAL)
def test_spatial_claim_within_tolerance_in_quick_mode(spatial_quick, claim_id):
    _assert_holds(spatial_quick, claim_id)


def _assert_holds(reproduction, claim_id):
    result = next(r for r in reproduction.results if r.claim.id == claim_id)
    if claim_id in KNOWN_GAPS:
        assert not result.verdict.passed, f"claim {claim_id} holds now: drop it from KNOWN_GAPS"
        pytest.xfail(KNOWN_GAPS[claim_id])
    assert result.verdict.passed, f"{claim_id}: {result.to_json()}"


@pytest.mark.parametrize("which", ["full", "spatial_quick"])
def test_every_claim_is_judged_on_runs_that_took_place(which, request):
    reproduction = request.getfixturevalue(which)
    for run in reproduction.runs.values():
        assert run.ok, f"{run.run.key}: {run.error}"
    for r in reproduction.results:
        assert r.verdict.simulated is not None, r.claim.id


def test_spatial_rows_run_on_both_robots(spatial_quick):
    """Each spatial experiment ran with `arm point` and with `arm ur5e` (the plan says which),
    the coupling figure with both servos, and the report lists every row and run."""
    arms = {}
    for data in spatial_quick.runs.values():
        if data.run.bench:
            assert {m["servo"] for m in data.moves} == {"computed_torque", "independent"}
            continue
        assert data.plan["world"]["space"] == "spatial"
        arms.setdefault(data.run.program.split("_")[0], set()).add(data.plan["robot"]["arm"])
    assert arms == {k: {"point", "ur5e"} for k in ("wall3d", "contour3d", "insertion3d")}
    text = Path(spatial_quick.report).read_text(encoding="utf-8")
    for claim_id in SPATIAL:
        assert f"| {claim_id} | " in text
    assert "coupling_figure([P[1]], (0, 1, 2))" in text  # the bench's command, as printed
    assert spatial_quick.figures == ("arm.png",)  # the planar figures have no runs here
    folder = Path(spatial_quick.report).parent
    assert (folder / "arm.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    drawn = (folder / "arm.csv").read_text(encoding="utf-8")
    for series in ("arm point: 90 %", "arm ur5e: 90 %", "ctl compile (tick by tick)", "arm ur5e: inserted",
                   "computed torque", "independent"):
        assert series in drawn, series


def test_spatial_experiments_differ_only_in_the_arm():
    """NAME_point.ctl and NAME_ur5e.ctl are one program: the same text but for comments and
    the `arm` line, so the two rows of a claim compare the robots and nothing else."""
    import re

    def body(name):
        text = experiment_text(name)
        text = re.sub(r"#[^\n]*", "", text)
        return re.sub(r"\barm (point|ur5e)\b", "arm ?", text)

    for kind in ("wall3d", "contour3d", "insertion3d"):
        assert "arm point" in experiment_text(f"{kind}_point.ctl")
        assert "arm ur5e" in experiment_text(f"{kind}_ur5e.ctl")
        assert body(f"{kind}_point.ctl") == body(f"{kind}_ur5e.ctl"), kind


def test_report_and_figures_are_written(full):
    text = Path(full.report).read_text(encoding="utf-8")
    assert text.count("\n| ") >= len(cl.CLAIMS)
    for r in full.results:
        assert f"| {r.claim.id} | " in text
    folder = Path(full.report).parent
    assert set(full.figures) == {"position_step.png", "force_pi.png", "contour_error.png",
                                 "insertion_map.png", "properties.png", "loops.png"}
    for name in full.figures:
        data = (folder / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name


def test_runs_are_deterministic(full):
    """The same run again, in this process, gives the same trace as the worker did."""
    for key in ("pi100_approach", "contour20", "insert_t+3.0_o1.0"):
        again = run_one(full.runs[key].run)
        first = full.runs[key].trace
        assert again.outcome == full.runs[key].outcome
        for column in ("t", "x", "y", "fy"):
            np.testing.assert_array_equal(again.trace[column], first[column])


def test_quick_subset_still_judges_every_claim():
    quick_runs = cl.runs_for(cl.CLAIMS, quick=True)
    full_runs = cl.runs_for(cl.CLAIMS, quick=False)
    assert len(quick_runs) < len(full_runs)
    for claim in cl.CLAIMS:
        assert claim.runs(True), claim.id


def test_quick_results_agree_with_the_full_run(full):
    """--quick judges the same claims on smaller sweeps; the contour numbers stay close."""
    quick = reproduce(None, quick=True, workers=2, claim_ids=["7", "12"])
    by_id = {r.claim.id: r for r in full.results}
    for r in quick.results:
        assert r.verdict.passed == by_id[r.claim.id].verdict.passed
        if r.claim.id.startswith("7"):
            assert r.verdict.simulated == pytest.approx(by_id[r.claim.id].verdict.simulated, rel=0.05)


# ---- the theory ------------------------------------------------------------------------------

def test_position_step_rise_of_the_paper_loop():
    assert theory.position_step_rise(11.0, 0.75) == pytest.approx(0.2542, abs=5e-4)
    # a faster loop rises faster
    assert theory.position_step_rise(22.0, 0.75) == pytest.approx(0.2542 / 2, abs=5e-4)


def test_force_loop_model_is_the_compilers_stability_model():
    from ctl_lang.compiler.stability import LoopModel, step_response

    for delay in (0, 1):
        for kp, ki in ((1.0, 11.0), (0.5, 5.5), (0.0, 5.5)):
            law = ("PI", (kp, ki)) if kp else ("I", (ki,))
            ours = theory.force_loop(kp=kp, ki=ki, compliance=1 / 3, force=15.0, duration=3.0, delay=delay)
            theirs = step_response(*law, LoopModel(11.0, 0.75, 0.02, delay))
            np.testing.assert_allclose(ours.force / 15.0, theirs[:len(ours.force)], atol=1e-9)


def test_force_loop_against_a_moving_wall_and_a_disturbance():
    moving = theory.force_loop(kp=1.0, ki=11.0, compliance=1 / 3, force=15.0, duration=6.0,
                               wall_velocity=20.0)
    assert 15.0 - moving.force[-1] == pytest.approx(20.0 / (11.0 / 3), rel=1e-3)  # eq. 16
    pushed = theory.force_loop(kp=1.0, ki=11.0, compliance=1 / 3, force=15.0, duration=6.0,
                               disturbance=50.0, disturbance_at=2.0, servo_stiffness=100.0)
    after = pushed.force[pushed.t > 2.0]
    assert np.max(np.abs(after - 15.0)) > 0.3  # the disturbance acts ...
    assert abs(pushed.force[-1] - 15.0) < 1e-3  # ... and leaves no steady error (eq. 19)


def test_rise_time_and_overshoot_measures():
    t = np.linspace(0, 1, 101)
    assert rise_time(t, t, 1.0) == pytest.approx(0.9)
    assert rise_time(t, 2 * t, 1.0, t0=0.1) == pytest.approx(0.35)
    assert math.isnan(rise_time(t, 0.5 * t, 1.0))
    assert overshoot(np.array([0, 12.0, 10.0]), 10.0) == pytest.approx(0.2)
    assert overshoot(np.array([0, 9.0]), 10.0) == 0.0


# ---- runner and experiments ------------------------------------------------------------------

def test_experiments_ship_as_package_data_and_are_ctl_programs():
    from importlib import resources

    names = sorted(p.name for p in resources.files("ctl_lang.reproduce.experiments").iterdir()
                   if p.name.endswith(".ctl"))
    assert len(names) == 13  # 7 planar, 3 spatial programs x 2 robots
    used = sorted({r.program for r in cl.runs_for(cl.CLAIMS, quick=False) if not r.bench})
    assert used == names
    for name in names:
        assert experiment_text(name).lstrip().startswith("#")


def test_a_failing_run_fails_its_claim_not_the_report():
    bad = Run("broken", "force_pi.ctl", (("no_such_param", "1 mm"),), task="pi_100")
    data = run_all([bad], workers=1)["broken"]
    assert not data.ok and "no_such_param" in data.error
    verdict = cl.judge([cl.CLAIMS[1]], {"broken": data}, quick=False)[0].verdict
    assert not verdict.passed and "did not take place" in verdict.note


def test_duplicate_keys_with_different_runs_are_refused():
    with pytest.raises(ValueError):
        run_all([Run("a", "force_i.ctl"), Run("a", "force_i.ctl", (("gap", "1 mm"),))], workers=1)


def test_parallel_and_serial_runs_agree():
    runs = [cl._step_run(100), cl.I_STEP]
    serial, parallel = run_all(runs, workers=1), run_all(runs, workers=2)
    for key in serial:
        np.testing.assert_array_equal(serial[key].trace["fy"], parallel[key].trace["fy"])


def test_select_claims():
    assert [c.id for c in select_claims(["5"])] == ["5a", "5b"]
    with pytest.raises(KeyError):
        select_claims(["99"])


# ---- the command -----------------------------------------------------------------------------

def _ctl(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ctl_lang", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_cli_json_and_exit_code(tmp_path):
    proc = _ctl("reproduce", "--json", "--claims", "4,9", "--out", str(tmp_path / "r"), "--no-figures")
    data = json.loads(proc.stdout)
    ids = [c["id"] for c in data["claims"]]
    assert ids == ["4", "9a", "9b"]
    for c in data["claims"]:
        assert set(c) >= {"id", "claim", "paper", "theory", "simulated", "rel_error", "tolerance", "pass"}
    assert proc.returncode == (0 if all(c["pass"] for c in data["claims"]) else 1)
    assert (tmp_path / "r" / "report.md").exists()


def test_cli_exit_code_1_when_a_claim_fails(tmp_path, monkeypatch, capsys):
    # Every claim holds today, so hold claim 4's real runs to an impossible tolerance (an exact
    # match with the paper's 56 mm/s) and check what the command reports and returns.
    import dataclasses

    from ctl_lang.cli import main
    from ctl_lang.reproduce import claims as cl

    real = next(c for c in cl.CLAIMS if c.id == "4")

    def exact(results, quick):
        verdict = real.judge(results, quick)
        return dataclasses.replace(verdict, passed=verdict.rel_error == 0.0)

    monkeypatch.setattr(cl, "CLAIMS", tuple(dataclasses.replace(c, judge=exact) if c.id == "4" else c
                                            for c in cl.CLAIMS))
    code = main(["reproduce", "--claims", "4", "--out", str(tmp_path), "--no-figures", "--workers", "1"])
    out, err = capsys.readouterr()
    assert code == 1
    assert any(line.split()[:2] == ["4", "FAIL"] for line in out.splitlines())  # compact table
    assert "failing: 4" in err
    assert "FAIL" in (tmp_path / "report.md").read_text()


def test_cli_unknown_claim_is_a_usage_error(tmp_path):
    proc = _ctl("reproduce", "--claims", "42", "--out", str(tmp_path))
    assert proc.returncode == 2
    assert "no claim 42" in proc.stderr and "Traceback" not in proc.stderr


def test_a_judge_that_breaks_fails_its_claim_not_the_command(tmp_path, monkeypatch, capsys):
    # a judge reading a figure the plan does not have (a KeyError) fails its own row; the
    # command must not mistake it for an unknown claim in --claims
    import dataclasses

    from ctl_lang.cli import main

    def broken(results, quick):
        raise KeyError("force_error_convex")

    monkeypatch.setattr(cl, "CLAIMS", tuple(dataclasses.replace(c, judge=broken) if c.id == "4" else c
                                            for c in cl.CLAIMS))
    code = main(["reproduce", "--claims", "4", "--out", str(tmp_path), "--no-figures", "--workers", "1"])
    out, err = capsys.readouterr()
    assert code == 1
    assert "no claim" not in err and "failing: 4" in err
    assert "the judge failed: KeyError: 'force_error_convex'" in (tmp_path / "report.md").read_text()
