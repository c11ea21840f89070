# test_sweep.py - `ctl sweep`: many runs of one program, locally and on a Dask cluster
"""The sweep engine and command, as a user meets them.

* a 2-parameter grid on the insertion experiment gives ``ctl reproduce``'s map, run for run;
* a Monte-Carlo sample over friction reaches the world and is drawn the same way every time;
* a sweep on a real two-worker Dask ``LocalCluster`` gives the rows of local processes;
* bad ``--vary`` / ``--sample`` options are rejected before anything runs, with what may vary;
* an interrupted sweep (SIGTERM to the real command, or a stop in-process) keeps its rows and
  resumes to the same final sweep.csv as an uninterrupted one.

Runs are kept short: the insertion runs take a few hundredths of a second each.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ctl_lang.errors import CtlError
from ctl_lang.reproduce import claims as cl
from ctl_lang.reproduce.runner import experiment_path
from ctl_lang.sweep import build_sweep, open_executor, run_sweep
from ctl_lang.sweep.build import build_from_text
from ctl_lang.sweep.engine import compile_job, map_unordered, noise_seed, run_job
from ctl_lang.sweep.progress import SweepProgress, clock
from ctl_lang.sweep.results import read_rows, wilson_interval

ROOT = Path(__file__).resolve().parent.parent
PROGRAMS = ROOT / "programs"
INSERTION = PROGRAMS / "insertion.ctl"
EXPERIMENT = experiment_path("insertion.ctl")


def ctl(*args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "ctl_lang", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


def read_csv(path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def comparable(rows):
    """Rows without the wall and CPU time (the only things a worker may change)."""
    return [{k: v for k, v in sorted(r.items()) if k not in ("wall_time", "cpu_time")}
            for r in sorted(rows, key=lambda r: r["run"])]


@pytest.fixture(scope="module")
def local():
    with open_executor(2) as engine:
        yield engine


# ---- the insertion map: ctl sweep against ctl reproduce -------------------------------------------

def test_grid_on_insertion_is_the_reproduce_map(tmp_path):
    vary = cl.INSERTION_VARY[False]
    done = ctl("sweep", EXPERIMENT, *[a for v in vary for a in ("--vary", v)], "--workers", "2",
               "--out", tmp_path)
    assert done.returncode == 0, done.stderr
    assert "55 runs, tilt x offset (11 x 5)" in done.stdout
    rows = read_csv(tmp_path / "sweep.csv")
    assert [int(r["run"]) for r in rows] == list(range(55))

    from ctl_lang.reproduce import reproduce
    repro = reproduce(None, claim_ids=["12"], workers=2)
    tilts, offsets = cl.insertion_grid(False)
    assert {(float(r["tilt"]), float(r["offset"])) for r in rows} == {(a, o) for a in tilts for o in offsets}
    for r in rows:
        theirs = repro.runs[cl.insertion_key(float(r["tilt"]), float(r["offset"]))]
        assert r["outcome"] == theirs.outcome, r
        last = len(theirs.moves)
        assert float(r[f"m{last}_t_end"]) == theirs.moves[-1]["t_end"]
        assert int(r["fired_line"]) == theirs.moves[-1]["fired_line"]
    # the map has both kinds of cell, and the summary counts them
    outcomes = {r["outcome"] for r in rows}
    assert outcomes == {"done", "fail"}
    n_done = sum(r["outcome"] == "done" for r in rows)
    assert f"success: {n_done}/55" in done.stdout
    assert "jammed" in done.stdout
    image = (tmp_path / "sweep.png").read_bytes()
    assert image[:8] == b"\x89PNG\r\n\x1a\n" and len(image) > 20_000
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert data["summary"]["successes"] == n_done and len(data["rows"]) == 55
    assert [p["name"] for p in data["parameters"]] == ["tilt", "offset"]
    assert data["parameters"][0]["unit"] == "deg"


# ---- what the values do -------------------------------------------------------------------------------

def test_world_robot_and_param_values_reach_the_compiler():
    sweep = build_sweep(str(PROGRAMS / "wall_approach.ctl"),
                        ["robot.compliance=0.1mm/N,0.4mm/N", "gap=20mm", "press=10N"])
    plans = [compile_job(sweep.program, job.values) for job in sweep.jobs()]
    assert [p.robot.compliance["x"] for p in plans] == [0.1, 0.4]
    assert [p.robot.compliance["y"] for p in plans] == [0.1, 0.4]
    assert all(p.world.params["gap"] == 20.0 for p in plans)
    # the law is designed with the varied compliance: K_vx = c * ki scales with c (DESIGN.md §4)
    k_vx = [p.sequence[0].directions["y"].K_vx for p in plans]
    assert k_vx[1] == pytest.approx(4 * k_vx[0], rel=1e-9)
    assert plans[0].sequence[0].directions["y"].setpoint == pytest.approx(10.0)


def test_a_program_without_world_or_robot_statement_gets_them():
    text = ("frame f { origin at tool\n orientation fixed to tool }\n"
            "move compliantly in f { x: velocity 0 mm/s  y: force 5 N  az: velocity 0 rad/s }"
            " until time > 1 s\n")
    sweep = build_from_text(text, "bare.ctl", ["friction=0.3", "robot.noise=0.5N", "robot.compliance.y=0.25mm/N"])
    plan = compile_job(sweep.program, sweep.jobs()[0].values)
    assert plan.world.name == "wall" and plan.world.params["friction"] == 0.3
    assert plan.robot.noise == 0.5
    assert plan.robot.compliance["y"] == 0.25 and plan.robot.compliance["x"] == 0.32


def test_seeds_and_draws_depend_only_on_base_seed_and_index():
    a = build_sweep(str(INSERTION), ["tilt=0deg,1deg"], ["friction=normal(0.1,0.02)"], runs=3, seeds=2, seed=7)
    jobs = a.jobs()
    assert len(jobs) == len(a) == 12
    assert [j.seed for j in jobs] == [noise_seed(7, i) for i in range(12)]
    assert len({j.seed for j in jobs}) == 12
    # noise repeats share their draw; draws differ
    frictions = [dict(j.values)["friction"] for j in jobs]
    assert frictions[0] == frictions[1] and frictions[0] != frictions[2]
    again = build_sweep(str(INSERTION), ["tilt=0deg,1deg"], ["friction=normal(0.1,0.02)"], runs=3, seeds=2, seed=7)
    assert again.jobs() == jobs
    other = build_sweep(str(INSERTION), ["tilt=0deg,1deg"], ["friction=normal(0.1,0.02)"], runs=3, seeds=2, seed=8)
    assert [dict(j.values)["friction"] for j in other.jobs()] != frictions


def test_monte_carlo_over_friction(local, tmp_path):
    sweep = build_sweep(str(INSERTION), [], ["friction=uniform(0,0.8)"], runs=16, seed=3)
    run = run_sweep(sweep, local, tmp_path, figure=True)
    assert run.complete and not run.interrupted and run.ran == 16
    rows = sorted(run.rows.values(), key=lambda r: r["run"])
    drawn = [r["friction"] for r in rows]
    assert all(0 <= f < 0.8 for f in drawn) and len(set(drawn)) == 16
    assert drawn == [dict(j.values)["friction"] for j in sweep.jobs()]
    # the world got the drawn friction: the push needed to insert grows with it
    done = sorted((r["friction"], r["m2_peak_force"]) for r in rows if r["outcome"] == "done")
    assert len(done) >= 4
    low, high = done[: len(done) // 2], done[len(done) // 2:]
    assert max(f for _, f in low) < max(f for _, f in high)
    assert run.summary.runs == 16
    assert (tmp_path / "sweep.png").stat().st_size > 20_000
    lines = read_csv(tmp_path / "sweep.csv")
    assert [float(r["friction"]) for r in lines] == drawn  # repr floats: exactly the values drawn


def test_invalid_drawn_values_are_rows_not_crashes(local, tmp_path):
    sweep = build_sweep(str(INSERTION), [], ["friction=normal(-0.5,0.01)"], runs=2)
    run = run_sweep(sweep, local, tmp_path, figure=False)
    assert [r["outcome"] for r in run.rows.values()] == ["error", "error"]
    assert all(r["cause"] == "rejected" and "friction" in r["message"] for r in run.rows.values())


# ---- Dask -----------------------------------------------------------------------------------------------

def test_dask_local_cluster_gives_the_rows_of_local_processes(local, tmp_path):
    distributed = pytest.importorskip("distributed")
    sweep = build_sweep(str(INSERTION), ["tilt=-4deg..4deg:3", "robot.noise=0N,0.4N"], seeds=2, seed=11)
    here = run_sweep(sweep, local, tmp_path / "local", figure=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with open_executor(scheduler=cluster.scheduler_address) as engine:
            assert engine.capacity == 2
            there = run_sweep(sweep, engine, tmp_path / "dask", figure=False)
    assert there.complete and len(there.rows) == 12
    assert comparable(there.rows.values()) == comparable(here.rows.values())
    assert (tmp_path / "dask" / "sweep.csv").read_text() == (tmp_path / "local" / "sweep.csv").read_text()
    # the noise seeds matter: noisy repeats of one point differ, so equal rows are not a fluke
    noisy = [r for r in here.rows.values() if r["robot.noise"] > 0 and r["point"] == 1]
    assert len(noisy) == 2 and noisy[0]["peak_force"] != noisy[1]["peak_force"]


def test_rows_do_not_depend_on_order_or_process():
    sweep = build_sweep(str(INSERTION), ["robot.noise=0.4N"], seeds=3, seed=5)
    jobs = sweep.jobs()
    forward = [run_job(sweep.program, j) for j in jobs]
    backward = [run_job(sweep.program, j) for j in reversed(jobs)]
    assert comparable(forward) == comparable(backward)


# ---- bad input ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("vary, sample, runs, expected", [
    (["tlt=1deg..3deg:3"], [], None, "did you mean `tilt`?"),
    (["tilt=1mm..3mm:3"], [], None, "`tilt` is an angle in rad or deg, got a length (mm)"),
    (["tilt=1deg..3deg"], [], None, "a range needs its number of values"),
    (["tilt=1deg..3deg:0"], [], None, "not a number of values"),
    (["tilt=1deg..3deg:1"], [], None, "one value cannot span"),
    (["tilt=1fff..3deg:3"], [], None, "not a number with a unit"),
    (["tilt"], [], None, "bad --vary option"),
    (["robot.compliance=-0.1mm/N..0.3mm/N:3"], [], None, "must be positive"),
    (["robot.compliance=1N..2N:2"], [], None, "a compliance in mm/N, got a force (N)"),
    (["friction=-0.1,0.2"], [], None, "`friction` must be >= 0"),
    (["tilt=1deg", "world.tilt=2deg"], [], None, "varies what"),
    ([], ["friction=gauss(0.1,0.02)"], 5, "not a distribution"),
    ([], ["friction=normal(0.1)"], 5, "not a distribution"),
    ([], ["friction=normal(0.1,-1)"], 5, "standard deviation must be >= 0"),
    ([], ["friction=uniform(0.3,0.1)"], 5, "LOW <= HIGH"),
    ([], ["friction=normal(0.1,0.02)"], None, "--sample needs --runs"),
    (["tilt=1deg"], [], 5, "--runs is the number of Monte-Carlo draws"),
])
def test_bad_options_are_rejected_before_any_run(vary, sample, runs, expected):
    with pytest.raises(CtlError) as err:
        build_sweep(str(INSERTION), vary, sample, runs=runs)
    assert expected in err.value.render()
    assert err.value.exit_code == 2


def test_a_bad_name_lists_what_may_vary_on_the_command_line(tmp_path):
    done = ctl("sweep", INSERTION, "--vary", "stiffness=1..2:2", "--out", tmp_path)
    assert done.returncode == 2
    assert "`stiffness` is not a parameter this program can vary" in done.stderr
    for name in ("tilt", "offset", "friction", "robot.compliance", "robot.noise", "robot.compliance.az"):
        assert name in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "sweep.csv").exists()
    params = ctl("sweep", PROGRAMS / "wall_approach.ctl", "--vary", "pres=1N", "--out", tmp_path)
    assert params.returncode == 2 and "did you mean `press`?" in params.stderr
    assert "params: press" in params.stderr


def test_the_programs_own_errors_are_shown_as_ctl_check_shows_them(tmp_path):
    bad = tmp_path / "bad.ctl"
    bad.write_text("move compliantly in nowhere { x: force 1 mm/s }\n")
    done = ctl("sweep", bad, "--vary", "friction=0,0.1", "--out", tmp_path)
    assert done.returncode == 2 and "bad.ctl:1:" in done.stderr and "Traceback" not in done.stderr


# ---- interrupt and resume -------------------------------------------------------------------------------

def test_a_stopped_sweep_resumes_to_the_same_csv(local, tmp_path):
    sweep = build_sweep(str(INSERTION), ["tilt=-5deg..5deg:6", "offset=0mm,1.5mm"])
    whole = run_sweep(sweep, local, tmp_path / "whole", figure=False)
    assert whole.complete

    seen = []
    part = run_sweep(sweep, local, tmp_path / "part", figure=False,
                     stop=lambda: len(seen) >= 3, progress=_Counter(seen))
    assert part.interrupted and 3 <= len(part.rows) < 12
    kept = read_rows(tmp_path / "part" / "sweep.csv", part.header())
    assert set(kept) == set(part.rows)
    rest = run_sweep(sweep, local, tmp_path / "part", figure=False, resume=True)
    assert rest.complete and rest.resumed == len(part.rows) and rest.ran == 12 - len(part.rows)
    assert (tmp_path / "part" / "sweep.csv").read_text() == (tmp_path / "whole" / "sweep.csv").read_text()


class _Counter:
    """A progress object that records the rows it is told about."""

    def __init__(self, seen: list):
        self.seen = seen

    def start(self, total, already):
        pass

    def update(self, done, not_done):
        self.seen.append(done)


def test_resume_refuses_the_csv_of_another_sweep(local, tmp_path):
    first = build_sweep(str(INSERTION), ["tilt=0deg,1deg"])
    run_sweep(first, local, tmp_path, figure=False)
    other = build_sweep(str(INSERTION), ["tilt=0deg,2deg"])
    with pytest.raises(CtlError, match="other values"):
        run_sweep(other, local, tmp_path, figure=False, resume=True)
    wider = build_sweep(str(INSERTION), ["offset=0mm,1mm"])
    with pytest.raises(CtlError, match="written by another sweep"):
        run_sweep(wider, local, tmp_path, figure=False, resume=True)


def test_sigterm_keeps_the_finished_rows_and_resume_finishes(tmp_path):
    """The real command, interrupted with SIGTERM mid-sweep, then resumed."""
    args = ["sweep", PROGRAMS / "contour.ctl", "--vary", "speed=8mm/s..12mm/s:6", "--workers", "1",
            "--no-figure"]
    out = tmp_path / "cut"
    process = subprocess.Popen([sys.executable, "-m", "ctl_lang", *map(str, args), "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv_path = out / "sweep.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if csv_path.exists() and len(csv_path.read_text().splitlines()) >= 3:  # header + 2 rows
            break
        time.sleep(0.05)
    assert process.poll() is None, "the sweep ended before it could be interrupted"
    process.send_signal(signal.SIGTERM)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 3, stderr
    assert "sweep interrupted:" in stderr and "of 6 runs finished" in stderr and "--resume" in stderr
    assert "Traceback" not in stderr
    kept = read_csv(csv_path)
    assert 2 <= len(kept) < 6
    resumed = ctl(*args, "--out", out, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert f"({len(kept)} from an earlier sweep.csv)" in resumed.stdout
    whole = ctl(*args[:-3], "--workers", "2", "--no-figure", "--out", tmp_path / "whole")
    assert whole.returncode == 0, whole.stderr
    assert csv_path.read_text() == (tmp_path / "whole" / "sweep.csv").read_text()


# ---- pieces ---------------------------------------------------------------------------------------------

def test_wilson_interval():
    low, high = wilson_interval(38, 55)
    assert low == pytest.approx(0.5597, abs=1e-3) and high == pytest.approx(0.7970, abs=1e-3)
    assert wilson_interval(10, 10)[1] == 1.0 and wilson_interval(10, 10)[0] == pytest.approx(0.7225, abs=1e-3)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_progress_line_counts_this_sessions_rate(monkeypatch):
    import io

    import ctl_lang.sweep.progress as progress

    now = [100.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    stream = io.StringIO()
    bar = SweepProgress(stream=stream)
    bar.start(100, already=20)
    now[0] = 110.0
    bar.update(40, 3)  # 20 new runs in 10 s: 2 runs/s, 60 left: 30 s
    text = stream.getvalue()
    assert "40/100" in text and "2.0 runs/s" in text and "ETA 0:30" in text and "3 not done" in text
    bar.close()
    assert stream.getvalue().endswith("\r")
    assert clock(3725) == "1:02:05"


def test_map_unordered_stops_starting_runs_when_asked(local):
    got = []
    for item, result in map_unordered(local, abs, range(-50, 0), window=2, should_stop=lambda: bool(got)):
        got.append((item, result))
    assert 1 <= len(got) <= 3  # the first result, and the at most two runs already under way
    assert all(r == abs(i) for i, r in got)


def test_ctl_check_does_not_load_the_sweep_engine():
    code = ("import sys; from ctl_lang.cli import main; main(['check', sys.argv[1]]); "
            "print('loaded:' + ','.join(m for m in ('distributed', 'dask', 'ctl_lang.sweep') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code, str(INSERTION)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "loaded:"


def test_every_kind_of_map_is_drawn(tmp_path):
    """One varied parameter: a line; only noise repeats: counts; a sample: a histogram."""
    from ctl_lang.sweep.figure import draw_map

    causes = ["", "jammed", "", "timeout", "", "force limit"]

    def rows_for(sweep):
        out = []
        for job in sweep.jobs():
            cause = causes[job.index % len(causes)]
            out.append({"run": job.index, **dict(job.values), "outcome": "fail" if cause else "done",
                        "cause": cause})
        return out

    for name, sweep in {
        "line": build_sweep(str(INSERTION), ["tilt=-3deg..3deg:7", "robot.noise=1N"], seeds=2),
        "counts": build_sweep(str(INSERTION), [], seeds=6),
        "samples": build_sweep(str(INSERTION), ["offset=0mm,1mm"], ["friction=normal(0.2,0.05)",
                                                                    "tilt=uniform(-2deg,2deg)"], runs=20),
    }.items():
        path = tmp_path / f"{name}.png"
        draw_map(sweep, rows_for(sweep), path)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 15_000, name


def test_json_summary_on_the_command_line(tmp_path):
    done = ctl("sweep", INSERTION, "--vary", "tilt=0deg,6deg", "--workers", "1", "--json", "--out", tmp_path)
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["runs"] == 2 and data["summary"]["runs"] == 2
    assert data["summary"]["outcomes"] == {"done": 1, "fail": 1}
    assert data["summary"]["causes"] == {"jammed": 1}
    assert data["interrupted"] is False and data["files"]["csv"].endswith("sweep.csv")


def test_one_component_of_a_tuple_world_parameter():
    """A spatial world's `tilt = (2 deg, -1.5 deg)`: tilt.y varies its second number only."""
    import math

    sweep = build_sweep(str(PROGRAMS / "insertion3d.ctl"), ["tilt.y=3deg", "offset.x=1mm"])
    assert sweep.program.backend == "mujoco"  # as ctl run picks it for a spatial program
    plan = compile_job(sweep.program, sweep.jobs()[0].values)
    assert plan.world.params["tilt"] == pytest.approx((math.radians(2), math.radians(3)))
    assert plan.world.params["offset"] == pytest.approx((1.0, -0.5))
    with pytest.raises(CtlError, match="`tilt` has 2 numbers: vary `tilt.x` or `tilt.y`"):
        build_sweep(str(PROGRAMS / "insertion3d.ctl"), ["tilt=1deg"])


def test_a_worker_that_dies_ends_the_sweep_with_its_rows_kept(tmp_path):
    """A backend that kills its process breaks the pool: the sweep says so, nothing is lost."""
    (tmp_path / "crashing.py").write_text("import os\n\ndef backend():\n    os._exit(7)\n")
    program = tmp_path / "p.ctl"
    program.write_text(INSERTION.read_text())
    sweep = build_sweep(str(program), ["tilt=0deg,1deg,2deg"], backend="crashing:backend")
    with open_executor(1) as engine:
        run = run_sweep(sweep, engine, tmp_path / "out", figure=False)
    assert run.interrupted and run.failure and "BrokenProcessPool" in run.failure
    assert read_csv(tmp_path / "out" / "sweep.csv") == []
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["failure"] == run.failure


def test_an_unknown_backend_is_a_usage_error():
    with pytest.raises(CtlError, match="installed: .*pymunk"):
        build_sweep(str(INSERTION), ["tilt=1deg"], backend="no_such_backend")
